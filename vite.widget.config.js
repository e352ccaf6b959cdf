import { resolve } from "node:path";
import { defineConfig } from "vite";

// rlf.viz.GridWorldWidget's front end as one self-contained ES module: anywidget loads it from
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
      entry: resolve(import.meta.dirname, "site", "src", "viz", "widget.js"),
      formats: ["es"],
      fileName: () => "widget.js",
    },
  },
});
