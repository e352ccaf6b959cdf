// Headless grading in the students' own runtime:
//   npm run grade -- <files or folders> [--out DIR] [--shard i/n] [--jobs N] [--grader-dir DIR]
//                    [--cell-timeout S] [--notebook-timeout S] [--student-from metadata|filename]
//                    [--lesson ID]   (grade every file against lesson ID, e.g. one folder per lesson)
//                    [--marks FILE]  (merge rubric marks, CSV or JSON; without submissions: only
//                                     merge them into OUT's gradebook, no re-grading)
//                    [--lms-points authoritative|all]  (the LMS exports without the advisory points
//                                     of instant-feedback exercises, the default, or with every point)
//                    [--ahead N]     (a fresh browser context per attempt, N of them opened ahead of
//                                     need; default 0: each job its own profile, gradingSlot)
//                    [--no-scan]     (leave out the static scan of answer cells: for testing that
//                                     the judge split alone keeps grades honest; never for a class)
//
// Execute untrusted, judge trusted (py/rlf/grading/judge.py). A judge process (CPython, never
// runs student code) plans each submission from the instructor's master file (build/grader/,
// never part of the site): locked cells restored, only answer cells taken from the student, and
// the inputs of the hidden cases, and the demo cells the submission does not need left out
// (py/rlf/grading/replay.py). The plan runs in a fresh JupyterLite Pyodide kernel, the students'
// own, started from lite/grade/ (the notebook app without its UI plugins, tools/build.py), in a
// new page of headless Chromium with the site's storage emptied first (each job its own browser
// profile, one attempt at a time: gradingSlot), which returns plain data: the answers and what the student's functions returned. No answer
// key, expected value, test or nonce ever enters that kernel; the judge grades the returned
// data against the master. Writes OUT/records/*.json, then (tools/gradebook.py) OUT/gradebook.csv,
// OUT/gradebook.json, the LMS CSVs, OUT/feedback/*.txt, OUT/manual/*.csv
// and OUT/summary.json (all in py/rlf/grading/AUTHORING.md). Exit 0 when every submission got a grade (whatever the grade), 2 when
// grading itself failed for some submission, 1 on bad arguments. Each record is written as its
// submission finishes; a rerun into the same OUT keeps those (same file content) and grades the
// rest (--no-resume grades everything again).
import { createHash } from "node:crypto";
import { spawn, spawnSync } from "node:child_process";
import { existsSync, mkdirSync, readFileSync, readdirSync, renameSync, statSync, writeFileSync } from "node:fs";
import { basename, dirname, join, relative, resolve } from "node:path";
import { fileURLToPath } from "node:url";
import { execute, loadKernelPage, openKernelHost, startKernel } from "./kernel-exec.mjs";
import { openProfile } from "./run-lessons.mjs";
import { CHROMIUM_ARGS, findBrowser } from "./browser.mjs";
import { serve } from "./serve.mjs";
import { whoSubmitted } from "./submission-id.mjs";

const ROOT = dirname(dirname(fileURLToPath(import.meta.url)));

