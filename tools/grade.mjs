// Headless grading in the students' own runtime: `npm run grade -- <files or folders> [options]`
// (GRADE_USAGE below, or `npm run grade -- --help`).
//
// Execute untrusted, judge trusted (py/rlf/judge/judge.py). A judge process (CPython, never
// runs student code) plans each submission from the instructor's master file (build/grader/,
// never part of the site): locked cells restored, only answer cells taken from the student, and
// the inputs of the hidden cases, and the demo cells the submission does not need left out
// (py/rlf/judge/replay.py). The plan runs in a fresh JupyterLite Pyodide kernel, the students'
// own, started from lite/grade/ (the notebook app without its UI plugins and without the drive,
// tools/build.py), in a fresh browser context of headless Chromium for every attempt (nothing of
// an earlier attempt, not even a worker it started, shares its storage), which returns plain
// data: the answers and what the student's functions returned. No answer
// key, expected value, test or nonce ever enters that kernel; the judge grades the returned
// data against the master. Writes OUT/records/*.json, then (tools/gradebook.py) OUT/gradebook.csv,
// OUT/gradebook.json, the LMS CSVs, OUT/feedback/*.txt, OUT/manual/*.csv
// and OUT/summary.json (all in py/rlf/judge/AUTHORING.md). Exit 0 when every submission got a grade (whatever the grade), 2 when
// grading itself failed for some submission, 1 on bad arguments. Each record is written as its
// submission finishes; a rerun into the same OUT keeps those (same file content) and grades the
// rest (--no-resume grades everything again).
import { createHash } from "node:crypto";
import { spawnSync } from "node:child_process";
import { closeSync, constants, existsSync, fstatSync, mkdirSync, mkdtempSync, openSync, readFileSync, readSync, readdirSync, readlinkSync, renameSync,
  rmSync, statSync, writeFileSync } from "node:fs";
import { tmpdir } from "node:os";
import { basename, dirname, join, relative, resolve } from "node:path";
import { fileURLToPath } from "node:url";
import { execute, loadKernelPage, openKernelHost, startKernel } from "./kernel-exec.mjs";
import { printable, reportedBy } from "./run-lessons.mjs";
import { CHROMIUM_ARGS, findBrowser } from "./browser.mjs";
import { serve } from "./serve.mjs";
import { numberOption, parseCommandLine, parseOrUsage, UsageError } from "./args.mjs";
import { jsonLinesChild } from "./json-lines.mjs";
import { whoSubmitted } from "./submission-id.mjs";
import { venvPython } from "./venv.mjs";
import { jsonText } from "../site/src/shell/student-id.js";

const ROOT = dirname(dirname(fileURLToPath(import.meta.url)));

export const GRADE_USAGE = `usage: npm run grade -- <files or folders of .ipynb> [options]
       (or node tools/grade-main.mjs …, on a machine where the site is built already)
  --out DIR              where records, gradebook and feedback go (default: grades)
  --shard i/n            grade the i-th of n equal parts of the batch (default 1/1)
  --jobs N               submissions graded at a time (default 2)
  --ahead N              N fresh browser contexts opened ahead of need (default 0: each attempt's
                         own browser on its job's emptied profile)
  --grader-dir DIR       the masters (default: build/grader)
  --cell-timeout S       seconds a cell may run (default 60)
  --notebook-timeout S   seconds a submission may run (default 600)
  --student-from metadata|filename   where the student id comes from (default metadata)
  --lesson ID            grade every file against lesson ID (e.g. one folder per lesson)
  --marks FILE           merge rubric marks, CSV or JSON (repeatable); without submissions: only
                         merge them into OUT's gradebook, no re-grading
  --lms-points authoritative|all     the LMS exports without the advisory points of
                         instant-feedback exercises (the default) or with every point
  --canvas-ids FILE      map lessons to Canvas assignment ids (CSV lesson,canvas_id or JSON):
                         those columns are titled "lesson (id)", the others the lesson id alone
  --canvas-id-column "SIS Login ID"|"SIS User ID"   the Canvas column that carries the course's
                         student id (default SIS Login ID)
  --no-resume            grade everything again (default: keep the records already in OUT)
  --no-scan              leave out the static scan of answer cells: for testing that the judge
                         split alone keeps grades honest; never for a class
  --help                 this text
Exit status: 0 when every submission got a grade (whatever the grade), 2 when grading itself
failed for some submission, 1 on bad arguments.`;

