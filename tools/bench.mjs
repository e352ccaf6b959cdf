// Benchmarks: `npm run bench [-- options]` (BENCH_USAGE below, or `npm run bench -- --help`).
// Every bench/*.py exposes run_benchmarks() -> list[dict]; each is run in CPython (.venv) and
// inside Pyodide in headless Chromium (the site's own self-hosted Pyodide), side by side in one
// run, plus the start-up of a lesson in the real JupyterLite UI. With --peers, the PyTorch peers
// in bench/peers/*.py (CleanRL DQN, SB3 PPO/DQN) run natively in their own venv .venv-peers,
// created on demand from bench/peers/requirements.txt, in the same run (`--only peers --peers`:
// the peers alone). Results: reports/bench.json, with a deep-RL summary printed at the end.
import { spawn, spawnSync } from "node:child_process";
import { createHash } from "node:crypto";
import { existsSync, mkdirSync, readFileSync, readdirSync, writeFileSync } from "node:fs";
import { loadavg } from "node:os";
import { basename, dirname, join, resolve } from "node:path";
import { fileURLToPath } from "node:url";
import { isMain, numberOption, parseCommandLine, parseOrUsage } from "./args.mjs";
import { deepSummary, formatSummary, median } from "./bench-summary.mjs";
import { machine as describeMachine } from "./test-times.mjs";
import { builtLessons, launchBrowser, waitForKernel } from "./run-lessons.mjs";
import { precompress, serve } from "./serve.mjs";
import { lessonStartNetwork } from "./bench-network.mjs";
import { venvPython } from "./venv.mjs";

const ROOT = dirname(dirname(fileURLToPath(import.meta.url)));
const PY = venvPython();
const PEERS_VENV = process.env.RLF_PEERS_VENV ? resolve(process.env.RLF_PEERS_VENV) : join(ROOT, ".venv-peers");
const PEERS_PY = venvPython(PEERS_VENV);
const PEERS_DIR = join(ROOT, "bench", "peers");

const load = () => loadavg().map((x) => +x.toFixed(2));

// A bench file's function run in a Python process: `fn(**kwargs)` of `file`, its JSON result
// printed after RESULT on stdout, whatever else the file prints (progress, warnings).
const RESULT = "@@RESULT@@";
function benchCall(file, kwargs, fn, { rlf }) {
  const code = `import json, runpy, sys; ${rlf ? 'sys.path.insert(0, "py"); ' : ""}m = runpy.run_path(sys.argv[1], run_name="bench");`
    + ` print(${JSON.stringify(RESULT)} + json.dumps(m[sys.argv[3]](**json.loads(sys.argv[2]))))`;
  return ["-c", code, file, JSON.stringify(kwargs), fn];
}

// What a bench call returned: the JSON after RESULT; `failure()` is thrown when it exited
// with an error or printed no result.
export function benchResult(status, stdout, failure) {
  const line = (stdout || "").split("\n").find((l) => l.startsWith(RESULT));
  if (status !== 0 || !line) throw new Error(failure());
  return JSON.parse(line.slice(RESULT.length));
}

function cpythonRun(file, kwargs, fn = "run_benchmarks") {
  const r = spawnSync(PY, benchCall(file, kwargs, fn, { rlf: true }), { cwd: ROOT, encoding: "utf8",
    env: { ...process.env, OMP_NUM_THREADS: "1", OPENBLAS_NUM_THREADS: "1" }, maxBuffer: 1 << 26 });
  return benchResult(r.status, r.stdout, () => `${basename(file)} failed in CPython:\n${(r.stderr || "").slice(-3000)}`);
}

// .venv-peers: torch, stable-baselines3 (never in .venv, never a course dependency). Returns the
// python to use, or null after saying why the peers are skipped (offline, no such wheel, ...), which
// the report keeps as peers.skipped.
let peersSkipped = null;
function ensurePeersVenv() {
  const req = join(PEERS_DIR, "requirements.txt");
  const stamp = join(PEERS_VENV, ".rlf-installed");
  const want = createHash("sha256").update(readFileSync(req)).digest("hex");
  if (existsSync(PEERS_PY) && existsSync(stamp) && readFileSync(stamp, "utf8") === want) return PEERS_PY;
  const skip = (why) => {
    peersSkipped = why;
    console.warn(`[bench] PyTorch peers skipped: ${why}\n[bench]   (they need PyPI once: torch with its CUDA libraries is ~3 GB installed;`
      + ` retry with network, or install by hand: ${PY} -m venv .venv-peers && .venv-peers/bin/python -m pip install -r bench/peers/requirements.txt)`);
    return null;
  };
  if (!existsSync(PEERS_PY)) {
    console.log("[bench] creating .venv-peers for the PyTorch peers (once)");
    const r = spawnSync(PY, ["-m", "venv", PEERS_VENV], { cwd: ROOT, stdio: "inherit" });
    if (r.status !== 0) return skip(`python -m venv .venv-peers failed (exit ${r.status})`);
  }
  console.log("[bench] installing bench/peers/requirements.txt into .venv-peers (torch, stable-baselines3; a few minutes the first time)");
  const r = spawnSync(PEERS_PY, ["-m", "pip", "install", "--disable-pip-version-check", "-q", "-r", req],
    { cwd: ROOT, stdio: "inherit", timeout: 30 * 60_000 });
  if (r.status !== 0) return skip(`pip install -r bench/peers/requirements.txt failed (${r.error ? r.error.message : `exit ${r.status}`})`);
  writeFileSync(stamp, want);
  return PEERS_PY;
}