export function parseArgs(argv) {
  const opts = { inputs: [], out: resolve("grades"), shard: [1, 1], jobs: 2, graderDir: join(ROOT, "build", "grader"),
    cellTimeout: 60, notebookTimeout: 600, studentFrom: "metadata", marks: [], resume: true, scan: true,
    lmsPoints: "authoritative", ahead: 0 };
  for (let i = 0; i < argv.length; i++) {
    const a = argv[i];
    const next = () => {
      if (i + 1 >= argv.length) throw new Error(`${a} needs a value`);
      return argv[++i];
    };
    if (a === "--") continue; // `node tools/cli.mjs grade -- …` passes it through
    if (a === "--out") opts.out = resolve(next());
    else if (a === "--shard") {
      const m = /^(\d+)\/(\d+)$/.exec(next());
      if (!m || +m[1] < 1 || +m[1] > +m[2]) throw new Error("--shard takes i/n with 1 <= i <= n, e.g. --shard 2/8");
      opts.shard = [+m[1], +m[2]];
    } else if (a === "--jobs") opts.jobs = Math.max(1, Number(next()));
    else if (a === "--ahead") opts.ahead = Math.max(0, Number(next()));
    else if (a === "--grader-dir") opts.graderDir = resolve(next());
    else if (a === "--cell-timeout") opts.cellTimeout = Number(next());
    else if (a === "--notebook-timeout") opts.notebookTimeout = Number(next());
    else if (a === "--student-from") opts.studentFrom = next();
    else if (a === "--lesson") opts.lesson = next();
    else if (a === "--marks") opts.marks.push(resolve(next()));
    else if (a === "--lms-points") {
      opts.lmsPoints = next();
      if (!["all", "authoritative"].includes(opts.lmsPoints)) throw new Error(`--lms-points is all or authoritative, not ${opts.lmsPoints}`);
    }
    else if (a === "--no-resume") opts.resume = false;
    else if (a === "--no-scan") opts.scan = false;
    else if (a.startsWith("--")) throw new Error(`unknown option ${a}`);
    else opts.inputs.push(resolve(a));
  }
  if (!opts.inputs.length && !opts.marks.length) throw new Error("give the submissions to grade: files or folders of .ipynb");
  if (!["metadata", "filename"].includes(opts.studentFrom)) throw new Error("--student-from is metadata or filename");
  return opts;
}

export function collectSubmissions(inputs) {
  const files = [];
  const walk = (p) => {
    if (!existsSync(p)) throw new Error(`${p} does not exist`);
    if (statSync(p).isDirectory()) for (const n of readdirSync(p).sort()) walk(join(p, n));
    else if (p.endsWith(".ipynb")) files.push(p);
  };
  for (const p of inputs) walk(p);
  return [...new Set(files)].sort();
}

export const shardOf = (files, [i, n]) => files.filter((_, k) => k % n === i - 1);

function loadMasters(dir) {
  if (!existsSync(dir)) throw new Error(`no grader folder ${dir}: build the course first (npm run build)`);
  const masters = new Map();
  for (const f of readdirSync(dir).filter((n) => n.endsWith(".master.json"))) {
    const m = JSON.parse(readFileSync(join(dir, f), "utf8"));
    masters.set(f.replace(/\.master\.json$/, ""), m);
  }
  return masters;
}

// Which lesson and which student a submission claims to be. Malformed JSON still gets graded
// (as malformed) when its file name names a lesson.
export function identify(file, text, masters, studentFrom) {
  let nb = null;
  try {
    nb = JSON.parse(text);
  } catch { /* the session reports malformed-json */ }
  const meta = (nb && nb.metadata && nb.metadata.rlf) || {};
  const stem = basename(file, ".ipynb");
  let lesson = typeof meta.id === "string" && masters.has(meta.id) ? meta.id : null;
  if (!lesson) lesson = [...masters.keys()].sort((a, b) => b.length - a.length).find((id) => stem.includes(id)) || null;
  if (!lesson && meta.lesson) lesson = [...masters.keys()].find((id) => masters.get(id).lesson === meta.lesson) || null;
  const { student, problems } = whoSubmitted(file, nb, studentFrom);
  return { lesson, student, identity: problems };
}

// A Python string literal for any text, in printable ASCII only (every other character an
// escape), so that no value can end the literal, start a new line or be read as code.
export function pyString(text) {
  let out = '"';
  for (const ch of String(text)) {
    const c = ch.codePointAt(0);
    if (c >= 0x20 && c < 0x7f && ch !== '"' && ch !== "\\") out += ch;
    else if (c < 0x100) out += `\\x${c.toString(16).padStart(2, "0")}`;
    else if (c < 0x10000) out += `\\u${c.toString(16).padStart(4, "0")}`;
    else out += `\\U${c.toString(16).padStart(8, "0")}`;
  }
  return `${out}"`;
}

function cellSources(text) {
  try {
    return (JSON.parse(text).cells || []).filter((c) => c.cell_type === "code").map((c) => [].concat(c.source).join(""));
  } catch {
    return [];
  }
}

