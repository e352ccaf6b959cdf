// Headless lesson runner: opens notebooks in the real JupyterLite UI in headless Chromium, runs
// every code cell through the notebook's own commands, and reports errors by lesson, cell index
// and traceback. Writes per-lesson timings (navigation -> kernel idle, run-all) as JSON.
//
// `npm run lessons [-- options] [notebooks]` (LESSONS_USAGE below).
import { mkdirSync, mkdtempSync, readFileSync, rmSync, writeFileSync } from "node:fs";
import { createServer } from "node:net";
import { tmpdir } from "node:os";
import { basename, dirname, extname, join, resolve } from "node:path";
import { fileURLToPath } from "node:url";
import { spawnSync } from "node:child_process";
import { isMain, numberOption, parseCommandLine, parseOrUsage } from "./args.mjs";
import { CHROMIUM_ARGS, findBrowser } from "./browser.mjs";
import { serve } from "./serve.mjs";
import { venvPython } from "./venv.mjs";

const ROOT = dirname(dirname(fileURLToPath(import.meta.url)));
const DIST = join(ROOT, "dist");
const ANSI = /\u001b\[[0-9;]*[A-Za-z]/g;

// Text from a notebook, a file name or a kernel, made safe for one console line: every control
// character (C0, DEL, C1: newlines, ESC and so ANSI/OSC sequences), the Unicode line and
// paragraph separators, bidirectional overrides, zero-width marks and lone surrogates become
// escapes (\n, \x1b, \u2028), and a backslash is doubled, so the text can neither end the
// line, start one of its own (a forged "[grade] ..." line), move the cursor nor hide what
// follows. At most `max` characters are shown (then "…"). Linear in the text's length.
const SPECIAL = { "\n": "\\n", "\r": "\\r", "\t": "\\t", "\\": "\\\\" };
export function printable(text, max = 500) {
  const s = String(text);
  let out = "";
  let shown = 0;
  for (let i = 0; i < s.length; i++) {
    if (shown >= max) return `${out}…`;
    const c = s.charCodeAt(i);
    const ch = s[i];
    shown += 1;
    if (SPECIAL[ch]) out += SPECIAL[ch];
    else if (c < 0x20 || (c >= 0x7f && c < 0xa0)) out += `\\x${c.toString(16).padStart(2, "0")}`;
    else if (c >= 0xd800 && c < 0xdc00 && i + 1 < s.length && (s.charCodeAt(i + 1) & 0xfc00) === 0xdc00) {
      out += ch + s[++i]; // a whole astral character (an emoji): shown as it is
    } else if ((c >= 0xd800 && c < 0xe000) || c === 0x2028 || c === 0x2029 || c === 0x061c || c === 0x200b
      || (c >= 0x200c && c <= 0x200f) || (c >= 0x202a && c <= 0x202e) || (c >= 0x2060 && c <= 0x2069) || c === 0xfeff) {
      out += `\\u${c.toString(16).padStart(4, "0")}`;
    } else out += ch;
  }
  return out;
}

// What a submission's (or a lesson's) own code made the kernel say, labelled as such wherever
// the runner passes it on, so that it is never read as the runner's own words.
export const reportedBy = (who, text, max = 300) => `[${who}'s own report: "${printable(text, max)}"]`;

export async function launchBrowser() {
  const { chromium } = await import("playwright-core");
  const executablePath = findBrowser({ required: true });
  return chromium.launch({ executablePath, headless: true, args: CHROMIUM_ARGS });
}

// Load a lesson source (.md via jupytext in the venv) or notebook (.ipynb) from disk.
export function readNotebook(file) {
  if (extname(file) === ".ipynb") return JSON.parse(readFileSync(file, "utf8"));
    // A graded lesson runs in its instructor version (reference solutions in), as the build makes it.
  const r = spawnSync(venvPython(), ["-c", "import sys, json; sys.path.insert(0, 'tools'); from lessons import load_lesson, is_graded; "
    + "from pathlib import Path; p = Path(sys.argv[1]); nb = load_lesson(p)\n"
    + "if is_graded(nb):\n    from rlf.judge.assign import assign_all; nb = assign_all(nb, name=p.name).instructor\n"
    + "print(json.dumps(nb))", file], { cwd: ROOT, encoding: "utf8" });
  if (r.status !== 0) throw new Error(`could not convert ${file}: ${r.stderr.trim().split("\n").pop()}`);
  return JSON.parse(r.stdout);
}

// Every request must stay on the site: anything else is recorded and aborted.
export async function guardNetwork(context, baseUrl) {
  const external = [];
  const origin = new URL(baseUrl).origin;
  await context.route("**/*", (route) => {
    const url = route.request().url();
    // the exact origin: "http://127.0.0.1:4800" is a prefix of "http://127.0.0.1:48001/…"
    if (sameSite(url, origin) || url.startsWith("data:") || url.startsWith("blob:")) return route.continue();
    external.push(url);
    return route.abort("blockedbyclient");
  });
  return external;
}

// What a run leaves in the site's storage: the drive, settings, the service worker and its caches,
// and the rest of what a page can write for its origin.
const SITE_STORAGE = "cookies,file_systems,indexeddb,local_storage,websql,service_workers,cache_storage,shared_storage,storage_buckets";

/**
 * A browser profile on disk (a temporary folder), used by one run at a time: `launch(dir)`
 * resolves to Playwright's persistent context there. `fresh()` closes every page a run left
 * open and empties `origin`'s storage (SITE_STORAGE), so the next run starts as on a first visit
 * while the HTTP cache and V8's code cache (JupyterLab's compiled scripts, Pyodide's compiled
 * wasm) carry over, as in a student's browser on any later visit. A fresh context keeps no such
 * cache, and request routing switches it off, so a profile's network guard is its proxy.
 * `dead` turns true when the browser goes away (a crash). Used by openWarmProfile (lessons) and
 * tools/grade.mjs (gradingSlot).
 */
export async function openProfile(launch, origin) {
  const dir = mkdtempSync(join(tmpdir(), "rlf-profile-"));
  let context;
  try {
    context = await launch(dir);
  } catch (err) {
    rmSync(dir, { recursive: true, force: true });
    throw err;
  }
  const blank = context.pages()[0] || await context.newPage();
  const cdp = await context.newCDPSession(blank);
  const profile = {
    context,
    dead: false,
    async fresh() {
      for (const page of context.pages()) if (page !== blank) await page.close().catch(() => {});
      await cdp.send("Storage.clearDataForOrigin", { origin, storageTypes: SITE_STORAGE });
    },
    async close() {
      await context.close().catch(() => {});
      rmSync(dir, { recursive: true, force: true });
    },
  };
  context.on("close", () => { profile.dead = true; });
  return profile;
}

/**
 * The profile the lessons run in (lessons.spec, `npm run lessons`): openProfile, with a notebook
 * start with `import numpy, matplotlib.pyplot` at 9.3 CPU-s here against 12.4 in a fresh context
 * (2 cores, 2026-12-22, 10 starts each). The first visit itself is what the shell-offline and
 * kernel-prewarm specs test, in fresh contexts.
 *
 * Nothing may leave the site: the profile's proxy is a local port that drops every connection,
 * with only the site's host:port let past it; `<-loopback>` switches off Chromium's implicit
 * bypass for loopback, so other local ports are blocked too. Every request to another origin is
 * recorded.
 */
export async function openWarmProfile(baseUrl) {
  const { chromium } = await import("playwright-core");
  const { host, origin } = new URL(baseUrl);
  const sink = createServer((socket) => socket.destroy());
  await new Promise((ok) => sink.listen(0, "127.0.0.1", ok));
  let profile;
  try {
    profile = await openProfile((dir) => chromium.launchPersistentContext(dir, {
      executablePath: findBrowser({ required: true }), headless: true, args: CHROMIUM_ARGS,
      proxy: { server: `http://127.0.0.1:${sink.address().port}`, bypass: `<-loopback>,${host}` },
    }), origin);
  } catch (err) {
    sink.close();
    throw err;
  }
  let external = [];
  profile.context.on("request", (req) => {
    const url = req.url();
    if (!sameSite(url, origin) && !url.startsWith("data:") && !url.startsWith("blob:") && !external.includes(url)) external.push(url);
  });
  return {
    context: profile.context,
    /** Empty the site's storage; returns the list this run's outside requests are recorded in. */
    async begin() {
      await profile.fresh();
      external = [];
      return external;
    },
    async close() {
      await profile.close();
      sink.close();
    },
  };
}

function sameSite(url, origin) {
  try {
    return new URL(url).origin === origin;
  } catch {
    return false;
  }
}

// In-page helpers, evaluated inside the JupyterLite page (window.jupyterapp is exposed).
export async function waitForKernel(page, timeoutMs) {
  await page.waitForFunction(() => window.jupyterapp && window.jupyterapp.shell && window.jupyterapp.shell.currentWidget
    && window.jupyterapp.shell.currentWidget.sessionContext, null, { timeout: timeoutMs, polling: 100 });
  await page.evaluate(async (timeoutMs) => {
    const panel = window.jupyterapp.shell.currentWidget;
    await panel.context.ready;
    await panel.sessionContext.ready;
    const deadline = Date.now() + timeoutMs;
    for (;;) {
      const kernel = panel.sessionContext.session && panel.sessionContext.session.kernel;
      if (kernel && kernel.status === "idle" && kernel.connectionStatus === "connected") {
        await kernel.info; // the kernel answered kernel_info: Pyodide and the kernel are up
        if (kernel.status === "idle") return;
      }
      if (Date.now() > deadline) throw new Error(`kernel not idle after ${timeoutMs / 1000} s (status ${kernel && kernel.status})`);
      await new Promise((r) => setTimeout(r, 100));
    }
  }, timeoutMs);
}

async function runCells(page, cellTimeoutMs) {
  const count = await page.evaluate(() => window.jupyterapp.shell.currentWidget.content.model.cells.length);
  const cells = [];
  for (let i = 0; i < count; i++) {
    const t0 = Date.now();
    const type = await page.evaluate((i) => window.jupyterapp.shell.currentWidget.content.model.cells.get(i).type, i);
    if (type !== "code") continue;
    const run = page.evaluate(async (i) => {
      const app = window.jupyterapp;
      const nb = app.shell.currentWidget.content;
      nb.activeCellIndex = i;
      await app.commands.execute("notebook:run-cell");
      const cell = nb.model.cells.get(i);
      return { outputs: cell.outputs.toJSON(), executionCount: cell.executionCount };
    }, i);
    let timer;
    const timeout = new Promise((_, rej) => { timer = setTimeout(() => rej(new Error("timeout")), cellTimeoutMs); });
    let result;
    try {
      result = await Promise.race([run, timeout]);
    } catch (err) {
      if (err.message !== "timeout") throw err;
      cells.push({ index: i, seconds: (Date.now() - t0) / 1000, error: { ename: "CellTimeout",
        evalue: `cell ${i} still running after ${cellTimeoutMs / 1000} s`, traceback: "" } });
      return { cells, timedOut: true };
    } finally {
      clearTimeout(timer);
    }
    const err = errorOf(result.outputs);
    const entry = { index: i, seconds: (Date.now() - t0) / 1000 };
    if (err) entry.error = err;
    entry.outputs = result.outputs;
    cells.push(entry);
    if (err) break; // like run-all: later cells depend on this one
  }
  return { cells, timedOut: false };
}

// Upload a notebook into the page's browser storage under `path` (used for files that are not
// part of the built site: fixtures, submissions).
export async function uploadNotebook(page, path, notebook) {
  await page.waitForFunction(() => window.jupyterapp && window.jupyterapp.serviceManager, null, { timeout: 60_000 });
  await page.evaluate(async ({ path, notebook }) => {
    const contents = window.jupyterapp.serviceManager.contents;
    const dir = path.split("/").slice(0, -1).join("/");
    if (dir) {
      try { await contents.get(dir, { content: false }); } catch {
        const made = await contents.newUntitled({ type: "directory", path: "" });
        await contents.rename(made.path, dir);
      }
    }
    await contents.save(path, { type: "notebook", format: "json", content: notebook });
  }, { path, notebook });
}

/**
 * Run one notebook with fresh storage and a fresh kernel: in a fresh browser context, or in a
 * page of `profile` (openWarmProfile: the same, with warm HTTP and code caches).
 * `lesson` is {name, path} for a built lesson or {name, notebook} for an uploaded one.
 */
export async function runNotebook(browser, baseUrl, lesson, { cellTimeoutMs = 300_000, kernelTimeoutMs = 240_000,
  onConsole, inspect, beforeRun, profile } = {}) {
  const context = profile ? profile.context : await browser.newContext();
  const external = profile ? await profile.begin() : await guardNetwork(context, baseUrl);
  const page = await context.newPage();
  const consoleErrors = [];
  const transfer = { bytes: 0, requests: 0 };
  page.on("response", (res) => {
    transfer.requests += 1;
    transfer.bytes += Number(res.headers()["content-length"] || 0);
  });
  page.on("console", (msg) => {
    if (msg.type() === "error") {
      const where = msg.location() && msg.location().url;
      consoleErrors.push(where && !msg.text().includes(where) ? `${msg.text()} [${where}]` : msg.text());
    }
    if (onConsole) onConsole(msg);
  });
  page.on("pageerror", (err) => consoleErrors.push(String(err.stack || err).split("\n").slice(0, 3).join(" | ")));
  const report = { lesson: lesson.name, ok: false };
  try {
    let path = lesson.path;
    if (lesson.notebook) {
      path = `uploads/${lesson.name}.ipynb`;
      await page.goto(`${baseUrl}lite/tree/index.html`);
      await uploadNotebook(page, path, lesson.notebook);
    }
    const t0 = Date.now();
    const before = transfer.bytes;
    await page.goto(`${baseUrl}lite/notebooks/index.html?path=${encodeURIComponent(path)}`);
    await waitForKernel(page, kernelTimeoutMs);
    report.kernelIdleSeconds = (Date.now() - t0) / 1000;
    report.bytesToKernelIdle = transfer.bytes - before;
    if (beforeRun) await beforeRun(page);
    const t1 = Date.now();
    const { cells, timedOut } = await runCells(page, cellTimeoutMs);
    report.runAllSeconds = (Date.now() - t1) / 1000;
    report.cells = cells.map(({ outputs, ...rest }) => ({ ...rest, text: outputText(outputs).slice(0, 4000) }));
    report.outputs = Object.fromEntries(cells.map((c) => [c.index, c.outputs]));
    const failed = cells.find((c) => c.error);
    if (failed) report.error = { cell: failed.index, ...failed.error };
    report.timedOut = timedOut;
    report.ok = !failed && !timedOut;
    if (inspect) {
      try {
        report.inspected = await inspect(page, report);
      } catch (err) {
        report.ok = false;
        report.error = { cell: null, ename: "InspectError", evalue: err.message.split("\n")[0], traceback: err.stack || "" };
      }
    }
  } catch (err) {
    report.error = { cell: null, ename: "RunnerError", evalue: err.message.split("\n")[0], traceback: err.stack || "" };
  } finally {
    report.externalRequests = [...external];
    report.bytesTotal = transfer.bytes;
    report.requests = transfer.requests;
    if (external.length) {
      report.ok = false;
      report.error = report.error || { cell: null, ename: "ExternalRequest", evalue: `tried to fetch ${external[0]}`, traceback: "" };
    }
    report.consoleErrors = consoleErrors.slice(0, 20);
    if (profile) await page.close();
    else await context.close();
  }
  return report;
}

// The text a reader sees in a cell's outputs (streams, text/plain and errors), for reports and
// for reading values back (tools/kernel-exec.mjs).
export function outputText(outputs = []) {
  return outputs.map((o) => {
    if (o.output_type === "stream") return [].concat(o.text).join("");
    if (o.data && o.data["text/plain"]) return [].concat(o.data["text/plain"]).join("") + "\n";
    if (o.output_type === "error") return `${o.ename}: ${o.evalue}\n`;
    return "";
  }).join("");
}

// The first error among a cell's outputs as {ename, evalue, traceback} (plain text), or null.
// pyodide-kernel 0.6.1 reports ename as "<class 'ValueError'>": the plain name is kept.
export function errorOf(outputs = []) {
  const err = outputs.find((o) => o.output_type === "error");
  if (!err) return null;
  return { ename: String(err.ename).replace(/^<class '(?:builtins\.)?(.+)'>$/, "$1"), evalue: err.evalue,
    traceback: (err.traceback || []).join("\n").replace(ANSI, "") };
}

// Every built lesson. Graded ones run in their instructor version (build/instructor/), uploaded
// into the page: the student version stops, by design, at the first exercise left blank.
export function builtLessons() {
  const manifest = JSON.parse(readFileSync(join(DIST, "lessons.json"), "utf8"));
  return manifest.lessons.map((l) => (l.graded
    ? { name: l.id, notebook: JSON.parse(readFileSync(join(ROOT, "build", "instructor", `${l.id}.ipynb`), "utf8")) }
    : { name: l.id, path: l.path }));
}

// The failure of one lesson, for the console: what the notebook's own code raised (its
// exception and traceback, which it controls) is escaped (printable) and every traceback line
// indented under the runner's FAIL line, so that none can pass for a line of the runner's.
export function formatFailure(r) {
  const where = r.error.cell === null ? "before any cell ran" : `cell ${r.error.cell}`;
  const tb = String(r.error.traceback || "").split("\n").filter((l) => l.trim()).map((l) => `    | ${printable(l, 2000)}`);
  return [`FAIL ${printable(r.lesson)} (${where}): ${printable(r.error.ename, 200)}: ${printable(r.error.evalue, 2000)}`, ...tb].join("\n");
}

export const LESSONS_USAGE = `usage: npm run lessons [-- [options] [path/to/x.md|x.ipynb ...]]
  (no notebooks: every built lesson; a notebook given is uploaded into the browser's storage)
  --out FILE             the report (default reports/lessons.json)
  --cell-timeout S       seconds a cell may run (default 300)
  --kernel-timeout S     seconds until the kernel is idle (default 240)
  --help                 this text
Exit status: 0 when every notebook ran, 1 when one failed, 2 on bad arguments.`;

// The runner's options from its command line; a bad one throws a UsageError.
export function parseLessonsArgs(argv) {
  const { values: v, positionals } = parseCommandLine(argv, { positionals: true, options: {
    out: { type: "string" }, "cell-timeout": { type: "string" }, "kernel-timeout": { type: "string" } } });
  return { help: v.help, out: v.out ? resolve(v.out) : join(ROOT, "reports", "lessons.json"), files: positionals.map((f) => resolve(f)),
    cellTimeout: numberOption(v, "cell-timeout") ?? 300, kernelTimeout: numberOption(v, "kernel-timeout") ?? 240 };
}

// `prepare` runs once the arguments are known to be good (tools/cli.mjs: set-up and build).
export async function runLessonsCli(argv, { prepare } = {}) {
  const { opts, exit } = parseOrUsage(() => parseLessonsArgs(argv), LESSONS_USAGE);
  if (exit !== undefined) return exit;
  prepare?.();
  const lessons = opts.files.length
    ? opts.files.map((f) => ({ name: basename(f).replace(/\.(md|ipynb)$/, ""), notebook: readNotebook(f) }))
    : builtLessons();
  const { server, url } = await serve({ root: DIST, port: 0 });
  const profile = await openWarmProfile(url);
  const reports = [];
  try {
    for (const lesson of lessons) {
      process.stdout.write(`[lessons] ${printable(lesson.name)} … `);
      const r = await runNotebook(null, url, lesson, { cellTimeoutMs: opts.cellTimeout * 1000,
        kernelTimeoutMs: opts.kernelTimeout * 1000, profile });
      reports.push(r);
      process.stdout.write(r.ok ? `ok (kernel idle ${r.kernelIdleSeconds.toFixed(1)} s, run-all ${r.runAllSeconds.toFixed(1)} s)\n`
        : `FAILED\n${formatFailure(r)}\n`);
    }
  } finally {
    await profile.close();
    server.close();
  }
  mkdirSync(dirname(opts.out), { recursive: true });
  const slim = reports.map(({ outputs, ...r }) => r);
  writeFileSync(opts.out, JSON.stringify({ schema: "rlf.lesson-run/1", lessons: slim }, null, 1) + "\n");
  console.log(`[lessons] report written to ${opts.out}`);
  return reports.every((r) => r.ok) ? 0 : 1;
}

if (isMain(import.meta.url)) process.exit(await runLessonsCli(process.argv.slice(2))); // the site built already
