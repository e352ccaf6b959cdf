// Headless grading in the students' own runtime:
//   npm run grade -- <files or folders> [--out DIR] [--shard i/n] [--jobs N] [--grader-dir DIR]
//                    [--cell-timeout S] [--notebook-timeout S] [--student-from metadata|filename]
//                    [--lesson ID]   (grade every file against lesson ID, e.g. one folder per lesson)
//                    [--marks FILE]  (merge rubric marks, CSV or JSON; without submissions: only
//                                     merge them into OUT's gradebook, no re-grading)
//
// Each submitted .ipynb runs in a fresh JupyterLite Pyodide kernel in headless Chromium (one
// browser, reused). The lesson is rebuilt from the instructor's master file (build/grader/, never
// part of the site): locked and test cells restored, only answer cells taken from the student;
// hidden tests and answer keys enter the kernel only after every student cell has run (see
// py/rlf/grading/autograde.py). Writes OUT/records/*.json, then (tools/gradebook.py) OUT/gradebook.csv,
// OUT/gradebook.json, the LMS CSVs, OUT/feedback/*.txt, OUT/manual/*.csv
// and OUT/summary.json (all in py/rlf/grading/AUTHORING.md). Exit 0 when every submission got a grade (whatever the grade), 2 when
// grading itself failed for some submission, 1 on bad arguments.
import { randomBytes } from "node:crypto";
import { spawnSync } from "node:child_process";
import { existsSync, mkdirSync, readFileSync, readdirSync, statSync, writeFileSync } from "node:fs";
import { basename, dirname, join, relative, resolve } from "node:path";
import { fileURLToPath } from "node:url";
import { execute, openKernelHost, shutdownKernel, startKernel } from "./kernel-exec.mjs";
import { launchBrowser } from "./run-lessons.mjs";
import { serve } from "./serve.mjs";
import { whoSubmitted } from "./submission-id.mjs";

const ROOT = dirname(dirname(fileURLToPath(import.meta.url)));