// Put values into a runner snippet: one pass over the snippet's own text, so a value that
// contains another placeholder's name (a submission can contain anything) is never rescanned.
export function fill(snippet, values) {
  const names = Object.keys(values).sort((a, b) => b.length - a.length);
  if (!names.length) return snippet;
  const re = new RegExp(`\\b(?:${names.join("|")})\\b`, "g");
  return snippet.replace(re, (m) => values[m]);
}

// The judge: one CPython process (python -m rlf.grading.judge --serve), JSON lines both ways.
// It holds the masters; this process only forwards the submission, the kernel's plain-data
// results and what the runner itself saw (skipped cells, its integrity snapshots).
export function startJudge(graderDir) {
  const child = spawn(join(ROOT, ".venv", "bin", "python"), ["-m", "rlf.grading.judge", "--serve", graderDir],
    { cwd: ROOT, env: { ...process.env, PYTHONPATH: join(ROOT, "py") }, stdio: ["pipe", "pipe", "inherit"] });
  const waiting = new Map();
  let parts = []; // the current line's chunks: joined once it ends, so a long line costs linear time
  let nextId = 1;
  let dead = null;
  child.stdout.setEncoding("utf8");
  child.stdout.on("data", (chunk) => {
    let nl;
    while ((nl = chunk.indexOf("\n")) >= 0) {
      parts.push(chunk.slice(0, nl));
      chunk = chunk.slice(nl + 1);
      const line = parts.join("");
      parts = [];
      let msg;
      try {
        msg = JSON.parse(line);
      } catch {
        continue;
      }
      const w = waiting.get(msg.id);
      if (!w) continue;
      waiting.delete(msg.id);
      if (msg.error) w.reject(new Error(`judge: ${msg.error}`));
      else w.resolve(msg);
    }
    if (chunk) parts.push(chunk);
  });
  child.on("exit", (code) => {
    dead = new Error(`the judge process exited (${code})`);
    for (const w of waiting.values()) w.reject(dead);
    waiting.clear();
  });
  const ask = (req) => new Promise((resolve, reject) => {
    if (dead) return reject(dead);
    const id = nextId++;
    waiting.set(id, { resolve, reject });
    child.stdin.write(`${JSON.stringify({ ...req, id })}\n`);
  });
  return { ask, close: () => child.stdin.end() };
}

// Kernel hosts opened ahead of use: `take()` hands out one that no attempt has used (opening it
// now if none is ready) and starts opening its replacement. A host that failed to open is
// handed out as the failure, so the attempt that takes it retries as it would have.
export function hostPool(open, size) {
  const ready = [];
  let closed = false;
  const refill = () => {
    while (!closed && ready.length < size) {
      const p = open();
      p.catch(() => {}); // a failure is seen by whoever takes it
      ready.push(p);
    }
  };
  refill();
  return {
    take() {
      const p = ready.shift() || open();
      refill();
      return p;
    },
    async close() {
      closed = true;
      await Promise.all(ready.splice(0).map((p) => p.then((h) => h.close()).catch(() => {})));
    },
  };
}

// A submission's own doing that the runner caught: it earns nothing, but grading worked.
class StudentFault extends Error {
  constructor(code, message) {
    super(message);
    this.code = code;
  }
}

const MAX_REPLAYS = 3;
// A lesson notebook with its outputs is well under 5 MB; far larger ones are not graded (they
// would only cost the batch time and memory), and say why.
export const MAX_SUBMISSION_CHARS = 20_000_000; // restarts without a failing cell before the rest is not run at all
const NOT_RUN = "was not run: earlier cells kept hitting the limits";

