// The static server shares a grading batch with hostile student code, which can make the
// browser send anything: every malformed request gets a 4xx answer and the server keeps
// serving. Raw sockets, so that requests no HTTP client library would send are tried too.
import { connect } from "node:net";
import { rawRequest } from "./raw-request.js";
import { join } from "node:path";
import { afterAll, beforeAll, describe, expect, test } from "vitest";
import { ownPath, resolvePath, serve } from "../../tools/serve.mjs";

const ROOT = join(import.meta.dirname, "..", "..");
const SITE = join(ROOT, "tests", "fixtures", "site");

let server;
let port;
const refusedLog = [];
beforeAll(async () => {
  ({ server, port } = await serve({ root: SITE, port: 0, onRefused: (w) => refusedLog.push(w) }));
});
afterAll(() => server.close());

const raw = (bytes, opts) => rawRequest(port, bytes, opts);
const get = (target, extra = "") => raw(`GET ${target} HTTP/1.1\r\nHost: 127.0.0.1:${port}\r\n${extra}\r\n`);
const alive = async () => expect(await get("/index.html")).toBe(200);

describe("static server under hostile requests", () => {
  test("bad % escapes, NUL bytes, traversal spellings: 4xx, never a file outside the root", async () => {
    const targets = ["/%", "/%%", "/%zz", "/%E0%A4%A", "/%C0%AF", "/%ff%fe", "/a%00b", "/%00", "/..%2f..%2fpackage.json",
      "/%2e%2e/%2e%2e/package.json", "/..%5c..%5cpackage.json", "/....//....//package.json", "/..\\..\\package.json",
      "/%252e%252e/package.json", "//etc/passwd", "/./../../../../etc/passwd", "/index.html/..%2f..%2f..%2fpackage.json",
      "/index.html%00.js", `/${"a".repeat(5000)}`, `/${"a/".repeat(3000)}`, `/${"%41".repeat(2000)}`, `/${"x".repeat(300)}`];
    for (const t of targets) {
      const status = await get(t);
      expect(status, t).toBeGreaterThanOrEqual(400);
      expect(status, t).toBeLessThan(500);
    }
    await alive();
  });

  test("other methods, request targets, proxy requests for other origins, CONNECT and upgrades: refused", async () => {
    expect(await raw(`POST /index.html HTTP/1.1\r\nHost: x\r\nContent-Length: 3\r\n\r\nabc`)).toBe(405);
    expect(await raw(`DELETE /index.html HTTP/1.1\r\nHost: x\r\n\r\n`)).toBe(405);
    expect(await raw(`OPTIONS * HTTP/1.1\r\nHost: x\r\n\r\n`)).toBe(403);
    expect(await get("http://127.0.0.1:1/index.html")).toBe(403); // another port
    expect(await get(`http://localhost:${port}/index.html`)).toBe(403); // another origin spelling
    expect(await get("http://example.com/")).toBe(403);
    expect(await get(`http://127.0.0.1:${port}/index.html`)).toBe(200); // this origin, in proxy form
    expect(await raw(`CONNECT 127.0.0.1:22 HTTP/1.1\r\nHost: 127.0.0.1:22\r\n\r\n`)).toBe(403);
    expect(await get("/index.html", "Upgrade: websocket\r\nConnection: Upgrade\r\nSec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n")).toBe(403);
    expect(refusedLog.some((w) => w.startsWith("CONNECT 127.0.0.1:22"))).toBe(true);
    await alive();
  });

  test("bad headers and broken request lines: 400, and the server goes on", async () => {
    const bad = [
      "GARBAGE\r\n\r\n",
      "GET /index.html HTTP/9.9\r\n\r\n",
      "GET /index.html HTTP/1.1\r\nHost: a\r\nBad Header\r\n\r\n",
      "GET /index.html HTTP/1.1\r\nHost: a\r\nX: a\u0000b\r\n\r\n",
      `GET /index.html HTTP/1.1\r\nHost: a\r\nX: ${"y".repeat(20000)}\r\n\r\n`,
      "GET /index.html HTTP/1.1\r\nContent-Length: 5\r\nContent-Length: 7\r\n\r\n",
      "GET /index.html HTTP/1.1\r\nTransfer-Encoding: chunked\r\nContent-Length: 3\r\n\r\nzz\r\n",
      "GET /index.html HTTP/1.1\r\nTransfer-Encoding: chunked\r\n\r\nnothex\r\n\r\n",
      "\u00ff\u00fe\u0000\u0001\r\n\r\n",
    ];
    for (const b of bad) {
      const status = await raw(b);
      expect(status === 0 || (status >= 400 && status < 500), JSON.stringify(b.slice(0, 60))).toBe(true);
    }
    // odd but harmless headers are served
    expect(await get("/index.html", "If-None-Match: ,,,W/\r\nAccept-Encoding: \u00ff\r\n")).toBe(200);
    // a client that goes away mid-request, many at once
    await Promise.all(Array.from({ length: 50 }, () => new Promise((r) => {
      const s = connect(port, "127.0.0.1", () => { s.write("GET /index.ht"); s.destroy(); r(); });
      s.on("error", r);
    })));
    await alive();
  });

  test("random request lines from a seeded generator never stop the server", async () => {
    let seed = 12345;
    const rand = () => ((seed = (seed * 1103515245 + 12345) % 2 ** 31) / 2 ** 31);
    const alphabet = "/%.\\?#:@ azAZ09-_~!$&'()*+,;=\u0000\u00ff\u0100\ud800";
    for (let i = 0; i < 200; i++) {
      const len = Math.floor(rand() * 60);
      let t = "/";
      for (let k = 0; k < len; k++) t += alphabet[Math.floor(rand() * alphabet.length)];
      const status = await raw(Buffer.from(`GET ${t} HTTP/1.1\r\nHost: a\r\n\r\n`, "utf8"));
      expect(status === 0 || status === 200 || (status >= 400 && status < 500), `${JSON.stringify(t)} -> ${status}`).toBe(true);
    }
    await alive();
  });

  test("resolvePath and ownPath never throw", () => {
    for (const p of ["/%", "/%E0%A4%A", "/a\u0000", "/" + "a".repeat(100000)]) expect(resolvePath(SITE, p)).toBe(null);
    expect(ownPath("http://127.0.0.1:9/x", "http://127.0.0.1:9")).toBe("/x");
    expect(ownPath("http://127.0.0.1:90/x", "http://127.0.0.1:9")).toBe(null);
    expect(ownPath("ws://127.0.0.1:9/x", "http://127.0.0.1:9")).toBe(null);
    expect(ownPath("http://[::1", "http://127.0.0.1:9")).toBe(null);
  });
});
