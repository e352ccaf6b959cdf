import { readFileSync } from "node:fs";
import { resolve } from "node:path";
import { defineConfig } from "vite";

// The front page and playgrounds live in site/; the JupyterLite site is built next to them
// into dist/lite by tools/build.py. Relative base so dist/ deploys under any path.
// site/sw.js (the course's service worker) is copied as is to dist/sw.js: a service worker's
// URL must be stable and at the root of its scope, so it cannot be a hashed Vite asset.
const serviceWorker = {
  name: "rlf-service-worker",
  generateBundle() {
    this.emitFile({ type: "asset", fileName: "sw.js", source: readFileSync(resolve(import.meta.dirname, "site", "sw.js"), "utf8") });
  },
};

export default defineConfig({
  root: resolve(import.meta.dirname, "site"),
  base: "./",
  publicDir: false,
  plugins: [serviceWorker],
  build: {
    outDir: process.env.RLF_DIST_OUT || resolve(import.meta.dirname, "dist"),
    emptyOutDir: true,
    rollupOptions: {
      input: {
        index: resolve(import.meta.dirname, "site", "index.html"),
        lesson: resolve(import.meta.dirname, "site", "lesson.html"),
        gallery: resolve(import.meta.dirname, "site", "src", "viz", "gallery.html"),
        // The visualisers for notebook outputs, at a stable URL (see py/rlf/viz/display.py).
        viz: resolve(import.meta.dirname, "site", "src", "viz", "notebook.js"),
        // The playgrounds (issue 5): dist/playgrounds/{gridworld,bandit,backup}.html.
        playgroundGridworld: resolve(import.meta.dirname, "site", "playgrounds", "gridworld.html"),
        playgroundBandit: resolve(import.meta.dirname, "site", "playgrounds", "bandit.html"),
        playgroundBackup: resolve(import.meta.dirname, "site", "playgrounds", "backup.html"),
      },
      preserveEntrySignatures: "exports-only",
      output: {
        entryFileNames: (chunk) => (chunk.name === "viz" ? "viz/rlf-viz.js" : "assets/[name]-[hash].js"),
      },
    },
  },
  test: {
    root: import.meta.dirname,
    include: ["tests/js/**/*.test.js"],
    environment: "node",
  },
});
