// The deep-RL summary of reports/bench.json: runs grouped by agent, runtime and torch threads;
// a seed that never reached 475 counts as its whole budget and is listed as a failure; tuning
// seeds stay out of the medians; our seconds over the PyTorch peer's within the one report.
import { describe, expect, test } from "vitest";
import { countedSeconds, countedSteps, deepSummary, formatSummary, median } from "../../tools/bench-summary.mjs";

// s = seconds to 475 (steps 1000 * s), or null: never solved, ran its whole budget (`budget` steps in `ranFor` s)
const ours = (agent, runtime, seed, s, { budget = 400_000, ranFor = 500, tuning = false, final = 490 } = {}) => ({
  agent, seed, runtime, steps_to_475: s == null ? null : 1000 * s, seconds_to_475: s,
  total_steps: s == null ? budget : 1000 * s + 5000, seconds: s == null ? ranFor : s + 1, budget, tuning_seed: tuning,
  best_mean100: s == null ? 300 : 480, final_mean100: s == null ? null : final, file: "deep_bench.py", load_start: [1.5, 1, 1] });
const peer = (agent, o, seed, s, threads, isDefault = false, ranFor = 500) => {
  const r = { ...ours(agent, "cpython-torch", seed, s, { ranFor }), peer: true, ours: o, torch_threads: threads,
    torch_threads_default: isDefault, best_mean100: s == null ? 300 : 476 };
  delete r.budget; delete r.tuning_seed; delete r.final_mean100; // peer rows have neither
  return r;
};

describe("deep-RL bench summary", () => {
  test("median ignores nulls and averages the middle pair", () => {
    expect(median([3, null, 1, 2])).toBe(2);
    expect(median([4, 1])).toBe(2.5);
    expect(median([5, 1, 9, 7])).toBe(6);
    expect(median([null])).toBeNull();
  });

  test("a failed seed counts as its whole budget: steps and the seconds it ran", () => {
    const failed = ours("dqn", "pyodide", 104, null, { budget: 400_000, ranFor: 123 });
    expect(countedSteps(failed)).toBe(400_000);
    expect(countedSeconds(failed)).toBe(123);
    const ok = ours("dqn", "pyodide", 100, 40);
    expect(countedSteps(ok)).toBe(40_000);
    expect(countedSeconds(ok)).toBe(40);
    // a peer row has no `budget`: the steps it ran are its budget
    expect(countedSteps(peer("cleanrl-dqn", "dqn", 1, null, 1))).toBe(400_000);
  });

  test("failures raise the median and are listed by seed; they do not vanish", () => {
    const rows = [ours("dqn", "pyodide", 100, 10), ours("dqn", "pyodide", 101, 20), ours("dqn", "pyodide", 102, 30),
      ours("dqn", "pyodide", 103, null, { ranFor: 200 }), ours("dqn", "pyodide", 104, null, { ranFor: 300 })];
    const [g] = deepSummary(rows).groups;
    expect(g).toMatchObject({ agent: "dqn", seeds: 5, solved: 3, failures: [103, 104] });
    // counted as 10, 20, 30, 200, 300 -> 30 (over the solved ones only it would be 20)
    expect(g.median_seconds_to_475).toBe(30);
    expect(g.median_steps_to_475).toBe(30_000);
    const text = formatSummary(deepSummary(rows));
    expect(text).toMatch(/dqn\s+pyodide\s+–\s+5\s+3\s+103,104\s+30000\s+30\s+3\/3/);
    expect(text).toMatch(/103\s+FAILED/);
  });

  test("tuning seeds are shown but kept out of medians; held counts runs still >= 475 at the end", () => {
    const rows = [ours("ppo", "cpython", 0, 1, { tuning: true }), ours("ppo", "cpython", 100, 8, { final: 470 }),
      ours("ppo", "cpython", 101, 12)];
    const s = deepSummary(rows);
    expect(s.runs).toHaveLength(3);
    expect(s.groups[0]).toMatchObject({ seeds: 2, solved: 2, failures: [], tuning_seeds_left_out: [0],
      median_seconds_to_475: 10, held: 1, held_of: 2 });
    expect(formatSummary(s)).toContain("0 (tuning)");
  });

  test("ratios pair each peer with our agent, per torch thread setting; a failed peer seed counts at its budget", () => {
    const results = [
      { name: "rlf.q_learning", seconds: 1, runtime: "cpython" }, // not a deep row: ignored
      ours("dqn", "cpython", 100, 40), ours("dqn", "pyodide", 100, 120),
      peer("cleanrl-dqn", "dqn", 100, 60, 1), peer("cleanrl-dqn", "dqn", 101, 80, 1), peer("cleanrl-dqn", "dqn", 102, null, 1, false, 90),
      peer("cleanrl-dqn", "dqn", 100, 50, 2, true),
      peer("sb3-dqn", "dqn", 100, null, 1),
    ];
    const s = deepSummary(results, { cpu: "AMD EPYC", cpus: 2, load_start: [1.2, 1, 0.9], load_end: [2, 1.5, 1] });
    expect(s.runs).toHaveLength(7);
    const byPeer = Object.fromEntries(s.ratios.map((r) => [`${r.peer}/${r.threads}`, r]));
    // cleanrl seconds counted: 60, 80, 90 (the failure at its 90 s budget) -> 80
    expect(byPeer["cleanrl-dqn/1"]).toMatchObject({ peer_median_seconds: 80, pyodide_median_seconds: 120, pyodide_over_peer: 1.5,
      cpython_median_seconds: 40, cpython_over_peer: 0.5 });
    expect(byPeer["cleanrl-dqn/1"].note).toContain("failed on seed(s) 102");
    expect(byPeer["cleanrl-dqn/2 (default)"]).toMatchObject({ peer_median_seconds: 50, pyodide_over_peer: 2.4, note: null });
    // a peer that never solves has no ratio (its budget is no speed to compare with)
    expect(byPeer["sb3-dqn/1"]).toMatchObject({ pyodide_over_peer: null, cpython_over_peer: null });
    expect(byPeer["sb3-dqn/1"].note).toContain("none of its 1 seeds");
    const text = formatSummary(s);
    expect(text).toMatch(/^machine: AMD EPYC, 2 cpus, load average 1.2 1 0.9 at start, 2 1.5 1 at end/);
    expect(text).toMatch(/cleanrl-dqn\s+cpython-torch\s+1\s+102\s+FAILED\s+–\s+300/);
    expect(text).toContain("pyodide/peer");
  });

  test("without peers or pyodide rows the ratios are empty or null, and no deep rows print nothing", () => {
    expect(deepSummary([ours("ppo", "cpython", 100, 10)]).ratios).toEqual([]);
    expect(deepSummary([peer("sb3-ppo", "ppo", 100, 20, 1)]).ratios[0].pyodide_over_peer).toBeNull();
    expect(formatSummary(deepSummary([{ name: "x" }]))).toBe("");
  });
});
