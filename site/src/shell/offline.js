// Register the course's service worker (site/sw.js) and keep the course available offline.
// Thin browser glue; the list of files is computed in offline-list.js.
import { CACHE_NAME, EXTRA_ENTRIES, assetsInHtml, deployVersion, importsInJs, offlinePlan, precacheBytes, precachePaths } from "./offline-list.js";
import { readJson, writeJson } from "./storage.js";

const OFFLINE_KEY = "rlf.offline/1";
const CHOICE_KEY = "rlf.offline-choice/1";

// The student's choice about the offline copy ("yes" | "no" | null) and what it means now.
export function offlineChoice() {
  return readJson(CHOICE_KEY, null);
}

export function setOfflineChoice(choice) {
  writeJson(CHOICE_KEY, choice);
}

export function currentOfflinePlan() {
  return offlinePlan({ choice: offlineChoice(), connection: navigator.connection });
}

// How many bytes the offline copy downloads (null when the build wrote no precache.json).
export async function offlineBytes() {
  try {
    const res = await fetch("./precache.json");
    return res.ok ? precacheBytes(await res.json()) : null;
  } catch {
    return null;
  }
}
const SHA_TAG = "x-rlf-sha256";

// JupyterLite (0.6.4) unregisters *every* service worker of the origin when the one that
// controls its page has no "<scriptURL>-version" entry in localStorage equal to its
// appVersion. Our worker controls its pages, so we write that entry before it loads.
async function markForJupyterLite(scriptUrl) {
  let version = "0.6.4";
  try {
    const res = await fetch("./lite/jupyter-lite.json");
    version = (await res.json())["jupyter-config-data"].appVersion || version;
  } catch {
    // offline and not cached yet: keep the known version
  }
  localStorage.setItem(`${scriptUrl}-version`, version);
}

// Resolves once the service worker controls this page (or null when there is none: then the
// lesson still works online, JupyterLite registers its own worker for lite/).
export async function registerServiceWorker() {
  if (!("serviceWorker" in navigator)) return null;
  // "sw.js" with no leading dot-slash: the offline list scans built chunks for relative .js imports; read
  // from dist/assets/ that literal became assets/sw.js, a 404 on every front-page visit.
  const scriptUrl = new URL("sw.js", location.href).href;
  await markForJupyterLite(scriptUrl);
  try {
    // JupyterLite's own worker (scope lite/) would take the lite pages from ours.
    for (const reg of await navigator.serviceWorker.getRegistrations()) {
      if (reg.scope.endsWith("/lite/")) await reg.unregister();
    }
    const reg = await navigator.serviceWorker.register(scriptUrl, { scope: "./" });
    if (!navigator.serviceWorker.controller) {
      await new Promise((resolve) => {
        const done = () => resolve();
        navigator.serviceWorker.addEventListener("controllerchange", done, { once: true });
        setTimeout(done, 5000);
      });
    }
    return reg;
  } catch (err) {
    console.warn("rlf: service worker registration failed", err);
    return null;
  }
}

// The copy as the service worker keeps it (site/sw.js): tagged x-rlf-sha256 when its bytes
// are the manifest's version, so repeat visits take it from the cache without asking.
async function withTag(response, want) {
  if (want && response.headers.get(SHA_TAG) === want) return response; // the worker's own tagged copy
  const body = await response.arrayBuffer();
  const hex = want && self.crypto && crypto.subtle
    ? [...new Uint8Array(await crypto.subtle.digest("SHA-256", body))].map((b) => b.toString(16).padStart(2, "0")).join("") : null;
  // as site/sw.js keeps it: the wire's encoding and length do not describe the decoded body
  const headers = new Headers(response.headers);
  for (const name of ["content-encoding", "content-length", "transfer-encoding", SHA_TAG]) headers.delete(name);
  if (hex && hex === want) headers.set(SHA_TAG, hex);
  return new Response(body, { status: response.status, statusText: response.statusText, headers });
}

export function offlineStatus() {
  return readJson(OFFLINE_KEY, null);
}

async function text(url) {
  const res = await fetch(url, { cache: "no-cache" });
  if (!res.ok) throw new Error(`${url}: HTTP ${res.status}`);
  return res.text();
}

// Put every file a lesson needs into the cache; `onProgress(done, total)`. Skips the work
// when this deployed version was cached completely already.
// `cancelled()` is asked before each file: true ends the copy early (what was kept stays).
export async function makeAvailableOffline({ onProgress = () => {}, force = false, cancelled = () => false } = {}) {
  if (!("caches" in self)) return { ok: false, reason: "no Cache API" };
  const lessonsText = await text("./lessons.json");
  const lockText = await text("./lite/static/pyodide/pyodide-lock.json");
  const version = deployVersion(lessonsText, lockText);
  const status = offlineStatus();
  if (!force && status && status.version === version && status.complete) return { ok: true, version, cached: true };
  const lessons = JSON.parse(lessonsText).lessons || [];
  let manifest = null;
  try {
    const res = await fetch("./precache.json");
    if (res.ok) manifest = await res.json();
  } catch {
    // the build does not write one yet
  }
  const assets = new Set();
  for (const page of ["./index.html", "./lesson.html"]) {
    try {
      for (const a of assetsInHtml(await text(page))) assets.add(a);
    } catch {
      // a page that is not there (yet) is not needed offline
    }
  }
  // scripts and what they import, transitively (a few levels: Vite's chunks are shallow)
  let frontier = [...[...assets].map((a) => a.replace(/^\.\//, "")).filter((a) => a.endsWith(".js")), ...EXTRA_ENTRIES];
  const seen = new Set(frontier);
  for (let depth = 0; depth < 4 && frontier.length; depth++) {
    const next = [];
    for (const path of frontier) {
      let js = "";
      try {
        js = await text(`./${path}`);
      } catch {
        continue; // not built (yet): not needed
      }
      assets.add(path);
      for (const dep of importsInJs(js, path)) if (!seen.has(dep)) { seen.add(dep); next.push(dep); }
    }
    frontier = next;
  }
  const paths = precachePaths({ lessons, lock: JSON.parse(lockText), assets: [...assets], manifest });
  const shaOf = new Map(((manifest && manifest.files) || []).map((f) => [f.path, f.sha256]));
  const cache = await caches.open(CACHE_NAME);
  let done = 0;
  const failed = [];
  const queue = [...paths];
  const worker = async () => {
    while (queue.length && !cancelled()) {
      const p = queue.shift();
      const url = new URL(`./${p}`, location.href).href;
      try {
        const res = await fetch(url, { cache: "no-cache" });
        if (res.ok) await cache.put(url, await withTag(res, shaOf.get(p)));
        else if (res.status !== 404) failed.push(p);
      } catch {
        failed.push(p);
      }
      onProgress(++done, paths.length);
    }
  };
  await Promise.all([worker(), worker(), worker()]);
  if (cancelled()) return { ok: false, cancelled: true, version, files: paths.length, done };
  const result = { version, complete: failed.length === 0, files: paths.length, failed, at: new Date().toISOString() };
  writeJson(OFFLINE_KEY, result);
  return { ok: result.complete, ...result };
}