export function parseArgs(argv) {
  const opts = { inputs: [], out: resolve("grades"), shard: [1, 1], jobs: 2, graderDir: join(ROOT, "build", "grader"),
    cellTimeout: 60, notebookTimeout: 600, studentFrom: "metadata", marks: [] };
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
    else if (a === "--grader-dir") opts.graderDir = resolve(next());
    else if (a === "--cell-timeout") opts.cellTimeout = Number(next());
    else if (a === "--notebook-timeout") opts.notebookTimeout = Number(next());
    else if (a === "--student-from") opts.studentFrom = next();
    else if (a === "--lesson") opts.lesson = next();
    else if (a === "--marks") opts.marks.push(resolve(next()));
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

const pyString = (s) => JSON.stringify(s); // a JSON string literal is a valid Python literal

function cellSources(text) {
  try {
    return (JSON.parse(text).cells || []).filter((c) => c.cell_type === "code").map((c) => [].concat(c.source).join(""));
  } catch {
    return [];
  }
}

function fill(snippet, values) {
  let out = snippet;
  for (const [k, v] of Object.entries(values)) out = out.split(k).join(v);
  return out;
}

async function gradeOne(host, sub, masters, opts, snippets) {
  const master = masters.get(sub.lesson);
  const { secrets, ...pub } = master;
  const t0 = Date.now();
  const deadline = t0 + opts.notebookTimeout * 1000;
  const skipWhy = {}; // cell index -> why it is skipped on replay
  const skipped = () => Object.keys(skipWhy).map(Number);
  const logs = [];
  let truncated = false;
  for (let attempt = 0; attempt < 4; attempt++) {
    const id = await startKernel(host);
    try {
      const values = { MASTER_PUBLIC_JSON: pyString(JSON.stringify(pub)), SUBMISSION_TEXT: pyString(sub.text),
        STUDENT_ID: pyString(sub.student), SKIP_LIST: JSON.stringify(skipWhy) }; // {"k": reason}: a JSON object is a Python dict
      // Student cells run through the session (exec), which the kernel's import scanner never
      // sees: load the packages that the lesson and the submission import before anything runs.
      const sources = [...pub.cells.map((c) => c.source || ""), ...cellSources(sub.text)].join("\n");
      const preload = await execute(host, id, `import pyodide_js as _pj\nawait _pj.loadPackagesFromImports(${pyString(sources)})\ndel _pj`,
        { timeoutMs: 300_000 });
      if (preload.status !== "ok") logs.push(`package preload: ${preload.error ? preload.error.evalue : preload.status}`);
      const before = await execute(host, id, snippets.snapshot, { timeoutMs: 60_000 });
      const start = await execute(host, id, fill(snippets.start, values), { timeoutMs: 120_000 });
      if (start.status !== "ok") throw new Error(`session start failed: ${start.error ? start.error.evalue : start.status}`);
      const info = JSON.parse(pyValue(start));
      let timedOut = null;
      for (let k = 0; k < info.n_cells; k++) {
        // a skipped cell still goes through the session, which records it (no code runs)
        const left = deadline - Date.now();
        const limit = Math.min(opts.cellTimeout * 1000, Math.max(1000, left));
        const r = await execute(host, id, fill(snippets.cell, { K: String(k) }), { timeoutMs: limit });
        if (r.status === "timeout" || r.status === "dead") {
          timedOut = { k, why: r.status === "timeout" ? "time limit" : "the kernel died" };
          break;
        }
        if (r.truncated) truncated = true;
        // A cell that ran out of memory leaves whatever it hoarded in the namespace, and every
        // later checkpoint copy and hidden test then crawls or fails: replay without it, as
        // for a time limit, so the rest of the notebook is graded in a healthy kernel.
        if (cellError(r) === "MemoryError") {
          timedOut = { k, why: "out of memory" };
          break;
        }
      }
      if (timedOut !== null) {
        logs.push(`cell ${timedOut.k}: ${timedOut.why}; kernel restarted, replaying without it`);
        skipWhy[timedOut.k] = timedOut.why;
        continue; // replay in a new kernel (the finally block shuts this one down)
      }
      await execute(host, id, snippets.collect, { timeoutMs: 60_000 });
      const after = await execute(host, id, snippets.snapshot, { timeoutMs: 60_000 });
      const tamper = snapshotDiff(pyValue(before), pyValue(after));
      const nonce = randomBytes(16).toString("hex");
      const fin = await execute(host, id, fill(snippets.finish, { SECRETS_JSON: pyString(JSON.stringify(secrets)),
        NONCE: pyString(nonce) }), { timeoutMs: 300_000 });
      if (fin.status !== "ok") throw new Error(`finish failed: ${fin.error ? `${fin.error.ename}: ${fin.error.evalue}` : fin.status}`);
      const report = JSON.parse(pyValue(fin));
      if (report.nonce !== nonce) throw new Error("the report does not carry this run's nonce (forged or replayed)");
      return { file: sub.rel, student: sub.student, lesson: sub.lesson, identity: sub.identity, report, tamper, skipped_cells: skipped(), skip_reasons: skipWhy,
        truncated, log: logs, seconds: (Date.now() - t0) / 1000 };
    } finally {
      await shutdownKernel(host, id).catch(() => {});
    }
  }
  throw new Error(`gave up after skipping ${skipped().length} cells (time limit, memory or a dead kernel)`);
}

// The exception name a session cell recorded (run_cell_json), or null.
export function cellError(r) {
  try {
    return JSON.parse(pyValue(r)).error || null;
  } catch {
    return null;
  }
}

// A Python str's repr from text/plain, as produced by an expression statement: '...'.
function pyValue(r) {
  const res = r.outputs.find((o) => o.output_type === "execute_result");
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

// Same rule as rlf.grading.guard.diff: changed or vanished entries, minus what the kernel
// itself replaces on every execution.
const KERNEL_VOLATILE = new Set(["builtins.input", "builtins.raw_input", "builtins.getpass", "sys.excepthook"]);
function snapshotDiff(beforeJson, afterJson) {
  const a = JSON.parse(beforeJson);
  const b = JSON.parse(afterJson);
  return Object.keys(a).filter((k) => !KERNEL_VOLATILE.has(k) && a[k] !== b[k]);
}

const errorRecord = (sub, error, code = "grader-error") => ({ file: sub.rel, student: sub.student, lesson: sub.lesson,
  identity: sub.identity, report: null, error, code });

// tools/gradebook.py: records -> gradebook, feedback, exports; merges --marks files.
function writeGradebook(opts) {
  if (!existsSync(join(opts.out, "records"))) {
    process.stderr.write(`[grade] no records in ${opts.out}: grade the submissions into it first\n`);
    return false;
  }
  const args = [join(ROOT, "tools", "gradebook.py"), opts.out, ...opts.marks.flatMap((m) => ["--marks", m])];
  return spawnSync(join(ROOT, ".venv", "bin", "python"), args, { cwd: ROOT, stdio: "inherit" }).status === 0;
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
  console.log(`[grade] ${subs.length} submissions (shard ${opts.shard.join("/")}), ${opts.jobs} in parallel`);
  const py = spawnSync(join(ROOT, ".venv", "bin", "python"), ["-c",
    "import json, sys; sys.path.insert(0, 'py'); from rlf.grading.autograde import runner_snippets; print(json.dumps(runner_snippets()))"],
    { cwd: ROOT, encoding: "utf8" });
  if (py.status !== 0) throw new Error(`cannot read the runner snippets: ${py.stderr}`);
  const snippets = JSON.parse(py.stdout);

  const { server, url } = await serve({ root: join(ROOT, "dist"), port: 0 });
  const browser = await launchBrowser();
  const reports = [];
  let failures = 0;
  const t0 = Date.now();
  try {
    let next = 0;
    const worker = async () => {
      let host = await openKernelHost(browser, url);
      while (next < subs.length) {
        const sub = subs[next++];
        let rec;
        if (!sub.lesson) {
          rec = errorRecord(sub, "cannot tell which lesson this is (no metadata.rlf.id and no lesson id in the file name)",
            "unknown-lesson");
        } else {
          // A failure of the grader itself (a crashed page, a site rebuilt under it) gets one
          // more try on a fresh page before it is recorded; a student's code cannot cause one.
          for (let attempt = 1; attempt <= 2 && !rec; attempt++) {
            try {
              rec = await gradeOne(host, sub, masters, opts, snippets);
            } catch (err) {
              if (attempt === 2) {
                failures += 1;
                rec = errorRecord(sub, err.message.split("\n")[0]);
              }
              await host.close().catch(() => {});
              host = await openKernelHost(browser, url);
            }
          }
        }
        reports.push(rec);
        const r = rec.report;
        console.log(`[grade] ${sub.rel}: ${sub.student} ${sub.lesson || "?"} `
          + (r ? `${r.points}/${r.max_points} (${r.status})` : `not graded: ${rec.error}`));
      }
      await host.close();
    };
    await Promise.all(Array.from({ length: Math.min(opts.jobs, subs.length || 1) }, worker));
  } finally {
    await browser.close();
    server.close();
  }
  const seconds = (Date.now() - t0) / 1000;
  mkdirSync(join(opts.out, "records"), { recursive: true });
  reports.forEach((r, i) => writeFileSync(join(opts.out, "records", `${String(i).padStart(5, "0")}.json`), JSON.stringify(r, null, 1)));
  if (!writeGradebook(opts)) {
    process.stderr.write("[grade] writing the gradebook failed\n");
    return 2;
  }
  const summary = { submissions: subs.length, grader_failures: failures, seconds, per_minute: subs.length / (seconds / 60) };
  writeFileSync(join(opts.out, "summary.json"), JSON.stringify(summary, null, 1));
  console.log(`[grade] ${subs.length} graded in ${seconds.toFixed(1)} s (${summary.per_minute.toFixed(1)}/min); gradebook in ${opts.out}`);
  if (failures) process.stderr.write(`[grade] grading itself failed for ${failures} submission(s): see gradebook errors\n`);
  return failures ? 2 : 0;
}
