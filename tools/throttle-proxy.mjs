// A slow link in front of the site's server, for the start-up bench (`--network`): every request
// of the page, its service worker and its Web Workers goes through it, which Chromium's per-page
// network emulation does not do (it does not reach workers). Each request waits `latency_ms`
// before it is forwarded; every response body then shares one link of `mbit` Mbit/s with the
// others, in 16 KB slices taken in turn from each response in flight (as TCP connections share
// a link, roughly), so a small file asked for during a large download is not stuck behind it.
//   node tools/throttle-proxy.mjs [NETWORK [UPSTREAM_URL [PORT]]]   (a person can try it too; --help)
import { createServer, request as httpRequest } from "node:http";
import { isMain, numberOption, parseCommandLine, parseOrUsage, UsageError } from "./args.mjs";

export const NETWORKS = {
  localhost: { mbit: Infinity, latency_ms: 0, what: "no throttle (the same proxy, passing through)" },
  "10mbit": { mbit: 10, latency_ms: 40, what: "10 Mbit/s shared link, 40 ms per request" },
  "3g": { mbit: 1.6, latency_ms: 150, what: "1.6 Mbit/s shared link, 150 ms per request" },
};

const SLICE = 16 * 1024;

// The link: responses in flight, each with its queued body pieces; a pump sends one slice at a
// time, round robin, and waits as long as that slice takes on the link.
function makeLink(net) {
  const link = { net, throttled: Number.isFinite(net.mbit), streams: [], next: 0, timer: null, turn: 0 };
  const bytesPerMs = net.mbit * 1e6 / 8 / 1000;
  const pump = () => {
    link.timer = null;
    for (;;) {
      for (const s of link.streams) if (s.ended && !s.queue.length) s.finish();
      link.streams = link.streams.filter((s) => !s.done);
      const ready = link.streams.filter((s) => s.queue.length);
      if (!ready.length) return;
      const s = ready[link.turn++ % ready.length];
      let piece = s.queue[0];
      if (piece.length > SLICE) {
        s.queue[0] = piece.subarray(SLICE);
        piece = piece.subarray(0, SLICE);
      } else s.queue.shift();
      s.write(piece);
      if (!link.throttled) continue;
      const now = performance.now();
      link.next = Math.max(link.next, now) + piece.length / bytesPerMs;
      if (link.next - now > 1) {
        link.timer = setTimeout(pump, link.next - now);
        return;
      }
    }
  };
  link.add = (stream) => {
    link.streams.push(stream);
    return {
      push: (chunk) => {
        stream.queue.push(chunk);
        if (!link.timer) pump();
      },
      end: () => {
        stream.ended = true;
        if (!link.timer) pump();
      },
    };
  };
  return link;
}

// Start the proxy for `upstream` (the site's server URL). Returns { server, url, log, setThrottle }:
// `log` has one row per request, { t, end, path, status, bytes } with t the arrival at the proxy
// and end the time its last byte left (epoch ms); bytes are the body as sent (gzip or not).
// setThrottle(false) lets everything through at full speed until setThrottle(true).
export function throttleProxy(upstream, network = "10mbit", { port = 0, host = "127.0.0.1" } = {}) {
  const net = typeof network === "string" ? NETWORKS[network] : network;
  if (!net) throw new Error(`unknown network ${network}: one of ${Object.keys(NETWORKS).join(", ")}`);
  const up = new URL(upstream);
  const fast = makeLink(NETWORKS.localhost);
  const slow = makeLink(net);
  let on = true;
  const log = [];
  const server = createServer((req, res) => {
    const t = Date.now();
    const forward = () => {
      const link = on ? slow : fast;
      const upReq = httpRequest({ host: up.hostname, port: up.port, method: req.method, path: req.url,
        headers: { ...req.headers, host: up.host } }, (upRes) => {
        res.writeHead(upRes.statusCode, upRes.headers);
        let bytes = 0;
        const stream = { queue: [], ended: false, done: false,
          write: (piece) => { bytes += piece.length; res.write(piece); },
          finish: () => {
            if (stream.done) return;
            stream.done = true;
            res.end();
            log.push({ t, end: Date.now(), path: (req.url || "").split("?")[0], status: upRes.statusCode, bytes });
          } };
        const feed = link.add(stream);
        upRes.on("data", feed.push);
        upRes.on("end", feed.end);
        upRes.on("error", () => res.destroy());
      });
      upReq.on("error", () => {
        if (!res.headersSent) res.writeHead(502, { "content-type": "text/plain" });
        res.end("proxy: the site's server did not answer");
      });
      req.pipe(upReq);
    };
    if (on && net.latency_ms) setTimeout(forward, net.latency_ms);
    else forward();
  });
  return new Promise((resolve) => {
    server.listen(port, host, () => {
      const url = `http://${host}:${server.address().port}/`;
      resolve({ server, url, log, network: net, setThrottle: (value) => { on = Boolean(value); } });
    });
  });
}

const USAGE = `usage: node tools/throttle-proxy.mjs [NETWORK [UPSTREAM_URL [PORT]]]
  NETWORK                ${Object.keys(NETWORKS).join(", ")} (default 10mbit)
  UPSTREAM_URL           the site's server (default http://127.0.0.1:8000/)
  PORT                   where the proxy listens (default 8010)
  --help                 this text`;

// NETWORK, UPSTREAM_URL and PORT from the command line; a bad one throws a UsageError.
export function parseProxyArgs(argv) {
  const { values, positionals } = parseCommandLine(argv, { positionals: true });
  const [network = "10mbit", upstream = "http://127.0.0.1:8000/", port = "8010", ...more] = positionals;
  if (more.length) throw new UsageError(`unexpected argument ${more[0]}`);
  if (!Object.hasOwn(NETWORKS, network)) throw new UsageError(`no network ${network}: one of ${Object.keys(NETWORKS).join(", ")}`);
  const p = numberOption({ port }, "port");
  return { help: values.help, network, upstream, port: p };
}

if (isMain(import.meta.url)) {
  const { opts, exit } = parseOrUsage(() => parseProxyArgs(process.argv.slice(2)), USAGE);
  if (exit !== undefined) process.exit(exit);
  const { url, network: net } = await throttleProxy(opts.upstream, opts.network, { port: opts.port });
  process.stdout.write(`[rlf] ${opts.upstream} through a ${net.what} at ${url}  (Ctrl+C to stop)\n`);
}
