// Cooperative run loop (site/src/playgrounds/runner.js): chunks, pause, done, errors.
import { describe, expect, it } from "vitest";
import { createRunner, nextChunk, SPEEDS } from "../../site/src/playgrounds/runner.js";

describe("nextChunk", () => {
  it("aims at the target time, at most doubling, within bounds", () => {
    expect(nextChunk(10, 20, { targetMs: 40 })).toBe(20);
    expect(nextChunk(10, 5, { targetMs: 40 })).toBe(20); // would be 80: capped at x2
    expect(nextChunk(10, 400, { targetMs: 40 })).toBe(1);
    expect(nextChunk(100, 80, { targetMs: 40 })).toBe(50);
    expect(nextChunk(1500, 1, { targetMs: 40, max: 2000 })).toBe(2000);
    expect(nextChunk(4, 0)).toBe(8);
  });
});

describe("createRunner", () => {
  const fast = { id: "t", delay: 0, chunk: 3 };
  const sleep = () => Promise.resolve();

  it("runs chunks until the step reports done", async () => {
    const calls = [];
    const states = [];
    const r = createRunner({ step: async (n) => (calls.push(n), { done: calls.length === 4 }), getSpeed: () => fast, sleep, onState: (s) => states.push(s.reason) });
    await r.start();
    expect(calls).toEqual([3, 3, 3, 3]);
    expect(r.running).toBe(false);
    expect(states).toEqual(["start", "done"]);
    expect(r.stats.units).toBe(12);
  });

  it("pauses after the chunk in flight and reports when it has landed", async () => {
    let release;
    const states = [];
    let calls = 0;
    const r = createRunner({
      step: () => new Promise((res) => { calls += 1; release = () => res({ done: false }); }),
      getSpeed: () => fast, sleep, onState: (s) => states.push(s.reason),
    });
    const loop = r.start();
    await Promise.resolve();
    expect(calls).toBe(1);
    r.pause();
    expect(r.running).toBe(false); // the button flips at once
    expect(states).toEqual(["start", "pause"]);
    release();
    await loop;
    expect(calls).toBe(1); // no new chunk after pause
    expect(states).toEqual(["start", "pause", "stopped"]);
    r.pause(); // no-op when stopped
    expect(states.length).toBe(3);
  });

  it("grows the chunk in auto mode and stops on errors", async () => {
    const sizes = [];
    let t = 0;
    const r = createRunner({
      step: async (n) => {
        sizes.push(n);
        t += 1; // 1 ms per call: always below target
        if (sizes.length === 5) throw new Error("python said no");
        return { done: false };
      },
      getSpeed: () => SPEEDS[3], sleep, now: () => t, onError: (e) => sizes.push(e.message),
    });
    await r.start();
    expect(sizes).toEqual([1, 2, 4, 8, 16, "python said no"]);
    expect(r.running).toBe(false);
  });

  it("sizes auto chunks by the compute time the step reports, not the drawing time", async () => {
    const sizes = [];
    let t = 0;
    const r = createRunner({
      step: async (n) => {
        sizes.push(n);
        t += 100; // 100 ms per call in total (mostly drawing) ...
        return { done: sizes.length === 5, ms: n * 2 }; // ... but only 2 ms of Python per unit
      },
      getSpeed: () => SPEEDS[3], sleep, now: () => t,
    });
    await r.start();
    expect(sizes).toEqual([1, 2, 4, 8, 16]);
  });

  it("start while running returns the same loop", async () => {
    const r = createRunner({ step: async () => ({ done: true }), getSpeed: () => fast, sleep });
    const a = r.start();
    expect(r.start()).toBe(a);
    await a;
  });
});
