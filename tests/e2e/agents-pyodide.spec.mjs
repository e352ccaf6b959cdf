// The deep-RL agents (rlf.agents: DQN, REINFORCE, A2C, PPO) in the built site's Pyodide: a short
// seeded training of each gives the same numbers as CPython (.venv) for the same seed, and
// learns (its last episodes beat a uniform-random policy). A light stand-in for the slow
// CPython solve tests (tests/py/test_training_claims.py): same agent code, a few thousand steps.
import { spawnSync } from "node:child_process";
import { dirname, join } from "node:path";
import { fileURLToPath } from "node:url";
import { expect, test } from "@playwright/test";
import { venvPython } from "../../tools/venv.mjs";

const ROOT = join(dirname(fileURLToPath(import.meta.url)), "..", "..");

// Runs unchanged in CPython and Pyodide; prints nothing, returns JSON.
const SCRIPT = `
import json
import numpy as np
import gymnasium as gym
from rlf.agents import train

RUNS = {
    "dqn": dict(total_steps=12000, learning_starts=1000, exploration_steps=6000, train_every=2,
                batch_size=64, buffer_size=10000, learning_rate=1e-3, target_update_every=500),
    "reinforce": dict(total_steps=8000),
    "a2c": dict(total_steps=16000),
    "ppo": dict(total_steps=8192),
}

def random_policy_mean(episodes=100, seed=0):
    env = gym.make("CartPole-v1")
    env.action_space.seed(seed)
    total = 0.0
    for i in range(episodes):
        env.reset(seed=seed + i)
        done = False
        while not done:
            _, r, te, tr, _ = env.step(env.action_space.sample())
            total += r
            done = te or tr
    return total / episodes

out = {"random_mean": random_policy_mean()}
for name, kw in RUNS.items():
    res = train(name, seed=0, threshold=None, **kw)
    out[name] = {"returns": res.episode_returns, "losses": res.losses[-50:], "steps": res.steps,
                 "updates": res.updates}
json.dumps(out)
`;

function cpython() {
  const code = `import sys; sys.path.insert(0, "py")\nexec(compile(sys.stdin.read(), "agents", "exec"))\n`
    + `print("@@RESULT@@" + json.dumps(out))`;
  const r = spawnSync(venvPython(), ["-c", code], { cwd: ROOT, input: SCRIPT, encoding: "utf8",
    env: { ...process.env, OMP_NUM_THREADS: "1", OPENBLAS_NUM_THREADS: "1" }, maxBuffer: 1 << 26 });
  const line = (r.stdout || "").split("\n").find((l) => l.startsWith("@@RESULT@@"));
  if (r.status !== 0 || !line) throw new Error(`CPython run failed:\n${(r.stderr || "").slice(-3000)}`);
  return JSON.parse(line.slice("@@RESULT@@".length));
}

test("rlf.agents train identically in Pyodide and CPython and beat a random policy", async ({ page, baseURL }) => {
  test.setTimeout(8 * 60_000);
  const ref = cpython();
  await page.goto(`${baseURL}index.html`);
  const got = JSON.parse(await page.evaluate(async (script) => {
    const { loadPyodide } = await import("./lite/static/pyodide/pyodide.mjs");
    const pyodide = await loadPyodide({ indexURL: new URL("./lite/static/pyodide/", location.href).href });
    await pyodide.loadPackage(["numpy", "gymnasium", "rlf"]);
    return pyodide.runPythonAsync(script);
  }, SCRIPT));

  expect(got.random_mean).toBe(ref.random_mean);
  for (const name of ["dqn", "reinforce", "a2c", "ppo"]) {
    const a = got[name], b = ref[name];
    expect(a.steps, name).toBe(b.steps);
    expect(a.updates, name).toBe(b.updates);
    // CartPole returns are integers: the whole list of episode returns must be identical
    expect(a.returns, name).toEqual(b.returns);
    // losses: float sums differ in the last bits (OpenBLAS vs numpy's own matmul) and the
    // difference grows over thousands of updates (~1e-7 relative after ~10k): agree to 1e-5
    expect(a.losses.length, name).toBe(b.losses.length);
    a.losses.forEach((l, i) => expect(Math.abs(l - b.losses[i]), `${name} loss ${i}`).toBeLessThanOrEqual(1e-5 * Math.max(1, Math.abs(b.losses[i]))));
    const last = a.returns.slice(-10);
    const lastMean = last.reduce((s, x) => s + x, 0) / last.length;
    expect(lastMean, `${name}: mean of the last 10 returns vs random ${got.random_mean}`).toBeGreaterThan(2 * got.random_mean);
  }
});
