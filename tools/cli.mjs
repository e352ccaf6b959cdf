#!/usr/bin/env node
// The course's one entry point: `npm start`, `npm test`, `npm run build|lessons|grade|bench`.
// Uses only Node built-ins until the npm packages are installed, so it works on a fresh clone.
import { spawnSync } from "node:child_process";
import { createHash } from "node:crypto";
import { existsSync, mkdirSync, readFileSync, readdirSync, renameSync, rmSync, statSync, writeFileSync } from "node:fs";
import { dirname, join, relative } from "node:path";
import os from "node:os";
import { fileURLToPath } from "node:url";
import { parseCommandLine, parseOrUsage, UsageError } from "./args.mjs";
import { VENV, venvPython } from "./venv.mjs";

const ROOT = dirname(dirname(fileURLToPath(import.meta.url)));
const PY = venvPython();
const DIST = join(ROOT, "dist");

function log(msg) {
  process.stdout.write(`[rlf] ${msg}\n`);
}

function die(msg) {
  process.stderr.write(`\n[rlf] ERROR: ${msg}\n\n`);
  process.exit(1);
}

function run(cmd, args, opts = {}) {
  const r = spawnSync(cmd, args, { cwd: ROOT, stdio: "inherit", ...opts });
  if (r.error) die(`could not run ${cmd}: ${r.error.message}`);
  return r.status ?? 1;
}

function must(cmd, args, what, opts) {
  const status = run(cmd, args, opts);
  if (status !== 0) die(`${what} failed (exit ${status})`);
}

function sha(...parts) {
  const h = createHash("sha256");
  for (const p of parts) h.update(p);
  return h.digest("hex");
}

// Hash every file under the given paths (sorted), so a build is redone only when inputs change.
function treeHash(paths) {
  const h = createHash("sha256");
  const walk = (p) => {
    if (!existsSync(p)) return;
    const st = statSync(p);
    if (st.isDirectory()) {
      for (const name of readdirSync(p).sort()) {
        if (name === "__pycache__" || name === "node_modules" || name.startsWith(".")) continue;
        walk(join(p, name));
      }
    } else {
      h.update(relative(ROOT, p));
      h.update(readFileSync(p));
    }
  };
  for (const p of paths) walk(join(ROOT, p));
  return h.digest("hex");
}

// ── set-up: npm packages, the Python venv ─────────────────────────────────────
function ensureNodeModules() {
  const lock = join(ROOT, "package-lock.json");
  const stamp = join(ROOT, "node_modules", ".rlf-installed");
  const want = sha(readFileSync(lock));
  if (existsSync(stamp) && readFileSync(stamp, "utf8") === want) return;
  log("installing npm packages (npm ci)");
  must("npm", ["ci", "--no-audit", "--no-fund"], "npm ci");
  writeFileSync(stamp, want);
}

function findPython() {
  for (const cand of [process.env.PYTHON, "python3.12", "python3.11", "python3", "python"]) {
    if (!cand) continue;
    const r = spawnSync(cand, ["-c", "import sys; print(sys.version_info >= (3, 11))"], { encoding: "utf8" });
    if (r.status === 0 && r.stdout.trim() === "True") return cand;
  }
  die("Python 3.11 or newer is needed (set PYTHON=/path/to/python3 if it is not on PATH)");
}

function ensureVenv() {
  const req = join(ROOT, "tools", "requirements.txt");
  const stamp = join(VENV, ".rlf-installed");
  const want = sha(readFileSync(req));
  if (existsSync(PY) && existsSync(stamp) && readFileSync(stamp, "utf8") === want) return;
  if (!existsSync(PY)) {
    log("creating the Python virtual environment .venv");
    must(findPython(), ["-m", "venv", VENV], "python -m venv");
  }
  log("installing pinned Python build and test tools into .venv");
  must(PY, ["-m", "pip", "install", "--disable-pip-version-check", "-q", "-r", req], "pip install");
  writeFileSync(stamp, want);
}

export function setup() {
  ensureNodeModules();
  ensureVenv();
}

