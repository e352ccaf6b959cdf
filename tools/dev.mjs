// `npm run dev`: the course served from dist/ while lessons/, py/ and site/ are watched.
// Only what changed is rebuilt: an edited lesson is converted (and assigned, if graded) by a
// long-lived Python worker (tools/dev_worker.py) into the built site; a py/ change rebuilds the
// rlf wheel in the built Pyodide; a site/ change reruns Vite. Open pages reload themselves
// (server-sent events from /__dev/events); a bad lesson shows its file, cell and line in the
// page and in the terminal. /__dev/compare.html?id=LESSON shows the student build of a lesson
// beside the instructor build. No service worker in dev (it would answer from its cache).
// Rebuilt files go into an overlay (build/dev-overlay/) served in front of dist/: dist/ stays
// the student site of the last full build, so nothing of the instructor build can be deployed.
import { spawn } from "node:child_process";
import { cpSync, createReadStream, existsSync, mkdirSync, readFileSync, rmSync, statSync } from "node:fs";
import { basename, join, relative, resolve, sep } from "node:path";
import { isMain, parseCommandLine, parseOrUsage } from "./args.mjs";
import { jsonLinesChild } from "./json-lines.mjs";
import { watchTree } from "./watch.mjs";
import { venvPython } from "./venv.mjs";

const ROOT = resolve(import.meta.dirname, "..");
const log = (msg) => process.stdout.write(`[dev] ${msg}\n`);