// One submission: each attempt with the site's storage empty and a kernel of its own (a new page
// of its job's profile after the storage is cleared, or a fresh browser context with --ahead), so
// nothing a student writes outlives the attempt or reaches another submission.
async function gradeOne(openHost, sub, masters, opts, snippets, judge) {
  const t0 = Date.now();
  const deadline = t0 + opts.notebookTimeout * 1000;
  const ident = { lesson: sub.lesson, submission: sub.text, student: sub.student, scan: opts.scan };
  const planned = await judge.ask({ op: "plan", ...ident });
  if (planned.needs_run === false) {
    // Nothing that earns a point is judged on a run (a rejected submission, or a lesson of
    // rubrics only): the judge grades the text without a kernel, as it decides (it checks the
    // master again), and a lesson's minutes of training are not replayed for no point.
    const tj = Date.now();
    const judged = await judge.ask({ op: "judge", ...ident, run: null, skip: {}, snapshots: null });
    return { phases: { judge: (Date.now() - tj) / 1000 }, file: sub.rel, student: sub.student, lesson: sub.lesson,
      identity: sub.identity, report: judged.report, skipped_cells: [], skip_reasons: {}, truncated: false,
      log: [planned.ok ? "not run: every graded answer is judged on its text" : "not run: the submission was rejected"],
      seconds: (Date.now() - t0) / 1000 };
  }
  const master = masters.get(sub.lesson);
  const skipWhy = {}; // cell index -> why it is skipped on replay
  const skipped = () => Object.keys(skipWhy).map(Number);
  const logs = [];
  const phases = {}; // seconds per phase of the last attempt, for the bench
  const mark = (name, since) => { phases[name] = (phases[name] || 0) + (Date.now() - since) / 1000; return Date.now(); };
  let truncated = false;
  for (let attempt = 0; attempt <= MAX_REPLAYS + 1; attempt++) {
    let tp = Date.now();
    const host = await openHost();
    try {
      tp = mark("page", tp);
      const id = await startKernel(host);
      tp = mark("kernel", tp);
      // Only data goes in: the plan (no keys) and the cells to leave out, as Python literals.
      const values = { PLAN_JSON: pyString(JSON.stringify(planned.plan)),
        SKIP_LIST: `__import__("json").loads(${pyString(JSON.stringify(skipWhy))})` };
      // Student cells run through the session (exec), which the kernel's import scanner never
      // sees: load the packages that the lesson and the submission import before anything runs.
      const sources = [...master.cells.map((c) => c.source || ""), ...cellSources(sub.text)].join("\n");
      const preload = await execute(host, id, `import pyodide_js as _pj\nawait _pj.loadPackagesFromImports(${pyString(sources)})\ndel _pj`,
        { timeoutMs: 300_000 });
      if (preload.status !== "ok") logs.push(`package preload: ${preload.error ? preload.error.evalue : preload.status}`);
      tp = mark("packages", tp);
      const before = await execute(host, id, snippets.snapshot, { timeoutMs: 60_000 });
      const start = await execute(host, id, fill(snippets.start, values), { timeoutMs: 120_000 });
      if (start.status !== "ok") throw new Error(`session start failed: ${start.error ? start.error.evalue : start.status}`);
      const info = JSON.parse(pyValue(start));
      let failed = null;
      for (let k = 0; k < info.n_cells; k++) {
        // a skipped cell still goes through the session, which records it (no code runs)
        const left = deadline - Date.now();
        const limit = Math.min(opts.cellTimeout * 1000, Math.max(1000, left));
        const r = await execute(host, id, fill(snippets.cell, { K: String(k) }), { timeoutMs: limit });
        if (r.status === "timeout" || r.status === "dead") {
          failed = { k, why: r.status === "timeout" ? "time limit" : "the kernel died" };
          break;
        }
        if (r.truncated) truncated = true;
        // A cell that ran out of memory leaves whatever it hoarded in the namespace, and every
        // later cell then crawls or fails: replay without it, as for a time limit, so the rest
        // of the notebook runs in a healthy kernel. (Student code can forge this report; it
        // then only loses its own cell.)
        if (cellError(r) === "MemoryError") {
          failed = { k, why: "out of memory" };
          break;
        }
      }
      tp = mark("cells", tp);
      if (failed !== null) {
        if (attempt > MAX_REPLAYS) throw new StudentFault("cell-limits", `cell ${failed.k} hit a limit even with every cell from `
          + `${Math.min(...skipped())} on left out (${failed.why})`);
        logs.push(`cell ${failed.k}: ${failed.why}; kernel restarted, replaying without it`);
        skipWhy[failed.k] = failed.why;
        // Still failing after the replays: leave out every cell from this one on, once.
        if (attempt === MAX_REPLAYS) for (let j = failed.k + 1; j < info.n_cells; j++) skipWhy[j] ??= NOT_RUN;
        continue; // replay with a new kernel (the finally block closes this page)
      }
      const after = await execute(host, id, snippets.snapshot, { timeoutMs: 60_000 });
      if (after.outputs.filter((o) => o.output_type === "execute_result").length !== 1) {
        throw new StudentFault("fake-grader-output", "the runner's own check returned more than one result: the submission printed results of its own");
      }
      const res = await execute(host, id, snippets.results, { timeoutMs: 120_000, maxOutputBytes: 64 << 20 });
      // Only the results call itself returns a value; student code that emits results of its own
      // (a displayhook call, an IPython event hook) is not believed. Whatever comes back is only
      // data about the student's own answers: the judge validates it and never runs it.
      const results = res.outputs.filter((o) => o.output_type === "execute_result");
      if (res.status !== "ok" || results.length !== 1) {
        throw new StudentFault("fake-grader-output", `${results.length} results came back from the results call, not one`
          + `${res.error ? ` (${res.error.ename}: ${res.error.evalue})` : ""}: the submission interfered with it`);
      }
      tp = mark("results", tp);
      const judged = await judge.ask({ op: "judge", ...ident, run: pyValue(res), skip: skipWhy,
        snapshots: [pyValue(before), pyValue(after)] });
      mark("judge", tp);
      return { phases, file: sub.rel, student: sub.student, lesson: sub.lesson, identity: sub.identity, report: judged.report,
        skipped_cells: skipped(), skip_reasons: skipWhy, truncated, log: logs, seconds: (Date.now() - t0) / 1000 };
    } finally {
      await host.close().catch(() => {});
    }
  }
  throw new Error("unreachable: the last attempt either grades or gives a verdict");
}