// ── build ──────────────────────────────────────────────────────────────────────
const BUILD_INPUTS = ["py", "lessons", "site", "tools", "pyproject.toml", "package-lock.json", "vite.config.js", "vite.widget.config.js"];
// The build's knobs are inputs too: changing one rebuilds (see README, "How the site is built").
const BUILD_ENV = ["RLF_PYC_MODE", "RLF_PYTHON312"];
const buildKey = () => sha(treeHash(BUILD_INPUTS), ...BUILD_ENV.map((k) => `\0${k}=${process.env[k] ?? ""}`));

// One build at a time (a lock directory), into dist.next/, then swapped in for dist/.
function withBuildLock(fn) {
  const lock = join(ROOT, ".build-lock");
  const deadline = Date.now() + 10 * 60_000;
  const holderAlive = () => {
    try {
      process.kill(Number(readFileSync(join(lock, "pid"), "utf8")), 0);
      return true;
    } catch (err) {
      return err.code === "EPERM"; // exists but not ours; no pid file or no such process: stale
    }
  };
  for (;;) {
    try {
      mkdirSync(lock);
      writeFileSync(join(lock, "pid"), String(process.pid));
      break;
    } catch {
      const young = Date.now() - statSync(lock, { throwIfNoEntry: false })?.mtimeMs < 2000;
      if (!young && !holderAlive()) rmSync(lock, { recursive: true, force: true }); // a killed build
      else if (Date.now() > deadline) die("another build has held .build-lock for 10 minutes");
      else spawnSync("sleep", ["1"]);
    }
  }
  try {
    return fn();
  } finally {
    rmSync(lock, { recursive: true, force: true });
  }
}

export function build({ force = false } = {}) {
  const stampFile = join(DIST, ".build-stamp");
  const upToDate = () => existsSync(stampFile) && readFileSync(stampFile, "utf8") === buildKey();
  if (!force && upToDate()) {
    log("site is up to date (dist/)");
    return;
  }
  withBuildLock(() => {
    if (!force && upToDate()) return log("site is up to date (dist/, built by another run)");
    const want = buildKey();
    const next = join(ROOT, "dist.next");
    rmSync(next, { recursive: true, force: true });
    const env = { ...process.env, RLF_DIST_OUT: next };
    const t0 = Date.now();
    log("building the front page (vite)");
    must(join(ROOT, "node_modules", ".bin", "vite"), ["build", "--logLevel", "warn"], "vite build", { env });
    log("building the notebook widgets' front end (vite)");
    must(join(ROOT, "node_modules", ".bin", "vite"), ["build", "-c", join(ROOT, "vite.widget.config.js"), "--logLevel", "warn"], "vite build (widgets)", { env });
    log("building the JupyterLite site");
    must(PY, [join(ROOT, "tools", "build.py")], "the JupyterLite build", { env });
    writeFileSync(join(next, ".build-stamp"), want);
    const old = join(ROOT, "dist.old");
    rmSync(old, { recursive: true, force: true });
    if (existsSync(DIST)) renameSync(DIST, old);
    renameSync(next, DIST);
    rmSync(old, { recursive: true, force: true });
    log(`built dist/ in ${((Date.now() - t0) / 1000).toFixed(1)} s`);
  });
}

// pytest-xdist processes: one per core, two at most (PYTEST_WORKERS overrides).
const pyWorkers = () => String(process.env.PYTEST_WORKERS || Math.min(2, os.availableParallelism()));

// ── commands ──────────────────────────────────────────────────────────────────
async function start() {
  setup();
  build();
  const { serve } = await import("./serve.mjs");
  const port = Number(process.env.PORT || 8000);
  await serve({ root: DIST, port, announce: true });
}

