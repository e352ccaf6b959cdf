// Benchmarks: `npm run bench [-- --only NAME] [--skip-pyodide] [--peers] [--out FILE]`.
// Every bench/*.py exposes run_benchmarks() -> list[dict]; each is run in CPython (.venv) and
// inside Pyodide in headless Chromium (the site's own self-hosted Pyodide), side by side in one
// run, plus the start-up of a lesson in the real JupyterLite UI. With --peers, the PyTorch peers
// in bench/peers/*.py (CleanRL DQN, SB3 PPO/DQN) run natively in their own venv .venv-peers,
// created on demand from bench/peers/requirements.txt, in the same run (`--only peers --peers`:
// the peers alone). Results: reports/bench.json, with a deep-RL summary printed at the end.
import { spawnSync } from "node:child_process";
import { createHash } from "node:crypto";
import { existsSync, mkdirSync, readFileSync, readdirSync, writeFileSync } from "node:fs";
import { cpus, loadavg, totalmem } from "node:os";
import { basename, dirname, join, resolve } from "node:path";
import { fileURLToPath } from "node:url";
import { deepSummary, formatSummary } from "./bench-summary.mjs";
import { builtLessons, launchBrowser, runNotebook } from "./run-lessons.mjs";
import { serve } from "./serve.mjs";

const ROOT = dirname(dirname(fileURLToPath(import.meta.url)));
const PY = join(ROOT, ".venv", "bin", "python");
const PEERS_VENV = process.env.RLF_PEERS_VENV ? resolve(process.env.RLF_PEERS_VENV) : join(ROOT, ".venv-peers");
const PEERS_PY = join(PEERS_VENV, "bin", "python");
const PEERS_DIR = join(ROOT, "bench", "peers");

const load = () => loadavg().map((x) => +x.toFixed(2));