// One peer script in .venv-peers; resolves to its rows. Progress goes to the terminal (stderr);
// no OMP/MKL thread variables, so that torch's default thread count is its own (the rows say
// which was used).
function peerRun(python, file, kwargs) {
  const env = { ...process.env };
  for (const k of ["OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"]) delete env[k];
  return new Promise((res, rej) => {
    const child = spawn(python, benchCall(file, kwargs, "run_benchmarks", { rlf: false }), { cwd: ROOT, env, stdio: ["ignore", "pipe", "inherit"] });
    let out = "";
    child.stdout.on("data", (d) => { out += d; });
    child.on("error", rej);
    child.on("close", (status) => {
      try {
        res(benchResult(status, out, () => `${basename(file)} failed in .venv-peers (exit ${status}; its traceback is above)`));
      } catch (err) {
        rej(err);
      }
    });
  });
}

// One Pyodide kept open for many calls (the interleaved deep-RL rounds): loaded once, then
// run(kwargs) calls run_benchmarks(**kwargs) of `file` in it.
async function pyodideSession(browser, baseUrl, file, packages) {
  const context = await browser.newContext();
  const page = await context.newPage();
  await page.goto(`${baseUrl}index.html`);
  await page.evaluate(async ({ source, packages, name }) => {
    const { loadPyodide } = await import("./lite/static/pyodide/pyodide.mjs");
    const pyodide = await loadPyodide({ indexURL: new URL("./lite/static/pyodide/", location.href).href });
    await pyodide.loadPackage(packages);
    pyodide.FS.writeFile(`/tmp/${name}`, source);
    await pyodide.runPythonAsync(`import json, runpy\nBENCH = runpy.run_path("/tmp/${name}", run_name="bench")`);
    self.rlfBenchPyodide = pyodide;
  }, { source: readFileSync(file, "utf8"), packages, name: basename(file) });
  return {
    run: (kwargs) => page.evaluate(async (kw) => {
      const pyodide = self.rlfBenchPyodide;
      pyodide.globals.set("KWARGS", JSON.stringify(kw));
      return JSON.parse(await pyodide.runPythonAsync(`json.dumps(BENCH["run_benchmarks"](**json.loads(KWARGS)))`));
    }, kwargs),
    close: () => context.close(),
  };
}

// bench/deep_bench.py with its peers, interleaved seed by seed so that the machine's load (it is
// shared) hits ours and the peers alike: for each held-out seed, our agents in Pyodide, then in
// CPython, then each peer on that seed (the peers on the first `peer_seeds` seeds only). The
// seeds are deep_bench.held_out_seeds(): none is a seed a preset was tuned on.
async function deepInterleaved({ file, spec, browser, url, python, opts, results, peerErrors }) {
  const nSeeds = opts.seeds ?? spec.seeds ?? 10;
  const seeds = cpythonRun(file, { n: nSeeds }, "held_out_seeds");
  const agents = opts.agents ?? spec.agents;
  const hold = spec.hold ?? 20;
  const peers = python ? Object.entries(spec.peers || {}).filter(([name]) => !opts.peer || name.includes(opts.peer)) : [];
  const nPeer = opts.peerSeeds ?? spec.peer_seeds ?? 3;
  console.log(`[bench] deep RL, interleaved: agents ${agents.join(", ")} on held-out seeds ${seeds.join(", ")}`
    + (peers.length ? `; peers ${peers.map(([n]) => n).join(", ")} on seeds ${seeds.slice(0, nPeer).join(", ")}` : ""));
  if (opts.parallel) return deepParallel({ file, spec, browser, url, python, opts, results, peerErrors, seeds, agents, hold, peers, nPeer });
  const session = browser ? await pyodideSession(browser, url, file, spec.packages || ["numpy"]) : null;
  const tag = (row, runtime, l0) => ({ ...row, runtime, file: basename(file), load_start: l0, load_end: load() });
  try {
    for (const [i, seed] of seeds.entries()) {
      const kwargs = { agents, seeds: [seed], hold, verbose: false, ...(opts.budget ? { budget: opts.budget } : {}) };
      if (session) {
        const l0 = load();
        for (const row of await session.run(kwargs)) results.push(tag(row, "pyodide", l0));
      }
      if (opts.cpython !== false) {
        const l0 = load();
        for (const row of cpythonRun(file, kwargs)) results.push(tag(row, "cpython", l0));
      }
      for (const [name, peerSpec] of i < nPeer ? peers : []) {
        try {
          const pk = { ...(peerSpec.kwargs || {}), seeds: [seed], ...(opts.peerAgents && "agents" in (peerSpec.kwargs || {}) ? { agents: opts.peerAgents } : {}) };
          for (const row of await peerRun(python, join(PEERS_DIR, name), pk)) results.push({ ...row, peer: true, runtime: "cpython-torch", file: `peers/${name}` });
        } catch (err) {
          console.error(`[bench] ${err.message}`);
          peerErrors.push({ file: `peers/${name}`, seed, error: err.message });
        }
      }
      const mine = results.filter((r) => r.file === basename(file) && r.seed === seed);
      console.log(`[bench]   seed ${seed} (${i + 1}/${seeds.length}), load ${load().join(" ")}: `
        + mine.map((r) => `${r.agent}/${r.runtime} ${r.seconds_to_475 ?? "FAILED"}`).join(", "));
    }
  } finally {
    if (session) await session.close();
  }
  return peers.map(([name]) => name);
}