async function test() {
  const t0 = Date.now();
  setup();
  build();
  const stages = { "set-up and build": (Date.now() - t0) / 1000 };
  const failures = [];
  const stage = (name, cmd, args, env, short) => {
    log(`── ${name}`);
    const ts = Date.now();
    const status = run(cmd, args, { env: { ...process.env, ...env } });
    stages[short] = (Date.now() - ts) / 1000;
    if (status !== 0) failures.push(name);
  };
  // One BLAS thread: on 2 shared cores, threaded OpenBLAS made small matmuls ~60x slower.
  const oneThread = { OMP_NUM_THREADS: "1", OPENBLAS_NUM_THREADS: "1", MKL_NUM_THREADS: "1" };
  // One process per core (pytest-xdist); tests that share an expensive module fixture are
  // kept on one process by an xdist_group mark (--dist loadgroup).
  stage("Python unit tests (pytest, CPython)", PY, ["-m", "pytest", "-q", "-n", pyWorkers(), "--dist", "loadgroup",
    "--durations", "12"], oneThread, "pytest");
  stage("JavaScript unit tests (vitest)", join(ROOT, "node_modules", ".bin", "vitest"), ["run"], {}, "vitest");
  const { findBrowser } = await import("./browser.mjs");
  findBrowser({ required: true }); // clear message and exit 1 when no Chromium is found
  rmSync(E2E_REPORT, { force: true }); // so the time report reads this run's or none
  stage("End-to-end tests (Playwright, headless Chromium)", join(ROOT, "node_modules", ".bin", "playwright"), [
    "test",
    "--config",
    join(ROOT, "tests", "e2e", "playwright.config.mjs"),
  ], {}, "Playwright");
  stages.total = (Date.now() - t0) / 1000;
  await reportTimes(stages).catch((err) => log(`no time report: ${err.message}`));
  if (failures.length) die(`failed: ${failures.join("; ")}`);
  log("all tests passed");
}

// reports/test-times.json: this run's stage times and Playwright's seconds per spec (from
// reports/e2e.json, when Playwright wrote one), also printed; see tools/test-times.mjs.
const E2E_REPORT = join(ROOT, "reports", "e2e.json"); // written by tests/e2e/playwright.config.mjs
async function reportTimes(stages) {
  const { e2eTimes, formatTimes, machine } = await import("./test-times.mjs");
  let e2e = null;
  try {
    if (existsSync(E2E_REPORT)) e2e = e2eTimes(JSON.parse(readFileSync(E2E_REPORT, "utf8")));
  } catch (err) {
    log(`could not read ${relative(ROOT, E2E_REPORT)}: ${err.message}`);
  }
  const round = (x) => Math.round(x * 10) / 10;
  const times = { when: new Date().toISOString(), machine: { ...machine(), load1: +os.loadavg()[0].toFixed(2) }, stages: Object.fromEntries(Object.entries(stages).map(([k, v]) => [k, round(v)])), e2e };
  mkdirSync(join(ROOT, "reports"), { recursive: true });
  writeFileSync(join(ROOT, "reports", "test-times.json"), `${JSON.stringify(times, null, 1)}\n`);
  for (const line of formatTimes(times)) log(line);
}

// The CPython suite under forced CPU kernels: OpenBLAS's per-CPU matrix kernels (Haswell is
// what AMD EPYC and AVX2 Intel machines pick; Prescott stands in for another CPU: other bits),
// numpy's own SIMD loops cut back to SSE4.2, and both rlf.nn kernel backends. Every variant
// must pass: a test that depends on one CPU's floating point fails in one of them.
export const CPU_VARIANTS = [
  { name: "openblas-haswell", env: { OPENBLAS_CORETYPE: "Haswell" } },
  { name: "openblas-prescott", env: { OPENBLAS_CORETYPE: "Prescott" } },
  { name: "sse-only", env: { OPENBLAS_CORETYPE: "Prescott", NPY_DISABLE_CPU_FEATURES: "AVX2 FMA3 AVX512F AVX512CD AVX512_SKX AVX512_CLX AVX512_CNL AVX512_ICL AVX512_SPR" } },
  { name: "kernels-portable", env: { RLF_KERNELS: "portable" } },
  { name: "kernels-blas", env: { RLF_KERNELS: "blas" } },
];

