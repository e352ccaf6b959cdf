// Playwright end-to-end tests against the built site (dist/), served like any static host.
import { defineConfig } from "@playwright/test";
import { CHROMIUM_ARGS, findBrowser } from "../../tools/browser.mjs";

// Each run gets its own port and artifact folder, so parallel runs (CI shards, several
// developers on one machine) never share a server or clobber each other's traces.
process.env.RLF_E2E_RUN ??= `${process.pid}`;
const port = Number(process.env.E2E_PORT || 48000 + (Number(process.env.RLF_E2E_RUN) % 1000));

// The grading specs that grade two submissions at a time (grading-hostile.spec grades one at a
// time, --jobs 1, and runs in "main", beside a lesson: in the serial grading tail it left a core
// idle for its 44 s, fresh-clone run of 48eae0e).
const GRADING = /grading(-attacks)?\.spec\.mjs$/;

export default defineConfig({
  testDir: ".",
  testMatch: /.*\.spec\.mjs$/,
  timeout: 10 * 60_000,
  workers: Number(process.env.E2E_WORKERS || 2),
  reporter: [["list"], ["json", { outputFile: "../../reports/e2e.json" }]],
  outputDir: `../../reports/e2e-artifacts/${process.env.RLF_E2E_RUN}`,
  use: {
    baseURL: `http://127.0.0.1:${port}/`,
    browserName: "chromium",
    headless: true,
    // Traces are kept for failed tests, with actions, console, network and sources, but neither
    // the screencast nor DOM snapshots. Recording either costs every test its CPU even when it
    // passes: frames made lesson 11 run 50% slower (run-all 99.6 s against 66.5 s), and DOM
    // snapshots of JupyterLab's page cost 8 short lessons 220 CPU-s against 153 without them
    // (2026-12-22, 2 cores; the same 153 as no trace at all). A lesson's failure report names the
    // cell, its traceback and the console, which a snapshot would only repeat.
    trace: { mode: "retain-on-failure", screenshots: false, snapshots: false, sources: true },
    launchOptions: { executablePath: findBrowser({ required: true }), args: CHROMIUM_ARGS },
  },
  // The grading specs each launch a browser of their own that grades two submissions at a time
  // (two Pyodide kernels): two of them at once, beside a lesson on the other worker, ran five
  // kernels on two cores (load 18). They run one at a time, in their own project. Tests tagged
  // @heavy (a memory bomb that fills Pyodide's 4 GB, batches that keep both cores busy on their
  // own) run after everything else, so they never starve another worker's page: on a loaded
  // 2-core machine the bomb once crashed a page of the other worker ("Target crashed").
  projects: [
    { name: "main", grepInvert: /@heavy/, testIgnore: GRADING },
    { name: "grading", grepInvert: /@heavy/, testMatch: GRADING, workers: 1 },
    { name: "heavy", grep: /@heavy/, dependencies: ["main", "grading"], workers: 1 },
  ],
  webServer: {
    command: `node ../../tools/serve.mjs ../../dist`,
    cwd: import.meta.dirname,
    url: `http://127.0.0.1:${port}/index.html`,
    env: { PORT: String(port) },
    reuseExistingServer: false,
    stdout: "ignore",
  },
});
