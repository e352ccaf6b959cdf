// Playwright end-to-end tests against the built site (dist/), served like any static host.
import { defineConfig } from "@playwright/test";
import { CHROMIUM_ARGS, findBrowser } from "../../tools/browser.mjs";

const port = Number(process.env.E2E_PORT || 48123);

export default defineConfig({
  testDir: ".",
  testMatch: /.*\.spec\.mjs$/,
  timeout: 10 * 60_000,
  workers: Number(process.env.E2E_WORKERS || 2),
  reporter: [["list"], ["json", { outputFile: "../../reports/e2e.json" }]],
  outputDir: "../../reports/e2e-artifacts",
  use: {
    baseURL: `http://127.0.0.1:${port}/`,
    browserName: "chromium",
    headless: true,
    trace: "retain-on-failure",
    launchOptions: { executablePath: findBrowser({ required: true }), args: CHROMIUM_ARGS },
  },
  webServer: {
    command: `node ../../tools/serve.mjs ../../dist`,
    cwd: import.meta.dirname,
    url: `http://127.0.0.1:${port}/index.html`,
    env: { PORT: String(port) },
    reuseExistingServer: false,
    stdout: "ignore",
  },
});