// The exception name a session cell recorded (run_cell_json), or null. Several results mean
// the student's code emitted some of its own: none of them is believed.
export function cellError(r) {
  if (r.outputs.filter((o) => o.output_type === "execute_result").length !== 1) return null;
  try {
    return JSON.parse(pyValue(r)).error || null;
  } catch {
    return null;
  }
}

// A Python str's repr from text/plain, as produced by an expression statement: '...'. When
// there are several results (student code can emit its own) the last is the snippet's: it is
// displayed when the snippet's final expression has run.
function pyValue(r) {
  const res = r.outputs.filter((o) => o.output_type === "execute_result").pop();
  if (!res) throw new Error(`no value returned${r.error ? ` (${r.error.ename}: ${r.error.evalue})` : ""}`);
  return parsePyStr(res.data["text/plain"]);
}

export function parsePyStr(s) {
  const q = s[0];
  if ((q !== "'" && q !== '"') || s[s.length - 1] !== q) throw new Error(`not a Python string literal: ${s.slice(0, 40)}`);
  let out = "";
  for (let i = 1; i < s.length - 1; i++) {
    const c = s[i];
    if (c !== "\\") {
      out += c;
      continue;
    }
    const n = s[++i];
    const simple = { n: "\n", t: "\t", r: "\r", "\\": "\\", "'": "'", '"': '"', a: "\x07", b: "\b", f: "\f", v: "\v", 0: "\0" };
    if (n === "x") { out += String.fromCharCode(parseInt(s.slice(i + 1, i + 3), 16)); i += 2; }
    else if (n === "u") { out += String.fromCharCode(parseInt(s.slice(i + 1, i + 5), 16)); i += 4; }
    else if (n === "U") { out += String.fromCodePoint(parseInt(s.slice(i + 1, i + 9), 16)); i += 8; }
    else if (n in simple) out += simple[n];
    else out += `\\${n}`;
  }
  return out;
}

const errorRecord = (sub, error, code = "grader-error") => ({ file: sub.rel, student: sub.student, lesson: sub.lesson,
  identity: sub.identity, report: null, error, code });

// tools/gradebook.py: records -> gradebook, feedback, exports; merges --marks files.
function writeGradebook(opts) {
  if (!existsSync(join(opts.out, "records"))) {
    process.stderr.write(`[grade] no records in ${opts.out}: grade the submissions into it first\n`);
    return false;
  }
  const args = [join(ROOT, "tools", "gradebook.py"), opts.out, ...opts.marks.flatMap((m) => ["--marks", m]),
    "--lms-points", opts.lmsPoints];
  return spawnSync(join(ROOT, ".venv", "bin", "python"), args, { cwd: ROOT, stdio: "inherit" }).status === 0;
}