// --parallel: every (seed, side) run at once -- one Pyodide page per seed for ours, one process
// per seed for each peer -- so that ours and the peers share the machine's load at the same
// moment (on a machine loaded by others, also far sooner than one run after another).
async function deepParallel({ file, spec, browser, url, python, opts, results, peerErrors, seeds, agents, hold, peers, nPeer }) {
  const tag = (row, runtime, l0) => ({ ...row, runtime, file: basename(file), load_start: l0, load_end: load(), parallel: true });
  const jobs = [];
  for (const [i, seed] of seeds.entries()) {
    const kwargs = { agents, seeds: [seed], hold, verbose: false, ...(opts.budget ? { budget: opts.budget } : {}) };
    if (browser) {
      jobs.push((async () => {
        const session = await pyodideSession(browser, url, file, spec.packages || ["numpy"]);
        try {
          const l0 = load();
          const rows = await session.run(kwargs);
          for (const row of rows) results.push(tag(row, "pyodide", l0));
          console.log(`[bench]   pyodide seed ${seed}: ${rows.map((r) => `${r.agent} ${r.seconds_to_475 ?? "FAILED"}`).join(", ")} (load ${load().join(" ")})`);
        } finally {
          await session.close();
        }
      })());
    }
    for (const [name, peerSpec] of i < nPeer ? peers : []) {
      const pk = { ...(peerSpec.kwargs || {}), seeds: [seed], ...(opts.peerAgents && "agents" in (peerSpec.kwargs || {}) ? { agents: opts.peerAgents } : {}) };
      jobs.push(peerRun(python, join(PEERS_DIR, name), pk).then(
        (rows) => { for (const row of rows) results.push({ ...row, peer: true, runtime: "cpython-torch", file: `peers/${name}`, parallel: true }); },
        (err) => { console.error(`[bench] ${err.message}`); peerErrors.push({ file: `peers/${name}`, seed, error: err.message }); }));
    }
  }
  await Promise.all(jobs);
  return peers.map(([name]) => name);
}

async function pyodideRun(browser, baseUrl, file, kwargs, packages) {
  const context = await browser.newContext();
  const page = await context.newPage();
  try {
    await page.goto(`${baseUrl}index.html`);
    const source = readFileSync(file, "utf8");
    return await page.evaluate(async ({ source, kwargs, packages, name }) => {
      const { loadPyodide } = await import("./lite/static/pyodide/pyodide.mjs");
      const pyodide = await loadPyodide({ indexURL: new URL("./lite/static/pyodide/", location.href).href });
      await pyodide.loadPackage(packages);
      pyodide.FS.writeFile(`/tmp/${name}`, source);
      pyodide.globals.set("KWARGS", JSON.stringify(kwargs));
      const out = await pyodide.runPythonAsync(`import json, runpy\nm = runpy.run_path("/tmp/${name}", run_name="bench")\njson.dumps(m["run_benchmarks"](**json.loads(KWARGS)))`);
      return JSON.parse(out);
    }, { source, kwargs, packages, name: basename(file) });
  } finally {
    await context.close();
  }
}

// The server's own log of what it sent: the ground truth for bytes on the wire and the timeline
// of a start-up (it also sees the kernel worker's and the service worker's requests).
function recordServer(server) {
  const log = [];
  server.on("request", (req, res) => {
    const t = Date.now();
    // the body as sent: gzip-encoded where the server compressed it, nothing for a 304
    res.on("finish", () => log.push({ t, end: Date.now(), path: (req.url || "").split("?")[0], status: res.statusCode,
      bytes: res.statusCode === 200 && req.method !== "HEAD" ? Number(res.getHeader("content-length") || 0) : 0 }));
  });
  return log;
}

// Where the start-up time went, as marks in seconds after navigation, read from the browser
// itself (a warm visit asks the network for almost nothing, so the server's log cannot say):
//   worker_started    the kernel's worker was created (early, by lite/rlf-kernel-prewarm.js)
//   stdlib_loaded     the worker has Pyodide's runtime and stdlib (response end)
//   packages_fetched  the last start package arrived (they are unpacked after that)
//   kernel_asked      the notebook app asked for a kernel (it adopts the early worker)
//   kernel_idle       the kernel reported idle
//   interactive       `import numpy` done
// plus `adopted` (the early worker was used) and null for a mark that did not happen.
const KERNEL_WORKER = "/pyodide-kernel-extension/static/";
export function startupMarks({ t0, tIdle, tReady, prewarm, worker }) {
  const at = (epochMs) => (Number.isFinite(epochMs) ? +((epochMs - t0) / 1000).toFixed(3) : null);
  const fromFrame = (ms) => (prewarm && Number.isFinite(ms) ? prewarm.origin + ms : NaN);
  const entries = (worker && worker.entries) || [];
  const end = (re) => Math.max(...entries.filter(([name]) => re.test(name.split("?")[0])).map(([, , e]) => worker.origin + e), -Infinity);
  return {
    worker_started: at(fromFrame(prewarm && prewarm.at && prewarm.at.worker)),
    stdlib_loaded: at(end(/\/python_stdlib\.zip$/)),
    packages_fetched: at(end(/\.whl$/)),
    kernel_asked: at(fromFrame(prewarm && prewarm.at && prewarm.at.adopted)),
    kernel_idle: at(tIdle),
    interactive: at(tReady),
    adopted: Boolean(prewarm && prewarm.adopted),
  };
}

async function browserTimings(page, frame) {
  const prewarm = await frame.evaluate(() => (self.rlfPrewarm ? { origin: performance.timeOrigin, ...self.rlfPrewarm } : null));
  const kw = page.workers().find((w) => w.url().includes(KERNEL_WORKER));
  const worker = kw ? await kw.evaluate(() => ({ origin: performance.timeOrigin,
    entries: performance.getEntriesByType("resource").map((e) => [e.name, e.startTime, e.responseEnd]) })).catch(() => null) : null;
  return { prewarm, worker };
}