function cpythonRun(file, kwargs) {
  const code = `import json, runpy, sys; sys.path.insert(0, "py"); m = runpy.run_path(sys.argv[1], run_name="bench");`
    + ` print("@@RESULT@@" + json.dumps(m["run_benchmarks"](**json.loads(sys.argv[2]))))`;
  const r = spawnSync(PY, ["-c", code, file, JSON.stringify(kwargs)], { cwd: ROOT, encoding: "utf8",
    env: { ...process.env, OMP_NUM_THREADS: "1", OPENBLAS_NUM_THREADS: "1" }, maxBuffer: 1 << 26 });
  const line = (r.stdout || "").split("\n").find((l) => l.startsWith("@@RESULT@@"));
  if (r.status !== 0 || !line) throw new Error(`${basename(file)} failed in CPython:\n${(r.stderr || "").slice(-3000)}`);
  return JSON.parse(line.slice("@@RESULT@@".length));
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

// One peer script in .venv-peers. Progress goes to the terminal (stderr); no OMP/MKL thread
// variables, so that torch's default thread count is its own (the rows say which was used).
function peerRun(python, file, kwargs) {
  const code = `import json, runpy, sys; m = runpy.run_path(sys.argv[1], run_name="bench");`
    + ` print("@@RESULT@@" + json.dumps(m["run_benchmarks"](**json.loads(sys.argv[2]))))`;
  const env = { ...process.env };
  for (const k of ["OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"]) delete env[k];
  const r = spawnSync(python, ["-c", code, file, JSON.stringify(kwargs)], { cwd: ROOT, encoding: "utf8", env,
    stdio: ["ignore", "pipe", "inherit"], maxBuffer: 1 << 26 });
  const line = (r.stdout || "").split("\n").find((l) => l.startsWith("@@RESULT@@"));
  if (r.status !== 0 || !line) throw new Error(`${basename(file)} failed in .venv-peers (exit ${r.status}; its traceback is above)`);
  return JSON.parse(line.slice("@@RESULT@@".length));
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

async function lessonStartup(browser, baseUrl, repeats) {
  const lesson = builtLessons()[0];
  const rows = [];
  for (let i = 0; i < repeats; i++) {
    const r = await runNotebook(browser, baseUrl, lesson);
    rows.push({ name: "lesson-start", lesson: lesson.name, runtime: "jupyterlite", repeat: i,
      kernel_idle_seconds: r.kernelIdleSeconds, run_all_seconds: r.runAllSeconds, ok: r.ok });
  }
  return rows;
}

export async function runBenchCli(argv) {
  const opts = { out: join(ROOT, "reports", "bench.json"), only: null, pyodide: true, repeats: 3 };
  for (let i = 0; i < argv.length; i++) {
    if (argv[i] === "--out") opts.out = resolve(argv[++i]);
    else if (argv[i] === "--only") opts.only = argv[++i];
    else if (argv[i] === "--skip-pyodide") opts.pyodide = false;
    else if (argv[i] === "--repeats") opts.repeats = Number(argv[++i]);
    else if (argv[i] === "--peers") opts.peers = true;
  }
  const dir = join(ROOT, "bench");
  const files = (existsSync(dir) ? readdirSync(dir) : []).filter((f) => f.endsWith(".py") && !f.startsWith("_"))
    .filter((f) => !opts.only || f.includes(opts.only)).map((f) => join(dir, f));
  const results = [];
  const peerErrors = [];
  const loadStart = load();
  const { server, url } = await serve({ root: join(ROOT, "dist"), port: 0 });
  const browser = opts.pyodide ? await launchBrowser() : null;
  try {
    for (const file of files) {
      const specFile = file.replace(/\.py$/, ".json");
      const spec = existsSync(specFile) ? JSON.parse(readFileSync(specFile, "utf8")) : {};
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
    const python = opts.peers ? ensurePeersVenv() : null;
    const peerFiles = python ? readdirSync(PEERS_DIR).filter((f) => f.endsWith(".py") && !f.startsWith("_")).sort() : [];
    for (const name of peerFiles) {
      const file = join(PEERS_DIR, name);
      const specFile = file.replace(/\.py$/, ".json");
      const spec = existsSync(specFile) ? JSON.parse(readFileSync(specFile, "utf8")) : {};
      console.log(`[bench] peers/${name}: CPython + PyTorch (.venv-peers, native)`);
      try {
        for (const row of peerRun(python, file, spec.kwargs || {})) results.push({ ...row, peer: true, runtime: "cpython-torch", file: `peers/${name}` });
      } catch (err) {
        console.error(`[bench] ${err.message}`);
        peerErrors.push({ file: `peers/${name}`, error: err.message });
      }
    }
    if (browser && (!opts.only || opts.only === "lesson-start")) {
      console.log("[bench] lesson start-up in JupyterLite");
      results.push(...(await lessonStartup(browser, url, opts.repeats)));
    }
  } finally {
    if (browser) await browser.close();
    server.close();
  }
  const summary = deepSummary(results);
  const report = { schema: "rlf.bench/1", date: new Date().toISOString(),
    machine: { cpus: cpus().length, cpu: cpus()[0]?.model, memory_gb: +(totalmem() / 2 ** 30).toFixed(1),
      load_start: loadStart, load_end: load() },
    results, deep_summary: summary, ...(opts.peers ? { peers: { ran: results.some((r) => r.peer), skipped: peersSkipped, errors: peerErrors } } : {}) };
  mkdirSync(dirname(opts.out), { recursive: true });
  writeFileSync(opts.out, JSON.stringify(report, null, 1) + "\n");
  for (const r of results) console.log(JSON.stringify(r));
  const text = formatSummary(summary);
  if (text) console.log(`\n${text}\n`);
  console.log(`[bench] written to ${opts.out} (load average at start ${loadStart.join(" ")}, at end ${report.machine.load_end.join(" ")})`);
  return peerErrors.length ? 1 : 0;
}