// Where a submission's record lives: named after its path (stable across runs, whatever order
// the jobs finish in), so a rerun finds what an earlier, interrupted run already graded.
export function recordName(rel) {
  const tag = createHash("sha256").update(rel).digest("hex").slice(0, 10);
  return `${rel.replace(/[^A-Za-z0-9._-]+/g, "_").slice(-80)}-${tag}.json`;
}
const sha256 = (text) => createHash("sha256").update(text).digest("hex");

// A record from an earlier run that can stand: the same file content, graded to the end (not a
// failure of the grader, which is tried again).
function previousRecord(file, text) {
  if (!existsSync(file)) return null;
  try {
    const rec = JSON.parse(readFileSync(file, "utf8"));
    return rec.sha256 === sha256(text) && rec.code !== "grader-error" ? rec : null;
  } catch {
    return null;
  }
}

function writeAtomic(file, text) {
  writeFileSync(`${file}.tmp`, text);
  renameSync(`${file}.tmp`, file);
}

// Chromium with its sandbox where the system allows it (not as root, not where user
// namespaces are off: then it says so and runs without), every request sent through the
// course's own server as proxy (loopback included), which serves only its own origin, and
// WebRTC kept to proxied connections (none). With `profileDir`, a persistent profile there
// (returned as `context`, Playwright's one context of such a browser) instead of a browser.
export async function launchGradingBrowser(proxyUrl, { profileDir = null, quiet = false } = {}) {
  const { chromium } = await import("playwright-core");
  const executablePath = findBrowser({ required: true });
  const base = CHROMIUM_ARGS.filter((a) => a !== "--no-sandbox").concat([
    "--force-webrtc-ip-handling-policy=disable_non_proxied_udp", "--webrtc-ip-handling-policy=disable_non_proxied_udp"]);
  const options = (args, sandbox) => ({ executablePath, headless: true, args, chromiumSandbox: sandbox,
    proxy: { server: proxyUrl.replace(/\/$/, "") } });
  const launch = async (args, sandbox) => (profileDir
    ? { context: await chromium.launchPersistentContext(profileDir, options(args, sandbox)) }
    : { browser: await chromium.launch(options(args, sandbox)) });
  const root = typeof process.getuid === "function" && process.getuid() === 0;
  if (!root && process.env.RLF_NO_SANDBOX !== "1") {
    try {
      return { ...await launch(base, true), sandbox: true };
    } catch (err) {
      if (!quiet) process.stderr.write(`[grade] Chromium's sandbox is not available here (${err.message.split("\n")[0]}); grading without it\n`);
    }
  } else if (!quiet) {
    process.stderr.write(`[grade] Chromium's sandbox is off: ${root ? "running as root" : "RLF_NO_SANDBOX=1"}\n`);
  }
  return { ...await launch(base.concat(["--no-sandbox"]), false), sandbox: false };
}

/**
 * The kernel hosts of one grading job: a browser profile on disk of its own (openProfile,
 * tools/run-lessons.mjs), used by one attempt at a time. `open()` closes whatever the last attempt
 * left open, empties the site's storage (drive, settings, service worker, Cache API, IndexedDB...)
 * and opens the grader's page in a new page; the attempt's `close()` closes that page, and with it
 * the kernel's worker. So nothing a student writes reaches the next attempt, as with a fresh
 * browser context. What does carry over is Chromium's HTTP cache, which holds only the site's own
 * files (the proxy serves nothing else, and the Cache API is cleared), and V8's code cache of
 * them. Request routing would switch that cache off, so the site's server as proxy is the network
 * guard here, as it is for every attempt. An attempt then costs 6.5 CPU-s instead of 9.4 (page,
 * kernel and `import numpy, matplotlib.pyplot`, 5 of each interleaved, 2 cores, 2026-12-22). A
 * profile whose browser died (a crash, the memory bomb) or that cannot be cleared is not used
 * again: the next attempt starts a new one.
 */