// Open a lesson as a student does (lesson.html: the course's page, its service worker, the
// notebook app in an iframe) and wait until it is interactive: kernel idle and numpy imported.
async function openLesson(page, baseUrl, id, log, timeoutMs = 240_000) {
  const from = log.length;
  const t0 = Date.now();
  await page.goto(`${baseUrl}lesson.html?id=${encodeURIComponent(id)}`);
  let frame;
  for (const deadline = Date.now() + timeoutMs; !frame; await new Promise((r) => setTimeout(r, 50))) {
    frame = page.frames().find((f) => f.url().includes("/lite/notebooks/"));
    if (Date.now() > deadline) throw new Error("the lesson page never opened the notebook");
  }
  await waitForKernel(frame, timeoutMs);
  const tIdle = Date.now();
  const reply = await frame.evaluate(async () => {
    const kernel = window.jupyterapp.shell.currentWidget.sessionContext.session.kernel;
    const future = kernel.requestExecute({ code: "import numpy", store_history: false });
    return (await future.done).content.status;
  });
  if (reply !== "ok") throw new Error(`import numpy: ${reply}`);
  const tReady = Date.now();
  const timings = await browserTimings(page, frame);
  await new Promise((r) => setTimeout(r, 200)); // let the last responses finish into the log
  const sent = log.slice(from).filter((r) => r.t <= tReady);
  return { interactive_seconds: (tReady - t0) / 1000, kernel_idle_seconds: (tIdle - t0) / 1000,
    mb_transferred: +(sent.reduce((s, r) => s + r.bytes, 0) / 1e6).toFixed(2), requests: sent.length,
    marks: startupMarks({ t0, tIdle, tReady, ...timings }),
    // every request the server answered: [start s, duration s, path, bytes]
    timeline: sent.map((r) => [+((r.t - t0) / 1000).toFixed(3), +((r.end - r.t) / 1000).toFixed(3), r.path, r.bytes]) };
}

function watchExternal(context, baseUrl) {
  const external = [];
  const origin = new URL(baseUrl).origin;
  context.on("request", (req) => {
    const url = req.url();
    if (!(url.startsWith(origin) || url.startsWith("data:") || url.startsWith("blob:"))) external.push(url);
  });
  return external;
}

// Cold: a fresh browser context (empty HTTP cache, no service worker). Warm: the same context
// navigates to the lesson again once the first visit has saved the course for offline use.
async function lessonStartup(browser, baseUrl, log, repeats) {
  const lesson = builtLessons()[0];
  const rows = [];
  for (let i = 0; i < repeats; i++) {
    const context = await browser.newContext();
    // Watched, not routed: Playwright's routing turns the HTTP cache off, and a warm visit is
    // about that cache (the service worker revalidates: 304s). Any request off the site fails
    // the run (the build is self-hosted; this network reaches nothing outside anyway).
    const external = watchExternal(context, baseUrl);
    const page = await context.newPage();
    try {
      for (const visit of ["cold", "warm"]) {
        const r = await openLesson(page, baseUrl, lesson.name, log);
        if (external.length) throw new Error(`requests off the site: ${external.slice(0, 5).join(", ")}`);
        rows.push({ name: "lesson-start", lesson: lesson.name, runtime: "jupyterlite", visit, repeat: i, ...r, ok: true });
        console.log(`[bench]   ${visit}: interactive ${r.interactive_seconds.toFixed(1)} s, ${r.mb_transferred} MB`);
        if (visit === "cold") {
          await page.waitForFunction(() => JSON.parse(localStorage.getItem("rlf.offline/1") || "null")?.complete,
            null, { timeout: 180_000, polling: 250 });
        }
      }
    } finally {
      await context.close();
    }
  }
  for (const visit of ["cold", "warm"]) {
    const mine = rows.filter((r) => r.visit === visit);
    const marks = Object.fromEntries(Object.keys(mine[0].marks).filter((k) => k !== "adopted")
      .map((k) => [k, median(mine.map((r) => r.marks[k]))]));
    marks.adopted = mine.filter((r) => r.marks.adopted).length;
    rows.push({ name: "lesson-start-median", lesson: lesson.name, runtime: "jupyterlite", visit, repeats: mine.length,
      interactive_seconds: median(mine.map((r) => r.interactive_seconds)),
      kernel_idle_seconds: median(mine.map((r) => r.kernel_idle_seconds)),
      mb_transferred: median(mine.map((r) => r.mb_transferred)), marks });
  }
  return rows;
}

