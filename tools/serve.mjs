// A small static file server for dist/ (what any static host does). No COOP/COEP headers:
// cross-origin isolation switches the Pyodide kernel to a worker path that breaks execution.
// Like GitHub Pages, Netlify or nginx it sends validators (ETag: a repeat visit revalidates
// and gets 304, no body) and gzips text and wasm for clients that accept it (wheels and zips
// are compressed already), so the bytes it sends are what a real host sends.
import { createHash } from "node:crypto";
import { createReadStream, existsSync, readFileSync, readdirSync, statSync } from "node:fs";
import { createServer } from "node:http";
import { extname, join, normalize, sep } from "node:path";
import { gzip } from "node:zlib";
import { isMain, parseCommandLine, parseOrUsage, UsageError } from "./args.mjs";

const COMPRESSIBLE = new Set([".html", ".js", ".mjs", ".css", ".json", ".ipynb", ".wasm", ".svg", ".map", ".txt",
  ".md", ".webmanifest"]);
const MIN_GZIP = 1024;

// Per file version (path, size, mtime): its ETag and, once made, its gzip body.
const memo = new Map();
function fileInfo(file) {
  const st = statSync(file);
  const key = `${file}\0${st.size}\0${st.mtimeMs}`;
  let info = memo.get(key);
  if (!info) {
    const data = readFileSync(file);
    info = { size: st.size, etag: `"${createHash("sha1").update(data).digest("base64url")}"`, gz: null };
    if (COMPRESSIBLE.has(extname(file)) && st.size >= MIN_GZIP) {
      info.gz = new Promise((resolve) => gzip(data, { level: 6 }, (err, out) => resolve(err ? null : out)));
    }
    memo.set(key, info);
  }
  return info;
}

// Make every ETag and gzip body up front (a benchmark calls this so that no visit pays for it).
export async function precompress(root) {
  const walk = (d) => readdirSync(d, { withFileTypes: true }).flatMap((e) =>
    e.isDirectory() ? walk(join(d, e.name)) : [join(d, e.name)]);
  await Promise.all(walk(root).map((f) => fileInfo(f).gz));
}

// The Content-Type a file is sent with, by its extension (also tools/dev.mjs's overlay).
const TYPES = {
  ".html": "text/html; charset=utf-8",
  ".js": "text/javascript; charset=utf-8",
  ".mjs": "text/javascript; charset=utf-8",
  ".css": "text/css; charset=utf-8",
  ".json": "application/json; charset=utf-8",
  ".ipynb": "application/json; charset=utf-8",
  ".wasm": "application/wasm",
  ".whl": "application/octet-stream",
  ".zip": "application/zip",
  ".svg": "image/svg+xml",
  ".png": "image/png",
  ".ico": "image/x-icon",
  ".woff": "font/woff",
  ".woff2": "font/woff2",
  ".ttf": "font/ttf",
  ".map": "application/json",
  ".txt": "text/plain; charset=utf-8",
  ".md": "text/markdown; charset=utf-8",
  ".webmanifest": "application/manifest+json",
};
export const contentType = (file) => TYPES[extname(file)] || "application/octet-stream";

// Why a request line cannot be served, as [status, reason], or null when it can.
const MAX_URL = 4096;
export function badRequest(req) {
  if (req.method !== "GET" && req.method !== "HEAD") return [405, "only GET and HEAD"];
  const url = req.url || "";
  if (url.length > MAX_URL) return [414, "URL too long"];
  if (!url.startsWith("/")) return [400, "bad request target"];
  return null;
}

// A request in absolute form (`GET http://host:port/path`, as a browser sends to its proxy) is
// served only when it names this server's own origin; anything else is refused (403). The
// grader makes this server the browser's proxy for every URL, loopback included, so a request
// for another origin, port or scheme from student code ends here.
export function ownPath(url, origin) {
  if (url.startsWith("/")) return url;
  let u;
  try {
    u = new URL(url);
  } catch {
    return null;
  }
  return origin && u.origin === origin ? u.pathname + u.search : null;
}

// Whether an If-None-Match header names `etag` (weak or strong). Split on commas, then trimmed:
// the regex /\s*,\s*/ backtracked quadratically on a header of spaces (16 kB of them, the most a
// request may carry, held the server 1.6 s per request). Linear.
export function etagMatches(header, etag) {
  if (typeof header !== "string") return false;
  return header.split(",").some((t) => {
    const tag = t.trim();
    return (tag.startsWith("W/") ? tag.slice(2) : tag) === etag;
  });
}

// The file for a URL path, or null (not found, outside the root, or not a valid path: a bad %
// escape, a NUL byte). Never throws: the server answers every request, whatever it is.
export function resolvePath(root, urlPath) {
  let p;
  try {
    p = decodeURIComponent(String(urlPath).split("?")[0].split("#")[0]);
  } catch {
    return null; // URIError: a malformed % escape
  }
  if (p.includes("\0") || p.includes("\\")) return null; // NUL, or a Windows separator spelling of ..
  p = normalize(join(root, p));
  if (p !== root && !p.startsWith(root + sep)) return null; // no escaping the site root
  try {
    if (existsSync(p) && statSync(p).isDirectory()) p = join(p, "index.html");
    return existsSync(p) && statSync(p).isFile() ? p : null;
  } catch {
    return null; // ENAMETOOLONG and friends
  }
}