const GRADE_OPTIONS = {
  out: { type: "string" }, shard: { type: "string" }, jobs: { type: "string" }, ahead: { type: "string" },
  "grader-dir": { type: "string" }, "cell-timeout": { type: "string" }, "notebook-timeout": { type: "string" },
  "student-from": { type: "string" }, lesson: { type: "string" }, marks: { type: "string", multiple: true },
  "lms-points": { type: "string" }, "canvas-ids": { type: "string" }, "canvas-id-column": { type: "string" }, "no-resume": { type: "boolean" }, "no-scan": { type: "boolean" },
};

// The grader's options from its command line; a bad one throws a UsageError.
export function parseArgs(argv) {
  const { values: v, positionals } = parseCommandLine(argv, { options: GRADE_OPTIONS, positionals: true });
  if (v.help) return { help: true };
  const opts = { inputs: positionals.map((p) => resolve(p)), out: resolve(v.out ?? "grades"), shard: [1, 1],
    jobs: Math.max(1, numberOption(v, "jobs") ?? 2), graderDir: v["grader-dir"] ? resolve(v["grader-dir"]) : join(ROOT, "build", "grader"),
    cellTimeout: numberOption(v, "cell-timeout") ?? 60, notebookTimeout: numberOption(v, "notebook-timeout") ?? 600,
    studentFrom: v["student-from"] ?? "metadata", marks: (v.marks ?? []).map((m) => resolve(m)), resume: !v["no-resume"],
    scan: !v["no-scan"], lmsPoints: v["lms-points"] ?? "authoritative", ahead: Math.max(0, numberOption(v, "ahead") ?? 0),
    canvasIds: v["canvas-ids"] !== undefined ? resolve(v["canvas-ids"]) : null, canvasIdColumn: v["canvas-id-column"] ?? null,
    ...(v.lesson !== undefined ? { lesson: v.lesson } : {}) };
  if (v.shard !== undefined) {
    const m = /^(\d+)\/(\d+)$/.exec(v.shard);
    if (!m || +m[1] < 1 || +m[1] > +m[2]) throw new UsageError("--shard takes i/n with 1 <= i <= n, e.g. --shard 2/8");
    opts.shard = [+m[1], +m[2]];
  }
  if (!["all", "authoritative"].includes(opts.lmsPoints)) throw new UsageError(`--lms-points is all or authoritative, not ${opts.lmsPoints}`);
  if (!opts.inputs.length && !opts.marks.length) throw new UsageError("give the submissions to grade: files or folders of .ipynb");
  if (opts.canvasIdColumn !== null && !["SIS Login ID", "SIS User ID"].includes(opts.canvasIdColumn)) {
    throw new UsageError(`--canvas-id-column is "SIS Login ID" or "SIS User ID", not ${opts.canvasIdColumn}`);
  }
  if (!["metadata", "filename"].includes(opts.studentFrom)) throw new UsageError("--student-from is metadata or filename");
  return opts;
}

