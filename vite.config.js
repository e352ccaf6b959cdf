import { resolve } from "node:path";
import { defineConfig } from "vite";

// The front page and playgrounds live in site/; the JupyterLite site is built next to them
// into dist/lite by tools/build.py. Relative base so dist/ deploys under any path.
export default defineConfig({
  root: resolve(import.meta.dirname, "site"),
  base: "./",
  publicDir: false,
  build: {
    outDir: process.env.RLF_DIST_OUT || resolve(import.meta.dirname, "dist"),
    emptyOutDir: true,
    rollupOptions: { input: { index: resolve(import.meta.dirname, "site", "index.html") } },
  },
  test: {
    root: import.meta.dirname,
    include: ["tests/js/**/*.test.js"],
    environment: "node",
  },
});
