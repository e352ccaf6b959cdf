// RPC framing between a playground page and its Pyodide worker (site/src/playgrounds/rpc.js).
import { describe, expect, it } from "vitest";
import { callMessage, createClient, errorInfo, errorMessage, fatalMessage, parseMessage, readyMessage, resultMessage, RPC } from "../../site/src/playgrounds/rpc.js";

// A fake worker: records posted messages; `reply` delivers a message to the page.
function fakeWorker() {
  const listeners = new Set();
  const posted = [];
  return {
    posted,
    postMessage: (m) => posted.push(structuredClone(m)),
    addEventListener: (type, fn) => type === "message" && listeners.add(fn),
    removeEventListener: (type, fn) => listeners.delete(fn),
    reply: (data) => listeners.forEach((fn) => fn({ data })),
    terminated: false,
    terminate() {
      this.terminated = true;
    },
  };
}

describe("message framing", () => {
  it("frames calls with JSON-text args and validates names", () => {
    expect(callMessage(3, "grid_plan", { method: "value_iteration", sweeps: 5 })).toEqual({
      rpc: RPC, type: "call", id: 3, fn: "grid_plan", args: '{"method":"value_iteration","sweeps":5}',
    });
    expect(() => callMessage(1, "__import__", {})).toThrow(/bad function name/);
    expect(() => callMessage(1, "grid plan", {})).toThrow(/bad function name/);
    expect(() => callMessage(1, "grid_plan", [1])).toThrow(/plain object/);
    expect(() => callMessage(-1, "grid_plan")).toThrow(/bad call id/);
  });

  it("round-trips every message type through parseMessage", () => {
    for (const m of [callMessage(1, "f", {}), resultMessage(1, "[1]", 2.5), errorMessage(1, new Error("x"), 1), readyMessage(900, { rlf: "0.1.0" }), fatalMessage(new Error("boom"))]) {
      expect(parseMessage(structuredClone(m))).toEqual(m);
    }
    expect(parseMessage({ hello: 1 })).toBeNull();
    expect(parseMessage(null)).toBeNull();
    expect(() => parseMessage({ rpc: RPC, type: "weird" })).toThrow(/unknown message type/);
    expect(() => parseMessage({ rpc: RPC, type: "call", id: 1, fn: "f", args: {} })).toThrow(/malformed call/);
    expect(() => parseMessage({ rpc: RPC, type: "result", id: 1, ok: true })).toThrow(/without json/);
  });

  it("keeps the last line of a Python traceback as the message", () => {
    const err = { type: "ValueError", message: 'Traceback (most recent call last):\n  File "x", line 1\nValueError: gamma must be in [0, 1]\n' };
    expect(errorInfo(err)).toEqual({ name: "ValueError", message: "ValueError: gamma must be in [0, 1]" });
    expect(errorInfo("plain")).toEqual({ name: "Error", message: "plain" });
    expect(errorInfo(new Error("No known package with name 'rlf'\nSee https://pyodide.org/..."))).toEqual({ name: "Error", message: "No known package with name 'rlf'" });
  });
});

describe("createClient", () => {
  it("queues calls before ready, resolves parsed JSON by id (in any order), times calls", async () => {
    const w = fakeWorker();
    let t = 1000;
    const client = createClient(w, { now: () => t });
    const a = client.call("grid_presets");
    const b = client.call("grid_plan", { sweeps: 2 });
    expect(w.posted.map((m) => [m.id, m.fn])).toEqual([[1, "grid_presets"], [2, "grid_plan"]]);
    expect(client.pending).toBe(2);
    t = 4500;
    w.reply(readyMessage(3200, { pyodide: "0.27.7" }));
    const stats = await client.ready;
    expect(stats.readyMs).toBe(3500);
    expect(stats.pythonStartMs).toBe(3200);
    w.reply(resultMessage(2, '{"sweeps": 2, "v": [0.5, 1e-7]}', 4.5));
    w.reply(resultMessage(1, '[{"id": "five_by_five"}]', 1));
    await expect(b).resolves.toEqual({ sweeps: 2, v: [0.5, 1e-7] });
    await expect(a).resolves.toEqual([{ id: "five_by_five" }]);
    expect(client.stats.calls.grid_plan).toEqual({ n: 1, totalMs: 4.5, lastMs: 4.5 });
    expect(client.pending).toBe(0);
  });

  it("rejects with the Python error, and everything after a fatal start-up error", async () => {
    const w = fakeWorker();
    const client = createClient(w);
    const bad = client.call("grid_plan", { method: "nope" });
    w.reply(errorMessage(1, { type: "ValueError", message: "Traceback (most recent call last):\nValueError: method must be ..." }, 1));
    await expect(bad).rejects.toMatchObject({ name: "ValueError", fn: "grid_plan", message: "ValueError: method must be ..." });
    const waiting = client.call("grid_presets");
    w.reply(fatalMessage(new Error("pyodide.asm.wasm: 404")));
    await expect(waiting).rejects.toThrow(/404/);
    await expect(client.ready).rejects.toThrow(/404/);
    await expect(client.call("grid_presets")).rejects.toThrow(/404/);
  });

  it("ignores foreign and unknown-id messages, and terminate rejects pending calls", async () => {
    const w = fakeWorker();
    const client = createClient(w);
    const p = client.call("f");
    w.reply({ some: "other library" });
    w.reply(resultMessage(99, "1", 0));
    expect(client.pending).toBe(1);
    client.terminate();
    expect(w.terminated).toBe(true);
    await expect(p).rejects.toThrow(/terminated/);
  });

  it("reports unparseable JSON as an error of that call", async () => {
    const w = fakeWorker();
    const client = createClient(w);
    const p = client.call("f");
    w.reply(resultMessage(1, "{nope", 0));
    await expect(p).rejects.toThrow(/bad JSON from f/);
  });
});