// The .ipynb files of the inputs (files or folders, searched recursively). An input that does
// not exist is a bad argument; inside a folder, whatever is named .ipynb is a submission, even
// a broken link or a FIFO: readSubmission gives it its verdict, it never stops the batch.
export function collectSubmissions(inputs) {
  const files = [];
  const isDir = (p) => {
    try {
      return statSync(p).isDirectory();
    } catch {
      return false;
    }
  };
  const walk = (p) => {
    if (isDir(p)) {
      let names = [];
      try {
        names = readdirSync(p).sort();
      } catch { /* an unreadable folder holds nothing to grade */ }
      for (const n of names) walk(join(p, n));
    } else if (p.endsWith(".ipynb")) files.push(p);
  };
  for (const p of inputs) {
    if (!existsSync(p)) throw new Error(`${p} does not exist`);
    walk(p);
  }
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

// A lesson notebook with its outputs is well under 5 MB; far larger files are not read at all
// (they would only cost the batch time and memory: a 600 MB one is longer than V8's longest
// string), and say why. A notebook nests about 10 deep (widget state, JSON outputs: 20); one
// nested deeper than MAX_JSON_DEPTH is not parsed, so that no recursive reader of it (join,
// JSON.stringify, the judge's json.loads) can run out of stack.
export const MAX_SUBMISSION_BYTES = 20_000_000;
export const MAX_SUBMISSION_CHARS = MAX_SUBMISSION_BYTES;
export const MAX_JSON_DEPTH = 200;

// The first place where `text` (JSON or not) opens more than `limit` nested arrays and objects
// outside strings, or -1. One pass, no recursion.
export function nestedTooDeep(text, limit = MAX_JSON_DEPTH) {
  let depth = 0;
  let inString = false;
  for (let i = 0; i < text.length; i++) {
    const c = text.charCodeAt(i);
    if (inString) {
      if (c === 0x5c) i++; // a backslash escapes the next character
      else if (c === 0x22) inString = false;
    } else if (c === 0x22) inString = true;
    else if (c === 0x5b || c === 0x7b) {
      if (++depth > limit) return i;
    } else if (c === 0x5d || c === 0x7d) depth--;
  }
  return -1;
}

// A notebook's JSON: {nb} (null when it is not JSON: the judge reports malformed-json), or
// {nb: null, deep: offset} when it nests too deep to be read safely.
export function parseNotebook(text) {
  const deep = nestedTooDeep(text);
  if (deep >= 0) return { nb: null, deep };
  try {
    return { nb: JSON.parse(text) };
  } catch {
    return { nb: null };
  }
}

// A cell's source as nbformat has it (a string, or a list of strings), whatever a file holds
// instead: other values count as no text.
export function sourceText(source) {
  if (typeof source === "string") return source;
  return Array.isArray(source) ? source.filter((x) => typeof x === "string").join("") : "";
}

// The lesson id a downloaded file's name gives after its last `__` (a copy suffix ` (1)` aside), or
// null. Bounded and linear: a name is at most a few hundred characters of plain pieces.
export function fileNamedLesson(stem) {
  const at = stem.lastIndexOf("__");
  if (at < 0) return null;
  let rest = stem.slice(at + 2, at + 2 + 200);
  const sp = rest.indexOf(" ");
  if (sp >= 0) rest = rest.slice(0, sp);
  return /^\d{2}[a-z]?-[a-z0-9-]+$/.test(rest) ? rest : null;
}

// Which lesson and which student a submission claims to be. Malformed JSON still gets graded
// (as malformed) when its file name names a lesson; `deep` is set when the file nests too deep
// to be parsed (then it is not graded, see runGradeCli).
export function identify(file, text, masters, studentFrom) {
  const { nb: parsed, deep } = parseNotebook(String(text));
  const nb = parsed !== null && typeof parsed === "object" && !Array.isArray(parsed) ? parsed : null;
  const meta = (nb && nb.metadata && typeof nb.metadata.rlf === "object" && nb.metadata.rlf) || {};
  const stem = basename(file, ".ipynb");
  let lesson = typeof meta.id === "string" && masters.has(meta.id) ? meta.id : null;
  if (!lesson) lesson = [...masters.keys()].sort((a, b) => b.length - a.length).find((id) => stem.includes(id)) || null;
  if (!lesson && meta.lesson) lesson = [...masters.keys()].find((id) => masters.get(id).lesson === meta.lesson) || null;
  const { student, problems } = whoSubmitted(file, nb, studentFrom);
  // The file name names a lesson (`<student>__<lesson>.ipynb`, as the page downloads it) that the
  // notebook is not: a notebook saved under another lesson's name. Graded as what it holds, and
  // said, so that nobody takes a 02 notebook for the 90 it was handed in as.
  const named = fileNamedLesson(stem);
  if (named && typeof meta.id === "string" && lesson === meta.id && named !== meta.id) {
    problems.push(`the file name names lesson ${named} but the notebook is lesson ${meta.id}: `
      + "graded as the lesson it holds; check which one the student meant to hand in");
  }
  return { lesson, student, identity: problems, ...(deep !== undefined ? { deep } : {}) };
}

// Read one submission under its own guard: its size is checked before anything is read (and
// the read stops at the limit, should the file grow meanwhile), its nesting before it is
// parsed. Returns {text (null when not read), bytes, digest, verdict ({code, error}, or null)}.
// Never throws: a file that cannot be read is that submission's verdict.
export function readSubmission(file, maxBytes = MAX_SUBMISSION_BYTES) {
  let fd = null;
  try {
    fd = openSync(file, constants.O_RDONLY | constants.O_NONBLOCK); // a FIFO does not wait for a writer
    const st = fstatSync(fd);
    if (!st.isFile()) {
      return { text: null, bytes: 0, digest: sha256("not-a-file"), verdict: { code: "unreadable",
        error: "not a regular file (a device, a pipe or a socket named .ipynb): nothing to grade" } };
    }
    const size = st.size;
    const tooLarge = (bytes) => ({ text: null, bytes, digest: sha256(`unread:${bytes}`), verdict: { code: "too-large",
      error: `the notebook is ${(bytes / 1e6).toFixed(1)} MB, more than the grader reads (${maxBytes / 1e6} MB): clear its `
        + "outputs (Kernel > Restart and clear outputs) and download it again" } });
    if (size > maxBytes) return tooLarge(size);
    const buf = Buffer.alloc(size + 1);
    let n = 0;
    for (let k; n < buf.length && (k = readSync(fd, buf, n, buf.length - n, n)) > 0;) n += k;
    if (n > maxBytes) return tooLarge(n);
    const text = buf.toString("utf8", 0, n);
    return { text, bytes: n, digest: sha256(text), verdict: null };
  } catch (err) {
    return { text: null, bytes: 0, digest: sha256(`unreadable:${err.code || err.message}`),
      verdict: { code: "unreadable", error: `the file cannot be read (${printable(err.code || err.message, 200)})` } };
  } finally {
    if (fd !== null) closeSync(fd);
  }
}

// One submission's intake: read (readSubmission), identified (identify), every failure its own
// verdict. Nothing here can stop the batch.
export function intake(file, base, masters, opts) {
  const rel = relative(base, file);
  const read = readSubmission(file);
  let who;
  try {
    who = identify(file, read.text ?? "", masters, opts.studentFrom);
  } catch (err) { // not expected: identify is written for any text; still only this file's verdict
    who = { lesson: null, student: basename(file, ".ipynb"), identity: [],
      failed: `the grader could not read its identity (${printable(err.message, 200)})` };
  }
  if (opts.lesson) who.lesson = opts.lesson;
  let verdict = read.verdict;
  if (!verdict && who.deep !== undefined) {
    verdict = { code: "too-deep", error: `the notebook nests more than ${MAX_JSON_DEPTH} levels of lists and objects `
      + `(at character ${who.deep}): not a notebook the lesson page downloads, so it is not read` };
  }
  if (!verdict && who.failed) verdict = { code: "unreadable", error: who.failed };
  const { deep, failed, ...rest } = who;
  return { file, rel, text: read.text, digest: read.digest, ...rest, verdict };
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
  const { nb } = parseNotebook(text);
  const cells = nb && Array.isArray(nb.cells) ? nb.cells : [];
  return cells.filter((c) => c && c.cell_type === "code").map((c) => sourceText(c.source));
}

// Put values into a runner snippet: one pass over the snippet's own text, so a value that
// contains another placeholder's name (a submission can contain anything) is never rescanned.
export function fill(snippet, values) {
  const names = Object.keys(values).sort((a, b) => b.length - a.length);
  if (!names.length) return snippet;
  const re = new RegExp(`\\b(?:${names.join("|")})\\b`, "g");
  return snippet.replace(re, (m) => values[m]);
}

// The judge: one CPython process (python -m rlf.judge.judge --serve), JSON lines both ways.
// It holds the masters; this process only forwards the submission, the kernel's plain-data
// results and what the runner itself saw (skipped cells, its integrity snapshots).
export function startJudge(graderDir) {
  const judge = jsonLinesChild(venvPython(), ["-m", "rlf.judge.judge", "--serve", graderDir], {
    cwd: ROOT, env: { ...process.env, PYTHONPATH: join(ROOT, "py") }, name: "the judge process",
    // What the judge writes to stderr (a warning, a traceback) may quote a submission: each line
    // is passed on escaped and labelled, never as a line of the grader's own.
    onStderr: (line) => process.stderr.write(`[grade] judge stderr: ${printable(line, 2000)}\n`),
  });
  const ask = async (req) => {
    const msg = await judge.ask(req);
    if (msg.error) throw new Error(`judge: ${msg.error}`);
    return msg;
  };
  return { ask, close: judge.close };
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

const MAX_REPLAYS = 3; // restarts without a failing cell before the rest is not run at all
const NOT_RUN = "was not run: earlier cells kept hitting the limits";

// The runner's first words to a new kernel, before any of its own modules is imported: the
// working directory a new empty folder of the kernel's own memory file system, and sys.path
// only the runtime's and the site's packages (/lib/...: no '' or cwd entry, nothing a file on
// disk could shadow). The grader's page mounts no drive (tools/build.py), and every attempt has
// a fresh browser context, so nothing of another submission is there anyway; this makes sure
// of it. Then, once the lesson's packages are loaded, RUNNER_ORIGIN imports the runner's module
// and checks that it, and every module the kernel has loaded so far, came from /lib/ (the
// stdlib and the site's own wheels), else the attempt stops as the grader's failure.
export const RUNNER_ISOLATE = [
  "import sys as _s",
  "_s.path[:] = [_p for _p in _s.path if isinstance(_p, str) and _p.startswith('/lib/')]",
  "import os as _o, tempfile as _t",
  "_o.chdir(_t.mkdtemp(prefix='rlf-grade-'))",
  "del _s, _o, _t",
].join("\n");
export const RUNNER_ORIGIN = [
  "import sys as _s",
  "import rlf.grading.runner as _a", // (an import statement: the kernel loads the wheel for it)
  "_f = [(_n, getattr(_m, '__file__', None)) for _n, _m in list(_s.modules.items()) if _m is not None]",
  "_bad = sorted(_n for _n, _p in _f if isinstance(_p, str) and not _p.startswith('/lib/'))",
  "_rlf = [_n for _n, _p in _f if (_n == 'rlf' or _n.startswith('rlf.')) and not str(_p).startswith('/lib/python3.12/site-packages/rlf/')]",
  "if _bad or _rlf:",
  "    raise ImportError('modules from outside the site: ' + repr(sorted(_bad + _rlf)[:8]))",
  "del _s, _a, _f, _bad, _rlf",
].join("\n");

// One submission: each attempt in a fresh browser context with a kernel of its own, so nothing a
// student writes (files, storage, workers that outlive their page) reaches another attempt.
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
      const isolated = await execute(host, id, RUNNER_ISOLATE, { timeoutMs: 60_000 });
      if (isolated.status !== "ok") throw new Error(`the runner could not set up the kernel: ${isolated.error ? isolated.error.evalue : isolated.status}`);
      tp = mark("kernel", tp);
      // Only data goes in: the plan (no keys) and the cells to leave out, as Python literals.
      const values = { PLAN_JSON: pyString(JSON.stringify(planned.plan)),
        SKIP_LIST: `__import__("json").loads(${pyString(JSON.stringify(skipWhy))})` };
      // Student cells run through the session (exec), which the kernel's import scanner never
      // sees: load the packages that the lesson and the submission import before anything runs.
      const sources = [...master.cells.map((c) => c.source || ""), ...cellSources(sub.text)].join("\n");
      const preload = await execute(host, id, `import pyodide_js as _pj\nawait _pj.loadPackagesFromImports(${pyString(sources)})\ndel _pj`,
        { timeoutMs: 300_000 });
      if (preload.status !== "ok") logs.push(`package preload: ${preload.error ? reportedBy("kernel", preload.error.evalue) : preload.status}`);
      const origin = await execute(host, id, RUNNER_ORIGIN, { timeoutMs: 120_000 });
      if (origin.status !== "ok") throw new Error(`the runner's modules: ${origin.error ? printable(origin.error.evalue, 300) : origin.status}`);
      tp = mark("packages", tp);
      const before = await execute(host, id, snippets.snapshot, { timeoutMs: 60_000 });
      const start = await execute(host, id, fill(snippets.start, values), { timeoutMs: 120_000 });
      if (start.status !== "ok") throw new Error(`session start failed: ${start.error ? start.error.evalue : start.status}`);
      const info = JSON.parse(pyValue(start, false));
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
          + `${res.error ? ` ${reportedBy("submission", `${res.error.ename}: ${res.error.evalue}`)}` : ""}: the submission interfered with it`);
      }
      tp = mark("results", tp);
      const judged = await judge.ask({ op: "judge", ...ident, run: pyValue(res, true), skip: skipWhy,
        snapshots: [pyValue(before, false), pyValue(after, true)] });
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
// displayed when the snippet's final expression has run. `afterStudent`: the submission's code
// has run in this kernel, so a value that cannot be read (an IPython formatter of its own
// changed how a str is displayed) is the submission's doing, its verdict; before that, the
// grader's failure.
function pyValue(r, afterStudent) {
  const res = r.outputs.filter((o) => o.output_type === "execute_result").pop();
  try {
    if (!res) throw new PyStrError(`no value returned${r.error ? ` ${reportedBy("kernel", `${r.error.ename}: ${r.error.evalue}`)}` : ""}`);
    return parsePyStr((res.data || {})["text/plain"]);
  } catch (err) {
    if (afterStudent && err instanceof PyStrError) {
      throw new StudentFault("fake-grader-output", `the runner's own value came back unreadable (${err.message}): the submission `
        + "changed how the kernel displays values (an IPython formatter or display hook of its own?)");
    }
    throw err;
  }
}