export function gradingSlot(proxyUrl, { quiet = false } = {}) {
  const origin = new URL(proxyUrl).origin;
  let live = null;
  let sandbox = null;
  const start = () => openProfile(async (dir) => {
    const launched = await launchGradingBrowser(proxyUrl, { profileDir: dir, quiet });
    quiet = true; // said once
    sandbox = launched.sandbox;
    return launched.context;
  }, origin);
  const fresh = async () => {
    if (live && live.dead) {
      await live.close();
      live = null;
    }
    live ??= await start();
    try {
      await live.fresh();
    } catch {
      await live.close();
      live = await start();
      await live.fresh();
    }
    return live.context;
  };
  return {
    async sandbox() {
      live ??= await start();
      return sandbox;
    },
    async open() {
      const page = await (await fresh()).newPage();
      try {
        await loadKernelPage(page, proxyUrl);
      } catch (err) {
        await page.close().catch(() => {});
        throw err;
      }
      return { page, close: () => page.close() };
    },
    async close() {
      if (live) await live.close();
      live = null;
    },
  };
}

export async function runGradeCli(argv) {
  let opts;
  try {
    opts = parseArgs(argv);
  } catch (err) {
    process.stderr.write(`[grade] ${err.message}\n`);
    return 1;
  }
  if (!opts.inputs.length) return writeGradebook(opts) ? 0 : 1; // --marks only: merge, no re-grading
  const masters = loadMasters(opts.graderDir);
  if (opts.lesson && !masters.has(opts.lesson)) {
    process.stderr.write(`[grade] --lesson ${opts.lesson}: no ${opts.lesson}.master.json in ${opts.graderDir}\n`);
    return 1;
  }
  let files;
  try {
    files = shardOf(collectSubmissions(opts.inputs), opts.shard);
  } catch (err) {
    process.stderr.write(`[grade] ${err.message}\n`);
    return 1;
  }
  const base = opts.inputs.length === 1 && statSync(opts.inputs[0]).isDirectory() ? opts.inputs[0] : process.cwd();
  const subs = files.map((f) => {
    const text = readFileSync(f, "utf8");
    const who = identify(f, text, masters, opts.studentFrom);
    if (opts.lesson) who.lesson = opts.lesson;
    return { file: f, rel: relative(base, f), text, ...who };
  });
  const recDir = join(opts.out, "records");
  mkdirSync(recDir, { recursive: true });
  const names = subs.map((sub) => recordName(sub.rel));
  const todo = subs.map((sub, i) => ({ sub, name: names[i] }))
    .filter(({ sub, name }) => !(opts.resume && previousRecord(join(recDir, name), sub.text)));
  console.log(`[grade] ${subs.length} submissions (shard ${opts.shard.join("/")}), ${opts.jobs} in parallel`
    + (todo.length < subs.length ? `; ${subs.length - todo.length} already graded in ${opts.out}, kept` : ""));
  const py = spawnSync(join(ROOT, ".venv", "bin", "python"), ["-c",
    "import json, sys; sys.path.insert(0, 'py'); from rlf.grading.autograde import runner_snippets; print(json.dumps(runner_snippets()))"],
    { cwd: ROOT, encoding: "utf8" });
  if (py.status !== 0) throw new Error(`cannot read the runner snippets: ${py.stderr}`);
  const snippets = JSON.parse(py.stdout);
  const judge = startJudge(opts.graderDir);

  const refused = [];
  const { server, url } = await serve({ root: join(ROOT, "dist"), port: 0, onRefused: (what) => refused.push(what) });
  let failures = 0;
  const t0 = Date.now();
  let graded = 0;
  if (todo.length) {
    const jobs = Math.min(opts.jobs, todo.length);
    // By default each job grades in a browser profile of its own (gradingSlot), one attempt at a
    // time. With --ahead N, every attempt takes a fresh context of one shared browser instead,
    // N of them opened in advance, so that a page loads and its kernel's worker boots while
    // other submissions run: on a machine with cores to spare. On 2 cores grading 2 at a time,
    // that only oversubscribed them (npm run bench -- --only grade: see README).
    let browser = null;
    let pool = null;
    const slots = [];
    let sandbox;
    if (opts.ahead > 0) {
      ({ browser, sandbox } = await launchGradingBrowser(url));
      pool = hostPool(() => openKernelHost(browser, url), Math.min(opts.ahead, todo.length));
    } else {
      for (let k = 0; k < jobs; k++) slots.push(gradingSlot(url, { quiet: k > 0 }));
      sandbox = await slots[0].sandbox();
    }
    console.log(`[grade] Chromium sandbox ${sandbox ? "on" : "off"}; every request goes through the site's own server`);
    try {
      let next = 0;
      const worker = async (k) => {
        const openHost = pool ? () => pool.take() : () => slots[k].open();
        while (next < todo.length) {
          const { sub, name } = todo[next++];
          let rec;
          if (!sub.lesson) {
            rec = errorRecord(sub, "cannot tell which lesson this is (no metadata.rlf.id and no lesson id in the file name)",
              "unknown-lesson");
          } else if (sub.text.length > MAX_SUBMISSION_CHARS) {
            rec = errorRecord(sub, `the notebook is ${(sub.text.length / 1e6).toFixed(1)} MB, more than the grader reads `
              + `(${MAX_SUBMISSION_CHARS / 1e6} MB): clear its outputs (Kernel > Restart and clear outputs) and download it again`, "too-large");
          } else {
            // A failure of the grader itself (a crashed page, a site rebuilt under it) gets one
            // more try before it is recorded; what the student's code caused is a verdict.
            for (let attempt = 1; attempt <= 2 && !rec; attempt++) {
              try {
                rec = await gradeOne(openHost, sub, masters, opts, snippets, judge);
              } catch (err) {
                if (err instanceof StudentFault) rec = errorRecord(sub, err.message, err.code);
                else if (attempt === 2) {
                  failures += 1;
                  rec = errorRecord(sub, String(err.message || err).split("\n")[0]);
                }
              }
            }
          }
          rec.sha256 = sha256(sub.text);
          writeAtomic(join(recDir, name), JSON.stringify(rec, null, 1)); // now, so a crash later loses nothing
          graded += 1;
          const r = rec.report;
          console.log(`[grade] ${sub.rel}: ${sub.student} ${sub.lesson || "?"} `
            + (r ? `${r.points}/${r.max_points} (${r.status}${r.manual_points > 0 ? `; ${r.manual_points} of them for a person to mark` : ""})`
              : `not graded: ${rec.error}`));
        }
      };
      await Promise.all(Array.from({ length: jobs }, (_, k) => worker(k)));
    } finally {
      if (pool) await pool.close();
      if (browser) await browser.close().catch(() => {});
      await Promise.all(slots.map((slot) => slot.close()));
      judge.close();
    }
  } else judge.close();
  server.close();
  if (refused.length) console.log(`[grade] ${refused.length} requests for other origins were refused (first: ${refused[0]})`);
  const seconds = (Date.now() - t0) / 1000;
  // The gradebook is made from this batch's records only (an earlier batch in the same folder
  // may have left others).
  writeFileSync(join(opts.out, "batch.json"), JSON.stringify({ records: names }, null, 1));
  const written = writeGradebook(opts);
  const summary = { submissions: subs.length, graded_now: graded, grader_failures: failures, seconds,
    per_minute: graded ? graded / (seconds / 60) : 0, refused_requests: refused.length, gradebook_written: written };
  writeFileSync(join(opts.out, "summary.json"), JSON.stringify(summary, null, 1)); // whatever the gradebook did
  if (!written) {
    process.stderr.write("[grade] writing the gradebook failed\n");
    return 2;
  }
  console.log(`[grade] ${graded} graded in ${seconds.toFixed(1)} s (${summary.per_minute.toFixed(1)}/min); gradebook in ${opts.out}`);
  if (failures) process.stderr.write(`[grade] grading itself failed for ${failures} submission(s): see gradebook errors\n`);
  // A rerun counts the failures the kept records hold too.
  const kept = names.map((n) => JSON.parse(readFileSync(join(recDir, n), "utf8")));
  return kept.some((r) => r.code === "grader-error") ? 2 : 0;
}