// rlf.viz.GridWorldWidget in a lesson notebook (issue 15's figures): click-to-redraw latency for
// a state click (the kernel computes the state's Q-values and backup, the view redraws) and for
// a slider change (the kernel retrains the same 1,000 episodes), and the view's redraws per
// second while Play trains in the background. Goals: click median <= 100 ms, >= 10 updates/s.
async function widgetLatency(browser, baseUrl, log) {
  const context = await browser.newContext();
  const external = watchExternal(context, baseUrl);
  const page = await context.newPage();
  const pct = (xs, p) => { const v = [...xs].sort((a, b) => a - b); return +v[Math.min(v.length - 1, Math.floor(p * v.length))].toFixed(1); };
  try {
    await openLesson(page, baseUrl, builtLessons()[0].name, log);
    const frame = page.frames().find((f) => f.url().includes("/lite/notebooks/"));
    const l0 = load();
    // every widget in the same notebook: one command timed from the event to the frame that
    // drew the kernel's answer, and the redraws a second that showed new data while Play ran
    const r = await frame.evaluate(async () => {
      const app = window.jupyterapp;
      const nb = app.shell.currentWidget.content;
      const sleep = (ms) => new Promise((res) => setTimeout(res, ms));
      const run = async (source, testid, ready = (root) => root.getAttribute("data-ack") !== null) => {
        const index = nb.model.cells.length;
        nb.model.sharedModel.insertCell(index, { cell_type: "code", source, metadata: {}, outputs: [], execution_count: null });
        nb.activeCellIndex = index;
        await app.commands.execute("notebook:run-cell");
        let root = null;
        for (let t = 0; !(root = [...document.querySelectorAll(`[data-testid=${testid}]`)].pop()) || !ready(root); t++) {
          if (t > 3000) throw new Error(`${testid} never rendered`);
          await sleep(10);
        }
        return root;
      };
      const timed = async (root, fire, drawn = () => true) => {
        const want = Number(root.getAttribute("data-ack")) + 1;
        const t0 = performance.now();
        fire();
        while (Number(root.getAttribute("data-ack")) < want || !drawn()) await sleep(1);
        await new Promise((res) => requestAnimationFrame(() => res()));
        return performance.now() - t0;
      };
      // Play for 5 s, watching count(): redraws that showed a new count, between the first and the last
      const playRate = async (play, count) => {
        const seen = [];
        let last = count();
        play.click();
        for (const t0 = performance.now(); performance.now() - t0 < 5000;) {
          await sleep(2);
          const c = count();
          if (c !== last) seen.push([performance.now(), c]);
          last = c;
        }
        play.click();
        const span = (seen.at(-1)[0] - seen[0][0]) / 1000;
        return { updates_per_s: (seen.length - 1) / span, episodes_per_s: (seen.at(-1)[1] - seen[0][1]) / span };
      };
      const grid = await run("from rlf.viz import GridWorldWidget\nw = GridWorldWidget(seed=0, chunk=1000)\nw.train()\nw", "gridworld-widget",
        (root) => root.querySelector("[data-testid=q-cell-0]"));
      const click = [];
      for (let k = 0; k < 200; k++) {
        const cell = grid.querySelector(`[data-testid=q-cell-${(k * 5) % 16}]`);
        click.push(await timed(grid, () => cell.dispatchEvent(new MouseEvent("click", { bubbles: true }))));
      }
      const slider = [];
      const input = grid.querySelector("[data-testid=gw-alpha]");
      for (let k = 0; k < 20; k++) {
        slider.push(await timed(grid, () => {
          input.value = String(k % 2 ? 0.1 : 0.2);
          input.dispatchEvent(new Event("change", { bubbles: true }));
        }));
      }
      const gridPlay = await playRate(grid.querySelector("[data-testid=gw-play]"), () => Number(grid.getAttribute("data-episodes")));
      const backup = await run("from rlf.viz import BackupWidget\nfrom rlf.envs import five_by_five\nbw = BackupWidget(five_by_five(), gamma=0.9)\nbw.sweep(5)\nbw", "backup-widget");
      const backupClick = [];
      for (let k = 0; k < 100; k++) {
        const s = (k * 7) % 25;
        const cell = backup.querySelector(`[data-testid=bw-state-${s}]`);
        backupClick.push(await timed(backup, () => cell.click(), () => backup.querySelector("[data-testid=bw-diagram]").getAttribute("data-state") === String(s)));
      }
      const bandit = await run("from rlf.viz import BanditWidget\nbd = BanditWidget('thompson', 'bernoulli', means=[0.1, 0.3, 0.7, 0.2, 0.5], seed=0)\nbd", "bandit-widget",
        (root) => root.querySelector("[data-testid=bandit-pull-0]"));
      const arms = bandit.querySelector("[data-testid=bd-arms]");
      const pulls = [];
      for (let k = 0; k < 60; k++) {
        const want = String(k + 1);
        pulls.push(await timed(bandit, () => arms.querySelector(`[data-testid=bandit-pull-${k % 5}]`).click(), () => arms.getAttribute("data-t") === want));
      }
      const curve = await run("import numpy as np\nfrom rlf.viz import LearningCurveWidget\ndef walk(seed=0):\n    rng = np.random.default_rng(seed)\n    while True:\n        yield {'return': float(rng.normal())}\nlc = LearningCurveWidget(lambda: walk(0), window=20)\nlc", "curve-widget");
      const chart = curve.querySelector("[data-testid=lc-chart]");
      const curvePlay = await playRate(curve.querySelector("[data-testid=lc-play]"), () => Number(chart.getAttribute("data-points")));
      return { click, slider, ...gridPlay, backupClick, pulls, curve_updates_per_s: curvePlay.updates_per_s, curve_episodes_per_s: curvePlay.episodes_per_s };
    });

    if (external.length) throw new Error(`requests off the site: ${external.slice(0, 5).join(", ")}`);
    const latency = (name, what, ms, goal) => ({ name, runtime: "jupyterlite", what, n: ms.length,
      median_ms: pct(ms, 0.5), p95_ms: pct(ms, 0.95), ...(goal ? { goal_median_ms: goal } : {}) });
    const rate = (name, what, updates, episodes) => ({ name, runtime: "jupyterlite", what,
      updates_per_s: +updates.toFixed(1), episodes_per_s: Math.round(episodes), goal_updates_per_s: 10 });
    const rows = [
      latency("widget-click", "state click -> Q-values + backup redrawn", r.click, 100),
      latency("widget-slider", "alpha change -> 1,000 episodes retrained, redrawn", r.slider),
      rate("widget-play", "redraws per second while Play trains", r.updates_per_s, r.episodes_per_s),
      latency("widget-backup-click", "BackupWidget: state click -> its backup diagram redrawn (5x5 grid)", r.backupClick, 100),
      latency("widget-bandit-pull", "BanditWidget: arm pull -> its Plotly charts redrawn (5 arms)", r.pulls),
      rate("widget-curve-play", "LearningCurveWidget: redraws per second while Play runs", r.curve_updates_per_s, r.curve_episodes_per_s),
    ].map((row) => ({ ...row, load_start: l0, load_end: load() }));
    for (const row of rows) console.log(`[bench]   ${row.name}: ${row.median_ms != null ? `median ${row.median_ms} ms, p95 ${row.p95_ms} ms` : `${row.updates_per_s} updates/s, ${row.episodes_per_s} episodes/s`}`);
    return rows;
  } finally {
    await context.close();
  }
}

