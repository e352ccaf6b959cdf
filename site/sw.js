// The course's one service worker (scope: the site root, so the front page, the lesson pages
// and the JupyterLite pages inside them). It does two jobs:
//
// 1. What JupyterLite 0.6.4's own service-worker.js does, byte for byte in behaviour: answer the
//    Pyodide worker's synchronous DriveFS and stdin requests (POST …/api/drive, …/api/stdin/…)
//    by relaying them over BroadcastChannel("/sw-api.v1") to the page that owns the kernel,
//    and the heartbeat GET /api/service-worker-heartbeat.
// 2. Offline: every same-origin GET goes to the network first and its response is kept in the
//    cache "rlf-offline-v1"; when the network fails, the cached copy answers. Network first
//    keeps a redeploy coherent (a stale lock next to a new wheel would fail Pyodide's sha256
//    check); files whose names carry a content hash are answered from the cache first.
// The page (site/src/shell/offline.js) fills the cache with what a first visit did not load.
"use strict";

const CACHE = "rlf-offline-v1";
const broadcast = new BroadcastChannel("/sw-api.v1");
// Content-hashed names: Vite assets, JupyterLite build chunks, the kernel extension's chunks.
const IMMUTABLE = [/\/assets\/[^/]+-[A-Za-z0-9_-]{8,}\.(js|css)$/, /\/lite\/build\/\d+\.[0-9a-f]{7,}\.js$/,
  /\/lite\/extensions\/.+\/static\/[^/]+\.[0-9a-f]{16,}\.js$/];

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

async function fromNetworkOrCache(event, request, url) {
  const cache = await caches.open(CACHE);
  if (IMMUTABLE.some((re) => re.test(url.pathname))) {
    const hit = await cache.match(request);
    if (hit) return hit;
  }
  try {
    const response = await fetch(request);
    if (response.ok && response.type === "basic") event.waitUntil(cache.put(request, response.clone()));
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
