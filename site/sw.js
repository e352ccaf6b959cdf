// The course's one service worker (scope: the site root, so the front page, the lesson pages
// and the JupyterLite pages inside them). It does two jobs:
//
// 1. What JupyterLite 0.6.4's own service-worker.js does, byte for byte in behaviour: answer the
//    Pyodide worker's synchronous DriveFS and stdin requests (POST …/api/drive, …/api/stdin/…)
//    by relaying them over BroadcastChannel("/sw-api.v1") to the page that owns the kernel,
//    and the heartbeat GET /api/service-worker-heartbeat.
// 2. Offline and fast repeat visits, kept coherent with redeploys by the build's manifest
//    (precache.json: every file of the deploy with its sha256):
//    - each navigation re-reads the manifest (network first, the cached copy offline);
//    - a file the manifest lists is answered from the cache "rlf-offline-v1" when the cached
//      copy carries that sha256 (header x-rlf-sha256, set only after hashing the bytes), so a
//      repeat visit asks the network for nothing but the pages and the manifest;
//    - anything else, or a copy of another version, goes to the network first and is kept;
//      when the network fails, the cached copy answers;
//    - files whose names carry a content hash are answered from the cache first.
//    A redeploy therefore never mixes versions (a stale lock next to a new wheel would fail
//    Pyodide's sha256 check): a changed file has a new sha256 in the new manifest.
// The page (site/src/shell/offline.js) fills the cache with what a first visit did not load.
"use strict";

const CACHE = "rlf-offline-v1";
const TAG = "x-rlf-sha256"; // the sha256 of a cached body, as hashed when it was kept
const broadcast = new BroadcastChannel("/sw-api.v1");
// Content-hashed names: Vite assets, JupyterLite build chunks. (Not the kernel extension's
// chunks: the build edits two of them under their names, tools/kernel_prewarm.py; the
// manifest's sha256 covers them.)
const IMMUTABLE = [/\/assets\/[^/]+-[A-Za-z0-9_-]{8,}\.(js|css)$/, /\/lite\/build\/\d+\.[0-9a-f]{7,}\.js$/];

self.addEventListener("install", (event) => {
  self.skipWaiting();
  event.waitUntil(caches.open(CACHE));
});

self.addEventListener("activate", (event) => {
  event.waitUntil(self.clients.claim());
});

self.addEventListener("message", (event) => {
  if (event.data && event.data.type === "rlf-sw-version") event.source?.postMessage({ type: "rlf-sw-version", version: 1 });
});

self.addEventListener("fetch", (event) => {
  const { request } = event;
  const url = new URL(request.url);
  if (url.origin !== location.origin) return;
  if (url.pathname.endsWith("/api/service-worker-heartbeat")) {
    event.respondWith(new Response("ok"));
    return;
  }
  if (url.pathname.includes("/api/drive") || url.pathname.includes("/api/stdin/")) {
    event.respondWith(broadcastOne(request, url));
    return;
  }
  if (request.method !== "GET" || request.headers.has("range")) return;
  event.respondWith(fromNetworkOrCache(event, request, url));
});

// JupyterLite's relay: the worker's synchronous XHR waits until the page answers.
async function broadcastOne(request, url) {
  const message = await request.json();
  const answer = new Promise((resolve) => {
    const listener = (event) => {
      const data = event.data;
      if (data.browsingContextId !== message.browsingContextId) return;
      broadcast.removeEventListener("message", listener);
      resolve(new Response(JSON.stringify(data.response)));
    };
    broadcast.addEventListener("message", listener);
  });
  message.pathname = url.pathname;
  broadcast.postMessage(message);
  return answer;
}

// The deployed version's files: path (relative to the scope) -> sha256. Re-read at every
// navigation; requests made while it loads wait for it.
let manifestLoad = null;
let manifest = null;

