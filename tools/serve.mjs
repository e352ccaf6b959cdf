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

export function resolvePath(root, urlPath) {
  let p = decodeURIComponent(urlPath.split("?")[0].split("#")[0]);
  p = normalize(join(root, p));
  if (p !== root && !p.startsWith(root + sep)) return null; // no escaping the site root
  if (existsSync(p) && statSync(p).isDirectory()) p = join(p, "index.html");
  return existsSync(p) ? p : null;
}

export function serve({ root, port = 8000, host = "127.0.0.1", announce = false, quiet = true }) {
  if (!existsSync(join(root, "index.html"))) {
    throw new Error(`${root} has no index.html: build the site first (npm run build)`);
  }
  const server = createServer((req, res) => {
    const file = resolvePath(root, req.url || "/");
    if (!file) {
      res.writeHead(404, { "content-type": "text/plain" });
      res.end("not found");
      if (!quiet) console.log(`404 ${req.url}`);
      return;
    }
    const info = fileInfo(file);
    const headers = {
      "content-type": TYPES[extname(file)] || "application/octet-stream",
      "cache-control": "no-cache",
      etag: info.etag,
      vary: "Accept-Encoding",
    };
    const inm = req.headers["if-none-match"];
    for (const [k, v] of Object.entries(headers)) res.setHeader(k, v); // (visible to getHeader)
    if (inm && inm.split(/\s*,\s*/).some((t) => t.replace(/^W\//, "") === info.etag)) {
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
      createReadStream(file).pipe(res);
    };
    if (wantsGzip) info.gz.then(send);
    else send(null);
  });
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
      if (announce) {
        process.stdout.write(`\n[rlf] The course is served at http://${host}:${actual}/  (Ctrl+C to stop)\n\n`);
      }
      resolve({ server, port: actual, url: `http://${host}:${actual}/` });
    });
  });
}

if (import.meta.url === `file://${process.argv[1]}`) {
  const root = process.argv[2] || "dist";
  await serve({ root: normalize(join(process.cwd(), root)), port: Number(process.env.PORT || 8000), announce: true });
}
