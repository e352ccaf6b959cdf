// The playgrounds' RPC between a page and its Pyodide worker (py-worker.js): message framing
// and the page-side client. Pure (no DOM); the worker is anything with postMessage and
// a message listener, so tests drive it with a fake.
//
//   page -> worker  {rpc, type: "call", id, fn, args}        args: JSON text of an object
//   worker -> page  {rpc, type: "ready", ms, versions}       Python + rlf loaded
//                   {rpc, type: "result", id, ok: true, json, ms}
//                   {rpc, type: "result", id, ok: false, error: {name, message}, ms}
//                   {rpc, type: "fatal", error: {name, message}} the worker could not start
// Results travel as JSON text made by Python (json.dumps), parsed once on the page.
export const RPC = "rlf.playground-rpc/1";
const FN_NAME = /^[a-z][a-z0-9_]{0,63}$/;

export class RpcError extends Error {
  constructor(message, { name = "RpcError", fn = null } = {}) {
    super(message);
    this.name = name;
    this.fn = fn;
  }
}

export function callMessage(id, fn, args = {}) {
  if (!Number.isInteger(id) || id < 0) throw new RpcError(`bad call id ${id}`);
  if (typeof fn !== "string" || !FN_NAME.test(fn)) throw new RpcError(`bad function name ${JSON.stringify(fn)}`);
  if (args === null || typeof args !== "object" || Array.isArray(args)) throw new RpcError("args must be a plain object", { fn });
  return { rpc: RPC, type: "call", id, fn, args: JSON.stringify(args) };
}

export function resultMessage(id, json, ms) {
  return { rpc: RPC, type: "result", id, ok: true, json: String(json), ms };
}

export function errorMessage(id, err, ms) {
  return { rpc: RPC, type: "result", id, ok: false, error: errorInfo(err), ms };
}

export function readyMessage(ms, versions = {}) {
  return { rpc: RPC, type: "ready", ms, versions };
}

export function fatalMessage(err) {
  return { rpc: RPC, type: "fatal", error: errorInfo(err) };
}

// Python errors arrive as a long traceback: keep its last line ("ValueError: ...") as the
// message. Other errors (e.g. Pyodide failing to load a package) keep their first line.
export function errorInfo(err) {
  const name = err?.type || err?.name || "Error";
  const text = String(err?.message ?? err ?? "unknown error").trim();
  const lines = text.split("\n").map((l) => l.trim()).filter(Boolean);
  if (!lines.length) return { name, message: text };
  return { name, message: text.startsWith("Traceback") ? lines[lines.length - 1] : lines[0] };
}

// Validate an incoming message; returns it, or null for messages that are not ours.
export function parseMessage(data) {
  if (!data || typeof data !== "object" || data.rpc !== RPC) return null;
  switch (data.type) {
    case "call":
      if (!Number.isInteger(data.id) || !FN_NAME.test(data.fn ?? "") || typeof data.args !== "string") {
        throw new RpcError("malformed call message");
      }
      return data;
    case "result":
      if (!Number.isInteger(data.id) || typeof data.ok !== "boolean") throw new RpcError("malformed result message");
      if (data.ok && typeof data.json !== "string") throw new RpcError("result without json");
      return data;
    case "ready":
    case "fatal":
      return data;
    default:
      throw new RpcError(`unknown message type ${JSON.stringify(data.type)}`);
  }
}

// Page side: call(fn, args) -> Promise<parsed result>. Calls queue until the worker is ready
// (the worker handles them in order). stats: start-up time and per-function timings.
export function createClient(worker, { now = () => Date.now() } = {}) {
  const pending = new Map();
  const stats = { started: now(), readyMs: null, pythonStartMs: null, versions: null, calls: {} };
  let nextId = 1;
  let fatal = null;
  let resolveReady;
  let rejectReady;
  const ready = new Promise((res, rej) => {
    resolveReady = res;
    rejectReady = rej;
  });
  ready.catch(() => {});

  const onMessage = (event) => {
    let msg;
    try {
      msg = parseMessage(event.data);
    } catch (err) {
      console.warn("playground rpc:", err.message);
      return;
    }
    if (!msg) return;
    if (msg.type === "ready") {
      stats.readyMs = now() - stats.started;
      stats.pythonStartMs = msg.ms;
      stats.versions = msg.versions;
      resolveReady(stats);
    } else if (msg.type === "fatal") {
      fatal = new RpcError(msg.error.message, { name: msg.error.name });
      rejectReady(fatal);
      for (const p of pending.values()) p.reject(fatal);
      pending.clear();
    } else if (msg.type === "result") {
      const p = pending.get(msg.id);
      if (!p) return;
      pending.delete(msg.id);
      const s = (stats.calls[p.fn] ??= { n: 0, totalMs: 0, lastMs: 0 });
      s.n += 1;
      s.lastMs = msg.ms ?? 0;
      s.totalMs += s.lastMs;
      if (msg.ok) {
        try {
          p.resolve(JSON.parse(msg.json));
        } catch (err) {
          p.reject(new RpcError(`bad JSON from ${p.fn}: ${err.message}`, { fn: p.fn }));
        }
      } else {
        p.reject(new RpcError(msg.error.message, { name: msg.error.name, fn: p.fn }));
      }
    }
  };
  worker.addEventListener("message", onMessage);

  return {
    ready,
    stats,
    get pending() {
      return pending.size;
    },
    call(fn, args = {}) {
      if (fatal) return Promise.reject(fatal);
      const id = nextId++;
      const msg = callMessage(id, fn, args);
      return new Promise((resolve, reject) => {
        pending.set(id, { resolve, reject, fn });
        worker.postMessage(msg);
      });
    },
    terminate() {
      worker.removeEventListener("message", onMessage);
      worker.terminate?.();
      const err = new RpcError("worker terminated");
      for (const p of pending.values()) p.reject(err);
      pending.clear();
    },
  };
}