// Text that is not the repr of a Python str.
export class PyStrError extends Error {}

const SIMPLE_ESCAPES = { n: "\n", t: "\t", r: "\r", "\\": "\\", "'": "'", '"': '"', a: "\x07", b: "\b", f: "\f", v: "\v", 0: "\0" };
const HEX = /^[0-9a-fA-F]+$/;

// The str a Python repr stands for. Anything else (another type, a broken escape, a code point
// beyond U+10FFFF) throws PyStrError, never another error. Linear in the length.
export function parsePyStr(s) {
  if (typeof s !== "string") throw new PyStrError(`not text but ${s === null ? "null" : typeof s}`);
  const q = s[0];
  if (s.length < 2 || (q !== "'" && q !== '"') || s[s.length - 1] !== q) {
    throw new PyStrError(`not a Python string literal: ${printable(s.slice(0, 40), 40)}`);
  }
  const parts = [];
  const hex = (i, n) => {
    const h = s.slice(i, i + n);
    if (h.length !== n || !HEX.test(h)) throw new PyStrError(`a broken \\ escape at character ${i}`);
    const c = parseInt(h, 16);
    if (c > 0x10ffff) throw new PyStrError(`no code point ${h}`);
    return String.fromCodePoint(c);
  };
  let start = 1;
  for (let i = 1; i < s.length - 1; i++) {
    if (s[i] !== "\\") continue;
    parts.push(s.slice(start, i));
    const n = s[++i];
    if (i >= s.length - 1) throw new PyStrError("an escape at the end of the literal");
    if (n === "x") { parts.push(hex(i + 1, 2)); i += 2; }
    else if (n === "u") { parts.push(hex(i + 1, 4)); i += 4; }
    else if (n === "U") { parts.push(hex(i + 1, 8)); i += 8; }
    else if (n in SIMPLE_ESCAPES) parts.push(SIMPLE_ESCAPES[n]);
    else parts.push(`\\${n}`);
    start = i + 1;
  }
  if (start > s.length - 1) throw new PyStrError("an escape runs past the end of the literal");
  parts.push(s.slice(start, s.length - 1));
  return parts.join("");
}