// Which rebuild a changed path asks for (null: none). Pure; exported for the tests.
export function classify(rel) {
  const p = rel.split(sep).join("/");
  if (/(^|\/)(\.|#|~)|~$|\.swp$|\.tmp$|__pycache__|\.pyc$/.test(basename(p)) || p.includes("__pycache__/")) return null;
  if (/^lessons\/\d{2}[a-z]?-[a-z0-9-]+\.md$/.test(p)) return { kind: "lesson", id: basename(p, ".md"), path: p };
  if (/^py\/.+\.py$/.test(p)) return { kind: "wheel" };
  if (/^site\//.test(p)) return { kind: "site" };
  return null;
}

// The client every served page gets: reload on a change that concerns it, show build errors.
export const CLIENT_JS = `(() => {
  const id = new URLSearchParams(location.search).get("id");
  const box = document.createElement("div");
  box.id = "rlf-dev-error"; box.setAttribute("role", "alert"); box.hidden = true;
  box.style.cssText = "position:fixed;left:8px;right:8px;bottom:8px;z-index:99999;max-height:45vh;overflow:auto;" +
    "background:#FFF4E5;color:#3D2300;border:2px solid #D55E00;border-radius:6px;padding:8px 12px;" +
    "font:13px/1.4 ui-monospace,Menlo,Consolas,monospace;white-space:pre-wrap";
  const show = (e) => {
    box.textContent = "Build error in " + e.file + (e.cell != null ? ", cell " + e.cell : "") +
      (e.line ? ", line " + e.line : "") + "\\n" + e.error + "\\n(fix the file and save: this page reloads)";
    box.hidden = false; box.dataset.file = e.file; box.dataset.line = e.line ?? "";
  };
  addEventListener("DOMContentLoaded", () => document.body.append(box));
  if (navigator.serviceWorker) navigator.serviceWorker.getRegistrations().then((rs) => rs.forEach((r) => r.unregister()));
  if (id && location.pathname.endsWith("/lesson.html") && window.top === window) {
    const a = document.createElement("a");
    a.href = "/__dev/compare.html?id=" + encodeURIComponent(id);
    a.textContent = "Student | instructor side by side";
    a.id = "rlf-dev-compare";
    a.style.cssText = "position:fixed;right:8px;bottom:8px;z-index:9999;background:#0072B2;color:#fff;padding:4px 10px;border-radius:4px;font:13px system-ui";
    addEventListener("DOMContentLoaded", () => document.body.append(a));
  }
  const es = new EventSource("/__dev/events");
  es.addEventListener("message", (ev) => {
    const m = JSON.parse(ev.data);
    const mine = (e) => window.top === window && (!id || !e.id || e.id === id); // once per screen
    if (m.type === "error") { if (mine(m)) show(m); return; }
    if (m.type === "fixed") { box.hidden = true; return; }
    if (m.type === "hello") { (m.errors || []).filter(mine).forEach(show); return; }
    if (m.type === "reload" && (m.scope === "all" || (m.scope === "lesson" && (!id || m.id === id)))) location.reload();
  });
})();`;

export function comparePage(id) {
  const q = encodeURIComponent(id);
  const esc = String(id).replace(/[<>&"]/g, "");
  return `<!doctype html><html lang="en"><head><meta charset="utf-8"><meta name="viewport" content="width=device-width, initial-scale=1">
<link rel="icon" href="data:,"><title>${esc}: student and instructor builds</title>
<style>body{margin:0;font:14px system-ui;display:flex;flex-direction:column;height:100vh}header{padding:4px 10px;display:flex;gap:16px;align-items:center}
main{flex:1;display:flex;gap:4px;min-height:0}section{flex:1;display:flex;flex-direction:column;min-width:0}h2{font-size:14px;margin:2px 6px}iframe{flex:1;border:1px solid #999;width:100%}
@media (max-width:700px){main{flex-direction:column}}</style></head><body>
<header><strong>${esc}</strong><a href="/lesson.html?id=${q}">Student view only</a><span>Both reload when the lesson is saved.</span></header>
<main><section><h2>Student build (what the site ships)</h2><iframe title="Student build of ${esc}" data-testid="dev-student" src="/lesson.html?id=${q}"></iframe></section>
<section><h2>Instructor build (solutions, hidden tests)</h2><iframe title="Instructor build of ${esc}" data-testid="dev-instructor" src="/lite/notebooks/index.html?path=instructor/${q}.ipynb"></iframe></section></main>
<script src="/__dev/client.js"></script></body></html>`;
}

export function injectClient(html) {
  const tag = '<script src="/__dev/client.js"></script>';
  return html.includes("</body>") ? html.replace("</body>", `${tag}</body>`) : html + tag;
}

// The Python worker (tools/dev_worker.py): JSON lines both ways. A worker that died answers
// every request with its exit, as a failed rebuild.
function startWorker(python) {
  const worker = jsonLinesChild(python, [join(ROOT, "tools", "dev_worker.py")], { cwd: ROOT, name: "the dev worker",
    onOther: (line) => process.stderr.write(`[dev] the dev worker said: ${line}\n`) });
  return {
    ready: worker.ready,
    ask: (req) => worker.ask(req).catch((err) => ({ ok: false, error: err.message })),
    stop: worker.kill,
  };
}

// dist/ must be built (tools/cli.mjs dev builds it first). root: the sources to watch.
export async function dev({ root = ROOT, dist = join(ROOT, "dist"), overlay = join(ROOT, "build", "dev-overlay"), port = 8000, python, quiet = false } = {}) {
  const say = quiet ? () => {} : log;
  rmSync(overlay, { recursive: true, force: true }); // what the last full build made is current
  mkdirSync(overlay, { recursive: true });
  const { contentType, serve, resolvePath } = await import("./serve.mjs");
  const worker = startWorker(python ?? venvPython());
  await worker.ready; // jupytext and the grading pipeline imported once, before the first edit
  const clients = new Set();
  const errors = new Map(); // file -> error message
  const send = (m) => {
    for (const res of clients) res.write(`data: ${JSON.stringify(m)}\n\n`);
  };

  const { server, url, port: actual } = await serve({ root: dist, port });
  const [staticHandler] = server.listeners("request");
  server.removeAllListeners("request");
  server.on("request", (req, res) => {
    const path = (req.url || "/").split("?")[0];
    if (path === "/__dev/events") {
      res.writeHead(200, { "content-type": "text/event-stream", "cache-control": "no-cache", connection: "keep-alive" });
      res.write(`data: ${JSON.stringify({ type: "hello", errors: [...errors.values()] })}\n\n`);
      clients.add(res);
      req.on("close", () => clients.delete(res));
      return;
    }
    if (path === "/__dev/client.js") {
      res.writeHead(200, { "content-type": "text/javascript", "cache-control": "no-store" });
      return res.end(CLIENT_JS);
    }
    if (path === "/__dev/compare.html") {
      const id = new URL(req.url, "http://x").searchParams.get("id") || "";
      res.writeHead(200, { "content-type": "text/html; charset=utf-8", "cache-control": "no-store" });
      return res.end(comparePage(id));
    }
    if (path === "/sw.js") {
      res.writeHead(404, { "content-type": "text/plain" });
      return res.end("no service worker in dev mode");
    }
    const fresh = resolvePath(overlay, path);
    const file = fresh ?? resolvePath(dist, path);
    if (file && file.endsWith(".html") && !file.includes(`${sep}lite${sep}`)) {
      res.writeHead(200, { "content-type": "text/html; charset=utf-8", "cache-control": "no-store" });
      return res.end(injectClient(readFileSync(file, "utf8")));
    }
    if (fresh) {
      res.writeHead(200, { "content-type": contentType(fresh), "cache-control": "no-store",
        "content-length": statSync(fresh).size });
      return req.method === "HEAD" ? res.end() : createReadStream(fresh).pipe(res);
    }
    return staticHandler(req, res);
  });

  // ── rebuilds, one at a time, coalescing what piles up meanwhile ──
  const pending = new Map(); // key -> change
  let running = false;
  const report = (file, out, id) => {
    if (out.ok) {
      if (errors.delete(file)) send({ type: "fixed", file });
      return true;
    }
    const e = { type: "error", id, file: out.file ?? file, cell: out.cell ?? null, line: out.line ?? null, error: out.error };
    errors.set(file, e);
    process.stderr.write(`[dev] ERROR ${e.file}${e.cell != null ? `, cell ${e.cell}` : ""}${e.line ? `, line ${e.line}` : ""}: ${e.error}\n`);
    send(e);
    return false;
  };
  async function run(change) {
    const t0 = Date.now();
    if (change.kind === "lesson") {
      if (!existsSync(join(root, change.path))) return;
      const out = await worker.ask({ op: "lesson", path: join(root, change.path), dist, out: overlay });
      if (report(change.path, out, change.id)) {
        say(`lesson ${change.id} rebuilt in ${((Date.now() - t0) / 1000).toFixed(2)} s`);
        send({ type: "reload", scope: "lesson", id: change.id });
      }
    } else if (change.kind === "wheel") {
      say("py/ changed: rebuilding the rlf wheel");
      const out = await worker.ask({ op: "wheel", dist, out: overlay });
      if (report("py/", out)) {
        say(`wheel ${out.file} rebuilt in ${((Date.now() - t0) / 1000).toFixed(1)} s`);
        send({ type: "reload", scope: "all" });
      }
    } else if (change.kind === "site") {
      say("site/ changed: rebuilding the pages (vite)");
      const tmp = join(ROOT, "build", "dev-vite");
      rmSync(tmp, { recursive: true, force: true });
      const code = await new Promise((res) => {
        const p = spawn(join(ROOT, "node_modules", ".bin", "vite"), ["build", "--logLevel", "error"], {
          cwd: ROOT, env: { ...process.env, RLF_DIST_OUT: tmp }, stdio: ["ignore", "inherit", "pipe"],
        });
        let err = "";
        p.stderr.on("data", (d) => (err += d));
        p.on("exit", (c) => res(c ? err || `vite exited ${c}` : 0));
      });
      if (code !== 0) {
        const m = /([\w./-]+\.(?:js|css|html)):(\d+)/.exec(String(code));
        report("site/", { ok: false, error: String(code).slice(-2000), file: m?.[1] ?? "site/", line: m ? Number(m[2]) : null });
        return;
      }
      cpSync(tmp, overlay, { recursive: true });
      report("site/", { ok: true });
      say(`pages rebuilt in ${((Date.now() - t0) / 1000).toFixed(1)} s`);
      send({ type: "reload", scope: "all" });
    }
  }
  async function pump() {
    if (running) return;
    running = true;
    try {
      while (pending.size) {
        const [key, change] = pending.entries().next().value;
        pending.delete(key);
        try {
          await run(change);
        } catch (err) {
          report(change.path ?? change.kind, { ok: false, error: String(err?.stack || err) });
        }
      }
    } finally {
      running = false;
    }
  }
  const timers = new Map();
  const onChange = (rel) => {
    const change = classify(rel);
    if (!change) return;
    const key = change.kind === "lesson" ? `lesson:${change.id}` : change.kind;
    clearTimeout(timers.get(key));
    timers.set(key, setTimeout(() => {
      timers.delete(key);
      pending.set(key, change);
      pump();
    }, 80));
  };
  // fs.watch alone loses a lesson after one rename-style save (sed -i, most editors): tools/watch.mjs
  const watcher = watchTree(root, ["lessons", "py", "site"].filter((d) => existsSync(join(root, d))), onChange);

  say(`serving ${relative(ROOT, dist) || dist} at ${url}  (watching lessons/, py/, site/; Ctrl+C to stop)`);
  say(`side by side: ${url}__dev/compare.html?id=04c-q-learning`);
  return {
    url,
    port: actual,
    errors,
    idle: async () => {
      for (;;) {
        if (!running && !pending.size && !timers.size) return;
        await new Promise((r) => setTimeout(r, 30));
      }
    },
    close() {
      watcher.close();
      for (const res of clients) res.end();
      worker.stop();
      server.closeAllConnections?.();
      return new Promise((r) => server.close(() => r()));
    },
  };
}

const USAGE = `usage: node tools/dev.mjs   (serves dist/ at PORT, default 8000, rebuilding what changes;
       npm run dev builds dist/ first)
  --help                 this text`;

if (isMain(import.meta.url)) {
  const { exit } = parseOrUsage(() => parseCommandLine(process.argv.slice(2)).values, USAGE);
  if (exit !== undefined) process.exit(exit);
  await dev({ port: Number(process.env.PORT || 8000) }); // `npm run dev` builds dist/ first
}