// The grader of another revision (`--baseline REV`), for a before/after in one run: REV's
// tools/, py/ and site/src/shell/ from git, with this checkout's .venv, node_modules, dist/ and
// build/ (so it grades against the current build of the site).
async function baselineGrader(rev) {
  const { mkdtempSync, symlinkSync } = await import("node:fs");
  const { tmpdir } = await import("node:os");
  const dir = mkdtempSync(join(tmpdir(), "rlf-bench-baseline-"));
  const tar = spawnSync("sh", ["-c", `git archive "$1" tools py site/src/shell | tar -x -C "$2"`, "sh", rev, dir], { cwd: ROOT, encoding: "utf8" });
  if (tar.status !== 0) throw new Error(`--baseline ${rev}: ${tar.stderr.trim()}`);
  for (const name of [".venv", "node_modules", "dist", "build"]) symlinkSync(join(ROOT, name), join(dir, name));
  const sha = spawnSync("git", ["rev-parse", "--short", rev], { cwd: ROOT, encoding: "utf8" }).stdout.trim();
  return { sha, runGradeCli: (await import(join(dir, "tools", "grade.mjs"))).runGradeCli };
}

// A cell that prints as fast as it can (issue 33): how long the page takes to answer (a round
// trip into the page), the Stop click, and Stop to Python ready again (the loop never checks
// stop_requested(), so Stop restarts Python after its grace; the kernel caps and coalesces the
// output, site/lite/rlf_output_limit.py). Before that cap the page froze and Stop could not be clicked.
async function printFlood(browser, baseUrl, log) {
  const lesson = builtLessons()[0];
  const context = await browser.newContext();
  const page = await context.newPage();
  try {
    await openLesson(page, baseUrl, lesson.name, log);
    const frame = page.frames().find((f) => f.url().includes("/lite/notebooks/"));
    await frame.evaluate(() => {
      const nb = window.jupyterapp.shell.currentWidget.content;
      const i = nb.model.cells.length;
      nb.model.sharedModel.insertCell(i, { cell_type: "code", source: "i = 0\nwhile True:\n    print(i)\n    i += 1", metadata: {}, outputs: [], execution_count: null });
      nb.activeCellIndex = i;
      window.jupyterapp.commands.execute("notebook:run-cell");
    });
    await page.waitForFunction(() => document.getElementById("kernel-status").dataset.status === "busy", null, { timeout: 60_000 });
    await new Promise((r) => setTimeout(r, 3000)); // the flood runs
    const lags = [];
    for (let k = 0; k < 5; k++) {
      const t = Date.now();
      await page.evaluate(() => new Promise((r) => setTimeout(r, 0)));
      lags.push((Date.now() - t) / 1000);
    }
    const t0 = Date.now();
    await page.click("#stop", { timeout: 120_000 });
    const tClick = Date.now();
    await page.waitForFunction(() => document.getElementById("kernel-status").dataset.status === "idle"
      && !document.getElementById("lesson-alert").hidden, null, { timeout: 120_000, polling: 100 });
    const tIdle = Date.now();
    const row = { name: "print-flood", lesson: lesson.name, runtime: "jupyterlite",
      page_round_trip_median_seconds: median(lags), stop_click_seconds: (tClick - t0) / 1000,
      stop_to_ready_seconds: (tIdle - t0) / 1000, ok: true };
    console.log(`[bench]   print flood: page round trip ${row.page_round_trip_median_seconds.toFixed(3)} s, `
      + `Stop click ${row.stop_click_seconds.toFixed(2)} s, Stop to ready ${row.stop_to_ready_seconds.toFixed(1)} s`);
    return [row];
  } finally {
    await context.close();
  }
}

