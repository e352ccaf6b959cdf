// Cooperative run loop for the playgrounds: a long run is a sequence of short worker calls
// (N sweeps / N episodes each), so Pause takes effect as soon as the call in flight returns
// and the page stays responsive. Pure (timers injected), unit-tested with fakes.
export const SPEEDS = Object.freeze([
  { id: "1", label: "slow: one step every 0.6 s", delay: 600, chunk: 1 },
  { id: "2", label: "medium: one step every 0.2 s", delay: 200, chunk: 1 },
  { id: "3", label: "fast: ten steps per frame", delay: 16, chunk: 10 },
  { id: "4", label: "fastest: as many steps as fit in 40 ms", delay: 0, chunk: "auto" },
]);

// Next chunk size for "auto": aim at targetMs per call, never more than doubling.
export function nextChunk(prev, ms, { targetMs = 40, min = 1, max = 2000 } = {}) {
  if (!(ms > 0)) return Math.min(max, Math.max(min, prev * 2));
  const ideal = Math.floor((prev * targetMs) / ms);
  return Math.min(max, Math.max(min, Math.min(ideal, prev * 2)));
}

// step(n) -> Promise<{done: boolean, ms?: compute time}>; onState({running, reason}) after
// every change (reasons: start, pause, stopped, done, error).
export function createRunner({ step, getSpeed, onState = () => {}, onError = () => {}, sleep, now = () => Date.now(), maxChunk = 2000 }) {
  const wait = sleep ?? ((ms) => new Promise((r) => setTimeout(r, ms)));
  let running = false;
  let loop = null;
  let auto = 1;
  const stats = { calls: 0, units: 0, ms: 0 };

  async function run() {
    while (running) {
      const speed = getSpeed();
      const n = speed.chunk === "auto" ? auto : speed.chunk;
      const t0 = now();
      let res;
      try {
        res = await step(n);
      } catch (err) {
        running = false;
        onError(err);
        onState({ running, reason: "error" });
        return;
      }
      const ms = now() - t0;
      stats.calls += 1;
      stats.units += n;
      stats.ms += ms;
      // Size chunks by the compute time the step reports (Python's), when it does: drawing
      // the result is a fixed cost per call that a bigger chunk does not increase.
      const cost = Number.isFinite(res?.ms) ? res.ms : ms;
      if (speed.chunk === "auto") auto = nextChunk(auto, cost, { max: maxChunk });
      if (res?.done) {
        running = false;
        onState({ running, reason: "done" });
        return;
      }
      if (!running) break;
      await wait(speed.delay);
    }
    onState({ running, reason: "stopped" }); // paused, and the call in flight has landed
  }

  return {
    stats,
    get running() {
      return running;
    },
    start() {
      if (running) return loop;
      running = true;
      onState({ running, reason: "start" });
      loop = run();
      return loop;
    },
    pause() {
      if (!running) return;
      running = false;
      onState({ running, reason: "pause" });
    },
    get done() {
      return loop ?? Promise.resolve();
    },
  };
}
