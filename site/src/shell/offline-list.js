// What to keep in the browser's cache so every lesson opens and runs offline. Pure.
// The service worker (site/sw.js) caches every response it passes (network first), so what a
// lesson loaded once is there; this list adds what the first visit may not have loaded yet:
// every lesson notebook, the Pyodide runtime and every package in its lock, and the two pages.

export const CACHE_NAME = "rlf-offline-v1";
export const PRECACHE_SCHEMA = "rlf.precache/1";

const PYODIDE = "lite/static/pyodide/";
const PYODIDE_CORE = ["pyodide.js", "pyodide.asm.js", "pyodide.asm.wasm", "python_stdlib.zip", "pyodide-lock.json"];

// Asset URLs a built page references (./assets/… scripts, styles, module preloads).
export function assetsInHtml(html) {
  const out = new Set();
  for (const m of String(html).matchAll(/(?:src|href)="(\.\/assets\/[^"]+)"/g)) out.add(m[1]);
  return [...out];
}

// Module files a built script imports (static or dynamic), resolved against its own path,
// e.g. viz/rlf-viz.js -> "../assets/viz-x.js" -> assets/viz-x.js (only .js/.css in the site).
export function importsInJs(text, fromPath) {
  const out = new Set();
  const base = new URL(fromPath, "https://site.invalid/");
  for (const m of String(text).matchAll(/["'`](\.{1,2}\/[^"'`\s]+\.(?:js|css))["'`]/g)) {
    const u = new URL(m[1], base);
    if (u.origin === base.origin) out.add(u.pathname.slice(1));
  }
  return [...out];
}

// Entry scripts that are not referenced by a page (the notebook visualisers, loaded by
// outputs inside the lesson): precached with everything they import.
export const EXTRA_ENTRIES = ["viz/rlf-viz.js"];

// All paths relative to the site root (no leading "./").
export function precachePaths({ lessons = [], lock = null, assets = [], manifest = null }) {
  const paths = new Set(["", "index.html", "lesson.html", "lessons.json",
    "lite/notebooks/index.html", "lite/jupyter-lite.json", "lite/notebooks/jupyter-lite.json",
    "lite/api/contents/all.json", "lite/api/contents/lessons/all.json"]);
  for (const a of assets) paths.add(a.replace(/^\.\//, ""));
  for (const l of lessons) paths.add(`lite/files/${l.path}`);
  for (const f of PYODIDE_CORE) paths.add(PYODIDE + f);
  if (lock && lock.packages) {
    for (const p of Object.values(lock.packages)) if (p && p.file_name && !/^https?:/.test(p.file_name)) paths.add(PYODIDE + p.file_name);
  }
  // When the build writes precache.json ({"schema":"rlf.precache/1","files":[{"path"}]}),
  // it is the complete list (every file of the notebooks app included).
  if (manifest && manifest.schema === PRECACHE_SCHEMA && Array.isArray(manifest.files)) {
    for (const f of manifest.files) if (f && typeof f.path === "string") paths.add(f.path.replace(/^\.?\//, ""));
  }
  return [...paths];
}

// An identifier of the deployed version: changes whenever lessons.json or the lock changes.
export function deployVersion(lessonsText, lockText) {
  let h = 2166136261;
  for (const ch of `${lessonsText}\u0000${lockText}`) h = Math.imul(h ^ ch.codePointAt(0), 16777619) >>> 0;
  return h.toString(16);
}

// The download an offline copy costs: the deploy's files (precache.json), in bytes.
export function precacheBytes(manifest) {
  if (!manifest || manifest.schema !== PRECACHE_SCHEMA || !Array.isArray(manifest.files)) return null;
  return manifest.files.reduce((sum, f) => sum + (Number.isFinite(f && f.bytes) ? f.bytes : 0), 0);
}

export function formatMegabytes(bytes) {
  return bytes === null || bytes === undefined ? "" : `${Math.max(1, Math.round(bytes / 1e6))} MB`;
}

// Whether to start the offline copy by itself: "auto" (on an ordinary connection, unless the
// student said no), "ask" (data saver on, or a cellular connection: only when the student
// chooses) or "declined" (the student said not now / no). `choice` is what the student chose
// ("yes" | "no" | null); `connection` is navigator.connection (or undefined).
export function offlinePlan({ choice = null, connection = undefined } = {}) {
  if (choice === "yes") return "auto";
  if (choice === "no") return "declined";
  const c = connection || {};
  if (c.saveData === true || c.type === "cellular" || /(^|-)2g$/.test(String(c.effectiveType || ""))) return "ask";
  return "auto";
}