// Grading throughput with isolation on: a batch of submissions of two lessons (the example
// lesson s3 and 09-gate-corner; honest, blank and partly right), each attempt in a browser (or,
// with --ahead, a fresh context) and kernel of its own, judged outside it, `--jobs` at a time (default 2). Reports submissions per minute,
// the median seconds per submission and per phase, and the load. With `--baseline REV`, REV's
// grader and this one, interleaved run by run (both with nothing opened ahead).
async function gradeThroughput(opts) {
  const { mkdtempSync, copyFileSync } = await import("node:fs");
  const { tmpdir } = await import("node:os");
  const { runGradeCli } = await import("./grade.mjs");
  const dir = mkdtempSync(join(tmpdir(), "rlf-bench-grade-"));
  const grader = join(dir, "grader");
  const made = spawnSync(PY, ["-m", "rlf.judge.assign", "--mode", "both", join(ROOT, "tests", "fixtures", "grading", "example_lesson.md"),
    "--out", join(dir, "release"), "--grader-dir", grader], { cwd: ROOT, env: { ...process.env, PYTHONPATH: join(ROOT, "py") }, encoding: "utf8" });
  if (made.status !== 0) throw new Error(`assigning the example lesson failed: ${made.stderr}`);
  copyFileSync(join(ROOT, "build", "grader", "09-gate-corner.master.json"), join(grader, "09-gate-corner.master.json"));
  const subs = join(dir, "subs");
  mkdirSync(subs);
  const fix = join(ROOT, "tests", "fixtures", "grading");
  const n = opts.gradeN || 4;
  for (let i = 0; i < n; i++) {
    for (const kind of ["honest", "blank", "partial"]) copyFileSync(join(fix, `${kind}.ipynb`), join(subs, `s${kind}${i}__example_lesson.ipynb`));
    copyFileSync(join(ROOT, "build", "instructor", "09-gate-corner.ipynb"), join(subs, `r${i}__09-gate-corner.ipynb`));
    copyFileSync(join(ROOT, "dist", "lite", "files", "lessons", "09-gate-corner.ipynb"), join(subs, `u${i}__09-gate-corner.ipynb`));
  }
  // The grader's default (no contexts opened ahead) and its peer setting (one opened ahead per
  // job, the default until 2026-12-18), interleaved run by run so that the load hits both.
  const jobs = opts.jobs || 2;
  const base = opts.baseline ? await baselineGrader(opts.baseline) : null;
  const settings = base ? [{ code: base.sha, run: base.runGradeCli, ahead: 0 }, { code: "current", run: runGradeCli, ahead: 0 }]
    : (opts.ahead != null ? [opts.ahead] : [0, jobs]).map((ahead) => ({ code: "current", run: runGradeCli, ahead }));
  const rows = [];
  for (let rep = 0; rep < (opts.gradeRepeats || 2); rep++) {
    for (const { code, run, ahead } of settings) {
      const l0 = load();
      const out = join(dir, `out-${rep}-${code}-${ahead}`);
      const status = await run([subs, "--out", out, "--grader-dir", grader, "--student-from", "filename",
        "--jobs", String(jobs), "--ahead", String(ahead)]);
      const summary = JSON.parse(readFileSync(join(out, "summary.json"), "utf8"));
      const recs = readdirSync(join(out, "records")).map((f) => JSON.parse(readFileSync(join(out, "records", f), "utf8")));
      const phases = {};
      for (const r of recs) for (const [k, v] of Object.entries(r.phases || {})) (phases[k] ||= []).push(v);
      const row = { bench: "grade-throughput", runtime: "pyodide", grader: code,
        isolation: code === "current" ? `${ahead ? "fresh context" : "browser on an emptied profile"} + kernel per attempt, no drive; judged outside`
          : `as in ${code} (a profile per job, storage cleared between attempts); judged outside`,
        exit_status: status, submissions: summary.submissions, jobs, ahead, repeat: rep, seconds: +summary.seconds.toFixed(1),
        per_minute: +summary.per_minute.toFixed(2), median_seconds: median(recs.map((r) => r.seconds || 0)),
        phase_median_seconds: Object.fromEntries(Object.entries(phases).map(([k, v]) => [k, +median(v).toFixed(2)])),
        not_graded: recs.filter((r) => !r.report).length, load_start: l0, load_end: load() };
      console.log(`[bench] grading (${code}): ${row.submissions} submissions in ${row.seconds} s, ${row.per_minute}/min (${jobs} jobs, ${ahead} ahead), load ${l0.join(" ")} -> ${row.load_end.join(" ")}`);
      rows.push(row);
    }
  }
  return rows;
}

export const BENCH_USAGE = `usage: npm run bench [-- options]
  --out FILE             the report (default reports/bench.json)
  --only NAME            only the bench files whose name contains NAME, or one of lesson-start,
                         widget, print-flood, grade (default: everything)
  --skip-pyodide         no browser: CPython only
  --repeats N            lesson start-up visits (default 3)
  --root DIR             serve another built site (a before/after run)
 deep RL (bench/deep_bench.py):
  --agents A,B           which agents, e.g. dqn,ppo
  --seeds N              held-out seeds for ours
  --budget STEPS         our step budget (smoke runs)
  --parallel             all seeds' runs at once (ours in Pyodide, peers)
  --skip-cpython         ours in Pyodide only
  --peers                also the PyTorch peers (bench/peers, in .venv-peers)
  --peer NAME            only peer files whose name contains NAME
  --peer-agents A,B      the peers' agents, e.g. ppo
  --peer-seeds N         of the held-out seeds, how many the peers run
 grading (--only grade):
  --jobs N               submissions at a time (default 2)
  --grade-n N            copies of each of the 5 kinds of submission (default 4)
  --ahead N              only this --ahead (default: 0 and --jobs, interleaved)
  --grade-repeats N      runs of each setting (default 2)
  --baseline REV         REV's grader against the current one
 lesson start-up (--only lesson-start):
  --network A,B          over throttled links: 10mbit, 3g (tools/bench-network.mjs)
  --throttled-repeats N  visits per slow link (default 1)
  --lesson ID            which lesson (default the first)
 README figures: npm run bench -- --readme [--from REPORT] [--check]  (tools/bench-readme.mjs)
  --help                 this text
Exit status: 0, 1 when a peer failed, 2 on bad arguments.`;

const BENCH_OPTIONS = Object.fromEntries([
  ...["out", "only", "repeats", "root", "agents", "seeds", "budget", "peer", "peer-agents", "peer-seeds", "jobs", "grade-n",
    "ahead", "grade-repeats", "baseline", "network", "throttled-repeats", "lesson"].map((k) => [k, { type: "string" }]),
  ...["skip-pyodide", "parallel", "skip-cpython", "peers"].map((k) => [k, { type: "boolean" }]),
]);

// The bench's options from its command line; a bad one throws a UsageError.
export function parseBenchArgs(argv) {
  const { values: v } = parseCommandLine(argv, { options: BENCH_OPTIONS });
  const list = (k) => (v[k] === undefined ? undefined : v[k].split(","));
  const opts = { help: v.help, out: v.out ? resolve(v.out) : join(ROOT, "reports", "bench.json"), only: v.only ?? null,
    pyodide: !v["skip-pyodide"], repeats: numberOption(v, "repeats") ?? 3, parallel: v.parallel, cpython: v["skip-cpython"] ? false : undefined,
    peers: v.peers, peer: v.peer, peerAgents: list("peer-agents"), seeds: numberOption(v, "seeds"), peerSeeds: numberOption(v, "peer-seeds"),
    budget: numberOption(v, "budget"), agents: list("agents"), jobs: numberOption(v, "jobs"), gradeN: numberOption(v, "grade-n"),
    ahead: numberOption(v, "ahead"), gradeRepeats: numberOption(v, "grade-repeats"), network: list("network"),
    throttledRepeats: numberOption(v, "throttled-repeats"), lesson: v.lesson, root: v.root ? resolve(v.root) : undefined, baseline: v.baseline };
  return Object.fromEntries(Object.entries(opts).filter(([, x]) => x !== undefined)); // as if never given
}