async function testCpus(args) {
  setup();
  const only = process.env.RLF_CPU_VARIANTS ? process.env.RLF_CPU_VARIANTS.split(",") : null;
  const oneThread = { OMP_NUM_THREADS: "1", OPENBLAS_NUM_THREADS: "1", MKL_NUM_THREADS: "1" };
  const failed = [];
  for (const v of CPU_VARIANTS.filter((x) => !only || only.includes(x.name))) {
    log(`── pytest with ${v.name} (${Object.entries(v.env).map(([k, x]) => `${k}=${x}`).join(" ")})`);
    const t0 = Date.now();
    const status = run(PY, ["-m", "pytest", "-q", "-p", "no:cacheprovider", "-n", pyWorkers(), "--dist", "loadgroup", ...args],
      { env: { ...process.env, ...oneThread, ...v.env } });
    log(`${v.name}: ${status === 0 ? "passed" : "FAILED"} in ${((Date.now() - t0) / 60000).toFixed(1)} min`);
    if (status !== 0) failed.push(v.name);
  }
  if (failed.length) die(`the CPython suite failed under: ${failed.join(", ")}`);
  log("the CPython suite passed under every CPU variant");
}

// The subcommands read their own command lines first, so that a bad option is told at once,
// with the usage, and not after the set-up and the build.
const prepare = () => {
  setup();
  build();
};

async function lessons(args) {
  const { runLessonsCli } = await import("./run-lessons.mjs");
  process.exit(await runLessonsCli(args, { prepare }));
}

async function grade(args) {
  const { runGradeCli } = await import("./grade.mjs");
  process.exit(await runGradeCli(args, { prepare }));
}

async function bench(args) {
  if (args.includes("--readme")) { // README's figures from the committed report: no build, no run
    const { runReadmeCli } = await import("./bench-readme.mjs");
    process.exit(runReadmeCli(args));
  }
  const { runBenchCli } = await import("./bench.mjs");
  process.exit(await runBenchCli(args, { prepare }));
}

// Watch lessons/, py/, site/ and rebuild only what changed (tools/dev.mjs).
async function devCmd() {
  setup();
  build();
  const { dev } = await import("./dev.mjs");
  await dev({ port: Number(process.env.PORT || 8000) });
}

const CLI_USAGE = `usage: node tools/cli.mjs COMMAND [options]   (npm start, npm test, npm run COMMAND)
  start                  set up, build if needed, serve the course (PORT, default 8000)
  dev                    the same, rebuilding what changes in lessons/, py/, site/ (tools/dev.mjs)
  test                   pytest, vitest and Playwright, with a time report
  test-cpus [PYTEST ARGS]  the CPython suite under forced CPU kernels (RLF_CPU_VARIANTS)
  build [--force]        the site into dist/ (--force: even when up to date)
  setup                  the npm packages and the Python venv only
  lessons [...]          run lessons headless (npm run lessons -- --help)
  grade [...]            grade submissions headless (npm run grade -- --help)
  bench [...]            benchmarks (npm run bench -- --help)
Exit status: 2 on a bad command line; otherwise the command's own.`;

// name -> [what it does with its arguments, the options it takes]; `null` options: the command
// reads its arguments itself (or passes them on: test-cpus to pytest).
const commands = {
  start: [start, {}],
  dev: [devCmd, {}],
  test: [test, {}],
  lessons: [lessons, null],
  grade: [grade, null],
  bench: [bench, null],
  "test-cpus": [testCpus, null],
  build: [(_, v) => {
    setup();
    build({ force: Boolean(v.force) });
  }, { force: { type: "boolean" } }],
  setup: [setup, {}],
};

const [cmd, ...rest] = process.argv.slice(2);
const { opts, exit } = parseOrUsage(() => {
  if (cmd === "--help" || cmd === "-h") return { help: true };
  if (!Object.hasOwn(commands, cmd ?? "")) throw new UsageError(cmd ? `unknown command ${cmd}` : "give a command");
  const options = commands[cmd][1];
  return options ? parseCommandLine(rest, { options }).values : {};
}, CLI_USAGE);
if (exit !== undefined) process.exit(exit);
await commands[cmd][0](rest, opts);