export function serve({ root, port = 8000, host = "127.0.0.1", announce = false, quiet = true, onRefused = null }) {
  let origin = null; // known once listening
  const refused = (what) => {
    if (onRefused) onRefused(what);
    if (!quiet) console.log(`403 ${what}`);
  };
  if (!existsSync(join(root, "index.html"))) {
    throw new Error(`${root} has no index.html: build the site first (npm run build)`);
  }
  const fail = (res, status, why) => {
    if (res.headersSent) return res.destroy();
    res.writeHead(status, { "content-type": "text/plain; charset=utf-8", connection: "close" });
    res.end(why);
  };
  const handle = (req, res) => {
    const path = ownPath(req.url || "", origin);
    if (path === null) {
      refused(`${req.method} ${String(req.url).slice(0, 200)}`);
      return fail(res, 403, "only this site is served");
    }
    req.url = path;
    const bad = badRequest(req);
    if (bad) return fail(res, ...bad);
    const file = resolvePath(root, req.url);
    if (!file) {
      if (!quiet) console.log(`404 ${req.url}`);
      return fail(res, 404, "not found");
    }
    const info = fileInfo(file);
    const headers = {
      "content-type": contentType(file),
      "cache-control": "no-cache",
      etag: info.etag,
      vary: "Accept-Encoding",
    };
    const inm = req.headers["if-none-match"];
    for (const [k, v] of Object.entries(headers)) res.setHeader(k, v); // (visible to getHeader)
    if (etagMatches(inm, info.etag)) {
      res.writeHead(304);
      return res.end();
    }
    const wantsGzip = info.gz && /\bgzip\b/.test(req.headers["accept-encoding"] || "");
    const send = (gz) => {
      if (gz) {
        res.setHeader("content-encoding", "gzip");
        res.setHeader("content-length", gz.length);
        res.writeHead(200);
        return req.method === "HEAD" ? res.end() : res.end(gz);
      }
      res.setHeader("content-length", info.size);
      res.writeHead(200);
      if (req.method === "HEAD") return res.end();
      createReadStream(file).on("error", () => res.destroy()).pipe(res);
    };
    if (wantsGzip) info.gz.then(send).catch(() => fail(res, 500, "cannot read"));
    else send(null);
  };
  // Whatever a client sends, the server answers it (4xx) and goes on: a grading batch shares
  // this server with student code, which can send anything a browser lets it send.
  const server = createServer((req, res) => {
    try {
      handle(req, res);
    } catch (err) {
      if (!quiet) console.log(`500 ${req.url}: ${err.message}`);
      fail(res, 500, "server error");
    }
  });
  server.on("clientError", (err, socket) => {
    if (socket.writable && !socket.writableEnded) socket.end("HTTP/1.1 400 Bad Request\r\nconnection: close\r\n\r\n");
    else socket.destroy();
  });
  // A proxy tunnel (CONNECT) or an upgrade (WebSocket) is never granted.
  const refuse = (req, socket) => {
    refused(`${req.method} ${String(req.url).slice(0, 200)}`);
    socket.on("error", () => {});
    socket.end("HTTP/1.1 403 Forbidden\r\nconnection: close\r\n\r\n");
  };
  server.on("connect", refuse);
  server.on("upgrade", refuse);
  return new Promise((resolve, reject) => {
    server.once("error", (err) => {
      if (err.code === "EADDRINUSE") {
        const msg =
          `port ${port} on ${host} is already in use (is another \`npm start\` running?). ` +
          `Choose another port with the PORT variable, e.g. PORT=8001 npm start`;
        if (announce) {
          process.stderr.write(`\n[rlf] ERROR: ${msg}\n\n`);
          process.exit(1);
        }
        reject(new Error(msg));
      } else reject(err);
    });
    server.listen(port, host, () => {
      const actual = server.address().port;
      origin = `http://${host}:${actual}`;
      server.on("error", (err) => process.stderr.write(`[serve] ${err.message}\n`)); // keep serving
      if (announce) {
        process.stdout.write(`\n[rlf] The course is served at http://${host}:${actual}/  (Ctrl+C to stop)\n\n`);
      }
      resolve({ server, port: actual, url: `http://${host}:${actual}/` });
    });
  });
}

const USAGE = `usage: node tools/serve.mjs [ROOT]   (the folder to serve, default dist; PORT, default 8000)
  --help                 this text`;

if (isMain(import.meta.url)) {
  const { opts, exit } = parseOrUsage(() => {
    const { values, positionals } = parseCommandLine(process.argv.slice(2), { positionals: true });
    if (positionals.length > 1) throw new UsageError(`unexpected argument ${positionals[1]}`);
    return { help: values.help, root: positionals[0] || "dist" };
  }, USAGE);
  if (exit !== undefined) process.exit(exit);
  await serve({ root: normalize(join(process.cwd(), opts.root)), port: Number(process.env.PORT || 8000), announce: true });
}