// `prepare` runs once the arguments are known to be good (tools/cli.mjs: set-up and build).
export async function runBenchCli(argv, { prepare } = {}) {
  const { opts, exit } = parseOrUsage(() => parseBenchArgs(argv), BENCH_USAGE);
  if (exit !== undefined) return exit;
  prepare?.();
  const dir = join(ROOT, "bench");
  const files = (existsSync(dir) ? readdirSync(dir) : []).filter((f) => f.endsWith(".py") && !f.startsWith("_"))
    .filter((f) => !opts.only || f.includes(opts.only)).map((f) => join(dir, f));
  const results = [];
  const peerErrors = [];
  const loadStart = load();
  const siteRoot = opts.root || join(ROOT, "dist");
  const { server, url } = await serve({ root: siteRoot, port: 0 });
  const log = recordServer(server);
  await precompress(siteRoot); // the server's gzip and ETags are made before any visit
  const browser = opts.pyodide ? await launchBrowser() : null;
  const machine = { ...describeMachine(), load_start: loadStart, ...(browser ? { browser: `chromium ${browser.version()}` } : {}),
    ...(opts.root ? { site: opts.root } : {}) };
  console.log(`[bench] machine: ${machine.cpu}, ${machine.cpus} cpus, ${machine.memory_gb} GB; load average ${loadStart.join(" ")}`);
  const peersDone = new Set();
  try {
    const python = opts.peers ? ensurePeersVenv() : null;
    for (const file of files) {
      const specFile = file.replace(/\.py$/, ".json");
      const spec = existsSync(specFile) ? JSON.parse(readFileSync(specFile, "utf8")) : {};
      if (spec.interleave) {
        for (const name of await deepInterleaved({ file, spec, browser, url, python, opts, results, peerErrors })) peersDone.add(name);
        continue;
      }
      console.log(`[bench] ${basename(file)}: CPython`);
      let l0 = load();
      for (const row of cpythonRun(file, spec.kwargs || {})) results.push({ ...row, runtime: "cpython", file: basename(file), load_start: l0 });
      if (browser) {
        console.log(`[bench] ${basename(file)}: Pyodide (headless Chromium)`);
        l0 = load();
        for (const row of await pyodideRun(browser, url, file, spec.pyodide_kwargs || spec.kwargs || {}, spec.packages || ["numpy"])) {
          results.push({ ...row, runtime: "pyodide", file: basename(file), load_start: l0 });
        }
      }
    }
    const peerFiles = python ? readdirSync(PEERS_DIR).filter((f) => f.endsWith(".py") && !f.startsWith("_")
      && !peersDone.has(f) && (!opts.peer || f.includes(opts.peer))).sort() : [];
    for (const name of peerFiles) {
      const file = join(PEERS_DIR, name);
      const specFile = file.replace(/\.py$/, ".json");
      const spec = existsSync(specFile) ? JSON.parse(readFileSync(specFile, "utf8")) : {};
      console.log(`[bench] peers/${name}: CPython + PyTorch (.venv-peers, native)`);
      try {
        const kwargs = { ...(spec.kwargs || {}), ...(opts.peerAgents ? { agents: opts.peerAgents } : {}) };
        for (const row of await peerRun(python, file, kwargs)) results.push({ ...row, peer: true, runtime: "cpython-torch", file: `peers/${name}` });
      } catch (err) {
        console.error(`[bench] ${err.message}`);
        peerErrors.push({ file: `peers/${name}`, error: err.message });
      }
    }
    if (browser && opts.only === "lesson-start" && opts.network) {
      results.push(...(await lessonStartNetwork({ browser, upstream: url, networks: opts.network,
        lesson: opts.lesson || builtLessons()[0].name, repeats: opts.repeats, throttledRepeats: opts.throttledRepeats,
        openLesson, watchExternal, load })));
    } else if (browser && (!opts.only || opts.only === "lesson-start")) {
      console.log("[bench] lesson start-up in JupyterLite");
      results.push(...(await lessonStartup(browser, url, log, opts.repeats)));
    }
    if (browser && (!opts.only || opts.only === "widget")) {
      console.log("[bench] GridWorldWidget in a lesson notebook");
      results.push(...(await widgetLatency(browser, url, log)));
    }
    if (browser && (!opts.only || opts.only === "print-flood")) {
      console.log("[bench] Stop under a print flood");
      results.push(...(await printFlood(browser, url, log)));
    }
    if (opts.pyodide && (!opts.only || opts.only === "grade")) {
      console.log("[bench] grading throughput (a browser or fresh context and a kernel per attempt)");
      results.push(...(await gradeThroughput(opts)));
    }
  } finally {
    if (browser) await browser.close();
    server.close();
  }
  machine.load_end = load();
  const summary = deepSummary(results, machine);
  const report = { schema: "rlf.bench/1", date: new Date().toISOString(), argv, machine,
    results, deep_summary: summary, ...(opts.peers ? { peers: { ran: results.some((r) => r.peer), skipped: peersSkipped, errors: peerErrors } } : {}) };
  mkdirSync(dirname(opts.out), { recursive: true });
  writeFileSync(opts.out, JSON.stringify(report, null, 1) + "\n");
  for (const r of results) console.log(JSON.stringify(r));
  const text = formatSummary(summary);
  if (text) console.log(`\n${text}\n`);
  console.log(`[bench] written to ${opts.out} (load average at start ${loadStart.join(" ")}, at end ${report.machine.load_end.join(" ")})`);
  return peerErrors.length ? 1 : 0;
}

if (isMain(import.meta.url)) process.exit(await runBenchCli(process.argv.slice(2))); // the site built already