function refreshManifest(cache) {
  manifestLoad = (async () => {
    const url = new URL("precache.json", self.registration.scope).href;
    let res = null;
    try {
      res = await fetch(url, { cache: "no-cache" });
      if (res.ok) await keep(cache, url, res.clone(), null);
      else res = null;
    } catch {
      res = null;
    }
    res = res || (await cache.match(url));
    if (res) {
      try {
        manifest = new Map((await res.json()).files.map((f) => [f.path, f.sha256]));
      } catch {
        // a malformed manifest: keep the last good one (or none: network first for all)
      }
    }
    return manifest;
  })();
  return manifestLoad;
}

async function sha256Hex(buffer) {
  const digest = new Uint8Array(await crypto.subtle.digest("SHA-256", buffer));
  return Array.from(digest, (b) => b.toString(16).padStart(2, "0")).join("");
}

// The headers of a decoded body: the network's Content-Encoding and Content-Length describe
// the gzip bytes on the wire, not this body (a copy that kept them made Chrome abort loading
// scripts from the cache: the body is longer than the length it claims).
function bodyHeaders(original) {
  const headers = new Headers(original);
  for (const name of ["content-encoding", "content-length", "transfer-encoding", TAG]) headers.delete(name);
  return headers;
}

// What is arriving, for the lesson page's loading line (site/src/shell/lesson-loading.js): per
// file, its bytes so far (every quarter second and at the end), or { cached: true } when the cache
// answered it. Only a count: the page never sees the bodies this way.
const loading = new BroadcastChannel("rlf-load/1");
const LOAD_EVERY_MS = 250;

async function readCounting(response, url) {
  if (!response.body) return response.arrayBuffer();
  const reader = response.body.getReader();
  const chunks = [];
  let bytes = 0;
  let said = 0;
  for (;;) {
    const { done, value } = await reader.read();
    if (done) break;
    chunks.push(value);
    bytes += value.length;
    if (Date.now() - said > LOAD_EVERY_MS) {
      said = Date.now();
      loading.postMessage({ url, bytes, done: false });
    }
  }
  loading.postMessage({ url, bytes, done: true });
  const body = new Uint8Array(bytes);
  let at = 0;
  for (const c of chunks) {
    body.set(c, at);
    at += c.length;
  }
  return body.buffer;
}

// Keep a copy of a network response, tagged with its sha256 when that is the manifest's. Every
// copy gets the headers of its decoded body, also one the manifest does not list: served later
// (cache first for hashed names, or offline) with the wire's length, it would be cut off.
async function keep(cache, request, response, want) {
  const body = await readCounting(response, typeof request === "string" ? request : request.url);
  const headers = bodyHeaders(response.headers);
  if (want && (await sha256Hex(body)) === want) headers.set(TAG, want);
  return cache.put(request, new Response(body, { status: response.status, statusText: response.statusText, headers }));
}

async function fromNetworkOrCache(event, request, url) {
  const cache = await caches.open(CACHE);
  if (IMMUTABLE.some((re) => re.test(url.pathname))) {
    const hit = await cache.match(request);
    if (hit) return hit;
  }
  let want = null;
  if (request.mode === "navigate") {
    refreshManifest(cache);
  } else {
    const files = await (manifestLoad || refreshManifest(cache));
    const scope = new URL(self.registration.scope).pathname;
    want = files && url.pathname.startsWith(scope) ? files.get(decodeURIComponent(url.pathname.slice(scope.length))) : null;
    if (want) {
      const hit = await cache.match(request);
      if (hit && hit.headers.get(TAG) === want) {
        loading.postMessage({ url: request.url, bytes: null, done: true, cached: true });
        return hit;
      }
    }
  }
  try {
    const response = await fetch(request);
    if (response.ok && response.type === "basic") event.waitUntil(keep(cache, request, response.clone(), want));
    return response;
  } catch (err) {
    const hit = (await cache.match(request)) || (request.mode === "navigate" ? await cache.match(request, { ignoreSearch: true }) : null);
    if (hit) return hit;
    if (request.mode === "navigate") {
      return new Response(`<!doctype html><meta charset="utf-8"><title>Offline</title><p>You are offline and this page was not saved for offline use yet. Open it once while online.</p>`,
        { status: 503, headers: { "content-type": "text/html; charset=utf-8" } });
    }
    throw err;
  }
}