// The console line of one graded submission. Its file name, student id and lesson are the
// student's text (a file name may hold a newline or an escape sequence): printable, so that no
// submission can end this line or print one that looks like the grader's. Rubric points are not
// in the judge's points; the gradebook step applies OUT/marks.json and says what still awaits one.
export function gradeLine(sub, rec) {
  const r = rec.report;
  const num = (x) => (Number.isFinite(Number(x)) ? String(Number(x)) : "?");
  return `[grade] ${printable(sub.rel, 200)}: ${printable(sub.student, 100)} ${printable(sub.lesson || "?", 100)} `
    + (r ? `${num(r.points)}/${num(r.max_points)} (${printable(r.status, 40)}${r.manual_points > 0
      ? `; ${num(r.manual_points)} of them rubric points, counted once marked: the gradebook applies the marks` : ""})`
      : `not graded: ${printable(rec.error, 500)}`);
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
    "--lms-points", opts.lmsPoints, ...(opts.canvasIds ? ["--canvas-ids", opts.canvasIds] : []),
    ...(opts.canvasIdColumn ? ["--canvas-id-column", opts.canvasIdColumn] : [])];
  return spawnSync(venvPython(), args, { cwd: ROOT, stdio: "inherit" }).status === 0;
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
function previousRecord(file, digest) {
  if (!existsSync(file)) return null;
  try {
    const rec = JSON.parse(readFileSync(file, "utf8"));
    return rec.sha256 === digest && rec.code !== "grader-error" ? rec : null;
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

// What an attempt's profile keeps for the next: Chromium's HTTP cache and the code it compiled
// from it (JupyterLab's scripts, Pyodide's wasm). They hold only the site's own files: every
// request goes to the site's own server, which serves nothing else.
const PROFILE_KEEPS = new Set(["Cache", "Code Cache"]);

// Empty a browser profile that no browser uses of everything but PROFILE_KEEPS, and read it back:
// throws if anything else is left.
export function scrubProfile(dir) {
  const def = join(dir, "Default");
  const others = () => [...readdirSync(dir).filter((n) => n !== "Default"),
    ...(existsSync(def) ? readdirSync(def).filter((n) => !PROFILE_KEEPS.has(n)).map((n) => `Default/${n}`) : [])];
  for (const n of others()) rmSync(join(dir, n), { recursive: true, force: true });
  const left = others();
  if (left.length) throw new Error(`the grading profile still holds ${left.join(", ")} after it was emptied`);
}

/**
 * The kernel hosts of one grading job, one attempt at a time: each attempt a browser of its
 * own, on the job's profile folder. `open()` closes the last attempt's browser (Playwright
 * returns when its process has exited: every page and worker of it, a nested Web Worker that
 * outlived its page included, is gone), deletes everything of the profile but PROFILE_KEEPS and
 * checks that nothing else is left (the drive, IndexedDB, the Cache API, service workers, local
 * storage, cookies: all gone, on disk, with no process left to write them), then launches a new
 * browser there and opens the grader's page. So no attempt can reach the next, as with a fresh
 * context, while the page and the kernel start with warm caches: a fresh context per attempt
 * (--ahead) took 3.7x as long for the page (median 50.5 s against 13.5, 10 submissions each,
 * 2 jobs, load 19-26, 2026-12-25). Until then the browser stayed up between attempts and only the
 * site's storage was cleared: a nested worker wrote past the clearing and the next kernel
 * imported what it planted.
 */
export function gradingSlot(proxyUrl, { quiet = false } = {}) {
  const dir = mkdtempSync(join(tmpdir(), "rlf-grade-profile-"));
  let context = null;
  const end = async () => {
    const c = context;
    context = null;
    if (c) await c.close().catch(() => {});
  };
  return {
    async open() {
      await end();
      // Chromium's lock names its process while it runs; a process of it still alive means the
      // last attempt's browser did not end, and its profile is not emptied under it
      let pid = null;
      try {
        pid = Number(readlinkSync(join(dir, "SingletonLock")).split("-").pop());
        process.kill(pid, 0);
      } catch {
        pid = null; // no lock, or its process has exited (a crashed browser leaves its lock behind)
      }
      if (pid) throw new Error(`the last attempt's browser (process ${pid}) is still running`);
      scrubProfile(dir);
      const launched = await launchGradingBrowser(proxyUrl, { profileDir: dir, quiet });
      quiet = true; // said once
      context = launched.context;
      const page = context.pages()[0] || await context.newPage();
      try {
        await loadKernelPage(page, proxyUrl);
      } catch (err) {
        await end();
        throw err;
      }
      return { page, close: end };
    },
    async close() {
      await end();
      rmSync(dir, { recursive: true, force: true });
    },
  };
}

// The grader's command line (tools/cli.mjs, tools/grade-main.mjs, the specs). `prepare` runs
// once the arguments are known to be good (tools/cli.mjs: set-up and build).
export async function runGradeCli(argv, { prepare } = {}) {
  const { opts, exit } = parseOrUsage(() => parseArgs(argv), GRADE_USAGE, 1);
  if (exit !== undefined) return exit;
  prepare?.();
  if (!opts.inputs.length) return writeGradebook(opts) ? 0 : 1; // --marks only: merge, no re-grading
  // SIGTERM (a CI runner's cancel, `kill`, a container stop) stops the grader as Ctrl+C does:
  // every record written so far is kept and the same command resumes from them. Without this,
  // Playwright's own SIGTERM handler closed the browser and the grader graded on to the end.
  process.once("SIGTERM", () => {
    process.stderr.write("[grade] SIGTERM: stopping; the records written so far are kept (run the same command to resume)\n");
    process.exit(143);
  });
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
  const subs = files.map((f) => intake(f, base, masters, opts)); // never throws: a bad file is its own verdict
  const recDir = join(opts.out, "records");
  mkdirSync(recDir, { recursive: true });
  const names = subs.map((sub) => recordName(sub.rel));
  const todo = subs.map((sub, i) => ({ sub, name: names[i] }))
    .filter(({ sub, name }) => !(opts.resume && previousRecord(join(recDir, name), sub.digest)));
  console.log(`[grade] ${subs.length} submissions (shard ${opts.shard.join("/")}), ${opts.jobs} in parallel`
    + (todo.length < subs.length ? `; ${subs.length - todo.length} already graded in ${opts.out}, kept` : ""));
  const py = spawnSync(venvPython(), ["-c",
    "import json, sys; sys.path.insert(0, 'py'); from rlf.grading.runner import runner_snippets; print(json.dumps(runner_snippets()))"],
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
    // By default each attempt has a browser of its own on its job's profile, emptied of
    // everything but the caches while no browser runs (gradingSlot). With --ahead N, every
    // attempt takes a fresh context of one shared browser instead (its own storage partition,
    // gone with its pages and workers when the attempt closes it), N of them opened in advance:
    // for machines with cores to spare (npm run bench -- --only grade). Either way a worker that
    // a submission started and that outlives its page reaches nothing a later attempt reads.
    // (Browsers are launched when the first attempt needs one: a batch of verdicts needs none.)
    let launched = null;
    const browser = () => (launched ??= launchGradingBrowser(url).then((b) => {
      console.log(`[grade] Chromium sandbox ${b.sandbox ? "on" : "off"}; every request goes through the site's own server`);
      return b;
    }));
    const needKernels = todo.filter(({ sub }) => !sub.verdict && sub.lesson).length;
    const pool = opts.ahead > 0 ? hostPool(async () => openKernelHost((await browser()).browser, url), Math.min(opts.ahead, needKernels)) : null;
    const slots = pool ? [] : Array.from({ length: jobs }, (_, k) => gradingSlot(url, { quiet: k > 0 }));
    let told = false;
    try {
      let next = 0;
      const worker = async (k) => {
        const openHost = pool ? () => pool.take() : async () => {
          const host = await slots[k].open();
          if (!told) {
            told = true;
            console.log("[grade] each attempt: a browser of its own on its job's emptied profile; every request goes through the site's own server");
          }
          return host;
        };
        while (next < todo.length) {
          const { sub, name } = todo[next++];
          let rec;
          if (sub.verdict) rec = errorRecord(sub, sub.verdict.error, sub.verdict.code);
          else if (!sub.lesson) {
            rec = errorRecord(sub, "cannot tell which lesson this is (no metadata.rlf.id and no lesson id in the file name)",
              "unknown-lesson");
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
                  rec = errorRecord(sub, printable(String(err.message || err).split("\n")[0], 500));
                }
              }
            }
          }
          rec.sha256 = sub.digest;
          writeAtomic(join(recDir, name), jsonText(rec, 1)); // now, so a crash later loses nothing; C1, bidi escaped
          graded += 1;
          console.log(gradeLine(sub, rec));
        }
      };
      await Promise.all(Array.from({ length: jobs }, (_, k) => worker(k)));
    } finally {
      if (pool) await pool.close();
      await Promise.all(slots.map((slot) => slot.close()));
      if (launched) await launched.then((b) => b.browser.close()).catch(() => {});
      judge.close();
    }
  } else judge.close();
  server.close();
  if (refused.length) console.log(`[grade] ${refused.length} requests for other origins were refused (first: ${printable(refused[0], 200)})`);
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
