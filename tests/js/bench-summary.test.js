// The deep-RL summary of reports/bench.json: runs grouped by agent, runtime and torch threads,
// and our seconds over the PyTorch peer's (medians over the seeds that reached 475).
import { describe, expect, test } from "vitest";
import { deepSummary, formatSummary, median } from "../../tools/bench-summary.mjs";

const ours = (agent, runtime, seed, s) => ({ agent, seed, runtime, steps_to_475: s == null ? null : 1000 * s, seconds_to_475: s,
  total_steps: 1, seconds: s ?? 9, file: "deep_bench.py", load_start: [1.5, 1, 1] });
const peer = (agent, o, seed, s, threads, isDefault = false) => ({ ...ours(agent, "cpython-torch", seed, s), peer: true, ours: o,
  torch_threads: threads, torch_threads_default: isDefault, best_mean100: s == null ? 300 : 476 });

describe("deep-RL bench summary", () => {
  test("median ignores nulls", () => {
    expect(median([3, null, 1, 2])).toBe(2);
    expect(median([4, 1])).toBe(2.5);
    expect(median([null])).toBeNull();
  });

  test("ratios pair each peer with our agent, per torch thread setting; an unsolved peer has none", () => {
    const results = [
      { name: "rlf.q_learning", seconds: 1, runtime: "cpython" }, // not a deep row: ignored
      ours("dqn", "cpython", 0, 40), ours("dqn", "pyodide", 0, 120),
      peer("cleanrl-dqn", "dqn", 0, 60, 1), peer("cleanrl-dqn", "dqn", 1, 80, 1), peer("cleanrl-dqn", "dqn", 2, null, 1),
      peer("cleanrl-dqn", "dqn", 0, 50, 2, true),
      peer("sb3-dqn", "dqn", 0, null, 1),
    ];
    const s = deepSummary(results);
    expect(s.runs).toHaveLength(7);
    const byPeer = Object.fromEntries(s.ratios.map((r) => [`${r.peer}/${r.threads}`, r]));
    expect(byPeer["cleanrl-dqn/1"]).toMatchObject({ peer_median_seconds: 70, pyodide_median_seconds: 120, pyodide_over_peer: 1.71,
      cpython_median_seconds: 40, cpython_over_peer: 0.57, note: null });
    expect(byPeer["cleanrl-dqn/2 (default)"]).toMatchObject({ peer_median_seconds: 50, pyodide_over_peer: 2.4 });
    expect(byPeer["sb3-dqn/1"]).toMatchObject({ peer_median_seconds: null, pyodide_over_peer: null });
    expect(byPeer["sb3-dqn/1"].note).toContain("none of its 1 seeds");
    const text = formatSummary(s);
    expect(text).toMatch(/cleanrl-dqn\s+cpython-torch\s+1\s+2\s+–\s+–\s+300/);
    expect(text).toContain("pyodide/peer");
  });

  test("without peers or pyodide rows the ratios are empty or null, and no deep rows print nothing", () => {
    expect(deepSummary([ours("ppo", "cpython", 0, 10)]).ratios).toEqual([]);
    expect(deepSummary([peer("sb3-ppo", "ppo", 0, 20, 1)]).ratios[0].pyodide_over_peer).toBeNull();
    expect(formatSummary(deepSummary([{ name: "x" }]))).toBe("");
  });
});
