import { resolve } from "node:path";
import { defineConfig } from "vite";

// The rlf.viz widgets' front end (site/src/widgets) as one self-contained ES module: anywidget loads it from
// the widget's _esm trait, so it works in any Jupyter front end with no site and no CDN.
// tools/build_wheel.py puts build/widget/widget.js into the wheel as rlf/viz/static/widget.js.
export default defineConfig({
  publicDir: false,
  logLevel: "warn",
  build: {
    outDir: resolve(import.meta.dirname, "build", "widget"),
    emptyOutDir: true,
    minify: true,
    lib: {
      entry: resolve(import.meta.dirname, "site", "src", "widgets", "index.js"),
      formats: ["es"],
      fileName: () => "widget.js",
    },
    // Plotly stays out of the module (1.2 MB, saved in every notebook with a widget): the chart
    // widgets take the course site's copy (site/src/widgets/common.js findPlotly), never a CDN.
    rollupOptions: { external: ["plotly.js-basic-dist-min"] },
  },
});
