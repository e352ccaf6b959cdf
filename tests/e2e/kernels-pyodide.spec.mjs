// The same seed gives the same numbers in CPython and in the site's own Pyodide: tabular
// control, dynamic programming, bandits and per-student exercise parameters, run both ways.
import { spawnSync } from "node:child_process";
import { join } from "node:path";
import { expect, test } from "@playwright/test";
import { venvPython } from "../../tools/venv.mjs";

const ROOT = join(import.meta.dirname, "..", "..");

const PROGRAM = `
import json, numpy as np, gymnasium as gym
from rlf.envs import FastFrozenLake, tabular_model, corridor
from rlf.tabular import ROBUST_FROZEN_LAKE, q_learning, sarsa, value_iteration, success_probability
from rlf.bandits import UCB1, ThompsonBernoulli, run_testbed
from rlf.envs import BanditTestbed
from rlf.grading import rng_for, seed_for
model = tabular_model(gym.make("FrozenLake-v1"))
ql = q_learning(FastFrozenLake(), 3000, seed=7, **ROBUST_FROZEN_LAKE)
sa = sarsa(gym.make("CliffWalking-v1"), 200, alpha=0.5, gamma=1.0, epsilon=0.1, seed=3)
vi = value_iteration(model, gamma=0.99)
tb = lambda: BanditTestbed([0.1, 0.3, 0.7, 0.2, 0.5], kind="bernoulli", n_runs=50, seed=11)
ucb = run_testbed(UCB1(), tb(), 500, seed=5)
ts = run_testbed(ThompsonBernoulli(), tb(), 500, seed=5)
out = {
  "q_learning_q": ql.q.round(12).tolist(), "q_learning_returns": ql.returns.tolist()[:200],
  "sarsa_returns": sa.returns.tolist(), "vi_v": vi.v.round(12).tolist(),
  "success": round(success_probability(model, ql.pi, 100), 12),
  "ucb_regret": np.asarray(ucb.regret).round(9).tolist()[-5:], "ts_regret": np.asarray(ts.regret).round(9).tolist()[-5:],
  "seed_for": seed_for("alice", "s12-b1"), "rng": rng_for("alice", "s12-b1").random(3).round(15).tolist(),
  "corridor": round(float(value_iteration(tabular_model(corridor(4)), gamma=0.9).v[0]), 12),
}
print(json.dumps(out))
`;

test("tabular kernels, bandits and student parameters: identical in CPython and Pyodide", async ({ page }) => {
  test.setTimeout(10 * 60_000);
  const native = spawnSync(venvPython(), ["-c", PROGRAM], {
    cwd: ROOT, encoding: "utf8", env: { ...process.env, PYTHONPATH: join(ROOT, "py") } });
  expect(native.status, native.stderr).toBe(0);
  const cpython = JSON.parse(native.stdout.trim().split("\n").pop());

  await page.goto("index.html");
  const pyodide = await page.evaluate(async (program) => {
    const { loadPyodide } = await import("./lite/static/pyodide/pyodide.mjs");
    const py = await loadPyodide({ indexURL: new URL("./lite/static/pyodide/", location.href).href });
    await py.loadPackage(["numpy", "gymnasium", "rlf"]);
    let text = "";
    py.setStdout({ batched: (s) => { text += s + "\n"; } });
    await py.runPythonAsync(program);
    return JSON.parse(text.trim().split("\n").pop());
  }, PROGRAM);
  expect(pyodide).toEqual(cpython);
  expect(cpython.success).toBeGreaterThan(0.7); // and the numbers are meaningful, not all zeros
  expect(cpython.corridor).toBeCloseTo(4.58, 2);
});
