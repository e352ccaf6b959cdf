// The playground pages (issue 5): site/playgrounds/{gridworld,bandit,backup}.html on the built
// site. The numbers drawn must be the kernel's numbers: expected values come from CPython
// (.venv, the same rlf.playground functions) and from fixed, hand-checkable values.
import { spawnSync } from "node:child_process";
import { join } from "node:path";
import { expect, test } from "@playwright/test";
import { venvPython } from "../../tools/venv.mjs";

const ROOT = join(import.meta.dirname, "..", "..");
const AXE = join(ROOT, "node_modules", "axe-core", "axe.min.js");
const READY = 180_000;

// Run Python in CPython with py/ on the path; the script prints one JSON value.
function cpython(code) {
  const r = spawnSync(venvPython(), ["-c", code], { cwd: ROOT, encoding: "utf8", env: { ...process.env, PYTHONPATH: join(ROOT, "py") } });
  if (r.status !== 0) throw new Error(`CPython failed:\n${r.stderr}`);
  return JSON.parse(r.stdout.trim().split("\n").pop());
}

async function open(page, name) {
  const errors = [];
  page.on("pageerror", (e) => errors.push(e.message));
  await page.goto(`playgrounds/${name}.html`);
  await expect(page.locator("body")).toHaveAttribute("data-ready", "true", { timeout: READY });
  const ms = Number(await page.locator("body").getAttribute("data-worker-ready-ms"));
  console.log(`[playgrounds] ${name}: Python worker ready in ${ms} ms`);
  return errors;
}

async function seriousA11yViolations(page) {
  await page.addScriptTag({ path: AXE });
  const result = await page.evaluate(() => globalThis.axe.run(document, { resultTypes: ["violations"] }));
  return result.violations
    .filter((v) => v.impact === "serious" || v.impact === "critical")
    .map((v) => ({ id: v.id, impact: v.impact, nodes: v.nodes.slice(0, 3).map((n) => n.target.join(" ")) }));
}

const fmt2 = (x) => {
  const s = (Math.round(x * 100) / 100).toFixed(2);
  return s === "-0.00" ? "0.00" : s;
};

test("front page links to all three playgrounds", async ({ page }) => {
  await page.goto("index.html");
  for (const name of ["gridworld", "bandit", "backup"]) {
    await expect(page.locator(`#playgrounds a[href="./playgrounds/${name}.html"]`)).toBeVisible();
  }
});

test("gridworld: value iteration to convergence draws rlf's V*; Q-learning episodes equal CPython's", async ({ page }) => {
  const errors = await open(page, "gridworld");
  const expected = cpython(`
import json
from rlf import playground as pg
from rlf.envs import tabular_model
from rlf.tabular import value_iteration
spec = pg.grid_presets()[0]["spec"]
ref = value_iteration(tabular_model(pg._make_grid(spec)), spec["gamma"])
pg.grid_new(spec)
ql = [pg.grid_learn(episodes=1, alpha=0.5, epsilon=0.2, seed=0) for _ in range(3)][-1]
print(json.dumps({"v": ref.v.tolist(), "sweeps": ref.sweeps, "terminal": tabular_model(pg._make_grid(spec)).terminal.tolist(), "walls": [c == "#" for c in "".join(spec["layout"])], "q": ql["payload"]["q"], "steps": ql["steps"]}))`);
  // fixed known value: V*(start) of the chapter's 5x5 grid with gamma = 0.9 (rlf.playground doctest)
  expect(Math.round(expected.v[0] * 1e4) / 1e4).toBe(-0.4341);

  const t0 = Date.now();
  await page.getByTestId("vi-run").click();
  const info = page.getByTestId("plan-info");
  await expect(info).toHaveAttribute("data-converged", "true", { timeout: 60_000 });
  const sweeps = Number(await info.getAttribute("data-sweeps"));
  console.log(`[playgrounds] gridworld: value iteration converged in ${sweeps} sweeps, ${Date.now() - t0} ms in the page`);
  expect(sweeps).toBe(expected.sweeps);
  const pageV = JSON.parse(await info.getAttribute("data-v"));
  pageV.forEach((x, s) => expect(x).toBeCloseTo(expected.v[s], 12));
  const viz = page.getByTestId("plan-viz");
  for (let s = 0; s < expected.v.length; s++) {
    const text = viz.getByTestId(`q-cell-text-${s}`);
    // a wall is no state: it says so (the model keeps it as an absorbing, unreachable index)
    if (expected.walls[s]) await expect(text).toHaveText("wall");
    else if (expected.terminal[s]) await expect(text).toHaveText("terminal");
    else {
      await expect(text).toHaveText(fmt2(expected.v[s]));
      expect(Number(await text.getAttribute("data-value"))).toBeCloseTo(expected.v[s], 6);
    }
  }
  await expect(viz.getByTestId("q-cell-text-0")).toHaveText("-0.43");
  expect(expected.walls.filter(Boolean).length).toBe(3); // the chapter's grid has three walls
  await expect(page.getByTestId("pg-live")).toContainText("converged after");

  // Q-learning, three single episodes: the same Q table as CPython's three chunks
  for (let i = 0; i < 3; i++) await page.getByTestId("ql-step").click();
  await expect(page.getByTestId("learn-info")).toHaveAttribute("data-episodes", "3");
  await expect(page.getByTestId("learn-info")).toHaveAttribute("data-steps", String(expected.steps));
  const learn = page.getByTestId("learn-viz");
  for (let s = 0; s < expected.q.length; s++) {
    expect((await learn.getByTestId(`q-cell-${s}`).getAttribute("data-q")).split(",").map(Number)).toEqual(expected.q[s]);
  }

  // continuous Q-learning at the fastest speed, paused: throughput measured in the page
  await page.getByTestId("speed").fill("4");
  await page.getByTestId("ql-run").click();
  await expect(page.locator("body")).toHaveAttribute("data-running", "true");
  await page.waitForTimeout(4000);
  await page.getByTestId("ql-run").click();
  await expect(page.getByTestId("pg-live")).toContainText("Q-learning paused after");
  await expect(page.getByTestId("ql-run")).toHaveText("Run Q-learning");
  const episodes = Number(await page.getByTestId("learn-info").getAttribute("data-episodes"));
  const stats = await page.evaluate(() => globalThis.__rlfPlayground.stats.calls.grid_learn);
  console.log(`[playgrounds] gridworld: Q-learning ${episodes - 3} episodes in ~4 s in the page (${stats.n} calls, ${Math.round(stats.totalMs)} ms in Python)`);
  expect(episodes).toBeGreaterThan(50);
  const after = await page.getByTestId("learn-info").getAttribute("data-episodes");
  await page.waitForTimeout(500);
  await expect(page.getByTestId("learn-info")).toHaveAttribute("data-episodes", after); // really paused

  // slippery FrozenLake preset: many sweeps; throughput at the fastest speed
  const fl = cpython(`
import json
from rlf import playground as pg
from rlf.envs import tabular_model
from rlf.tabular import value_iteration
spec = next(p["spec"] for p in pg.grid_presets() if p["id"] == "frozen_lake")
ref = value_iteration(tabular_model(pg._make_grid(spec)), spec["gamma"])
print(json.dumps({"v0": ref.v[0], "sweeps": ref.sweeps}))`);
  await page.getByTestId("preset").selectOption("frozen_lake");
  await page.getByTestId("load-preset").click();
  await expect(page.getByTestId("pg-live")).toContainText("Loaded FrozenLake");
  const t1 = Date.now();
  await page.getByTestId("vi-run").click();
  await expect(info).toHaveAttribute("data-converged", "true", { timeout: 60_000 });
  const flSweeps = Number(await info.getAttribute("data-sweeps"));
  console.log(`[playgrounds] gridworld: FrozenLake value iteration ${flSweeps} sweeps to convergence in ${Date.now() - t1} ms in the page`);
  expect(flSweeps).toBe(fl.sweeps);
  expect(JSON.parse(await info.getAttribute("data-v"))[0]).toBeCloseTo(fl.v0, 12);
  expect(errors).toEqual([]);
});

test("gridworld: keyboard only — paint a wall, change γ, sweep, run and pause", async ({ page }) => {
  await open(page, "gridworld");
  await page.getByTestId("tool-wall").focus();
  await page.keyboard.press("Tab"); // out of the radio group, into the grid (roving tabindex)
  await expect(page.getByTestId("edit-cell-0")).toBeFocused();
  await page.keyboard.press("ArrowRight");
  await expect(page.getByTestId("edit-cell-1")).toBeFocused();
  await page.keyboard.press("Space");
  await expect(page.getByTestId("edit-cell-1")).toHaveAttribute("data-cell", "#");
  await page.keyboard.press("ArrowDown");
  await page.keyboard.press("ArrowLeft");
  await expect(page.getByTestId("edit-cell-5")).toBeFocused();
  await page.keyboard.press("Enter");
  await expect(page.getByTestId("edit-cell-5")).toHaveAttribute("data-cell", "#");
  await expect(page.getByTestId("pg-live")).toContainText("Values and Q reset");
  // the start is boxed in: value iteration can only pay step costs from there
  await page.getByTestId("gamma").focus();
  await page.keyboard.press("ControlOrMeta+a");
  await page.keyboard.type("0.5");
  await page.getByTestId("apply").focus();
  await page.keyboard.press("Enter");
  await expect(page.getByTestId("pg-live")).toContainText("Settings applied");
  await page.getByTestId("vi-step").focus();
  await page.keyboard.press("Enter");
  await expect(page.getByTestId("plan-info")).toHaveAttribute("data-sweeps", "1");
  await page.keyboard.press("Tab");
  await expect(page.getByTestId("vi-run")).toBeFocused();
  await page.keyboard.press("Enter");
  await expect(page.getByTestId("plan-info")).toHaveAttribute("data-converged", "true", { timeout: 60_000 });
  const v = JSON.parse(await page.getByTestId("plan-info").getAttribute("data-v"));
  // walled-in start, gamma 0.5, step cost -1: V = -1 / (1 - 0.5) = -2
  expect(v[0]).toBeCloseTo(-2, 8);
  await expect(page.getByTestId("plan-viz").getByTestId("q-cell-text-0")).toHaveText("-2.00");
  await page.getByTestId("ql-run").focus();
  await page.keyboard.press("Enter");
  await expect(page.getByTestId("ql-run")).toHaveAttribute("aria-pressed", "true");
  await page.keyboard.press("Space");
  await expect(page.getByTestId("ql-run")).toHaveAttribute("aria-pressed", "false");
  await expect(page.getByTestId("pg-live")).toContainText("Q-learning paused after");
});

test("bandit: pulled arms increment their counts (mouse and keyboard); comparison equals CPython", async ({ page }) => {
  const errors = await open(page, "bandit");
  const viz = page.getByTestId("hand-viz");
  await expect(viz.getByTestId("bandit-count-1")).toHaveAttribute("data-value", "0");
  await viz.getByTestId("bandit-pull-1").click();
  await expect(viz.getByTestId("bandit-count-1")).toHaveAttribute("data-value", "1");
  await expect(page.getByTestId("hand-info")).toHaveAttribute("data-last-arm", "1");
  await viz.getByTestId("bandit-pull-2").focus();
  await page.keyboard.press("Enter");
  await expect(viz.getByTestId("bandit-count-2")).toHaveAttribute("data-value", "1");
  await page.keyboard.press("Space");
  await expect(viz.getByTestId("bandit-count-2")).toHaveAttribute("data-value", "2");
  await expect(page.getByTestId("hand-info")).toHaveAttribute("data-t", "3");
  await expect(page.getByTestId("pg-live")).toContainText("You pulled arm 2");
  // UCB1 (default agent, c = 1.414 in the form): the bonus before pull 4 is c * sqrt(ln 4 / N(a))
  await expect(page.getByTestId("hand-param")).toHaveValue("1.414");
  const bonus = Number(await viz.getByTestId("bandit-bonus-2").getAttribute("data-value"));
  expect(bonus).toBeCloseTo(1.414 * Math.sqrt(Math.log(4) / 2), 6);
  await expect(viz.getByTestId("bandit-bonus-0")).toHaveAttribute("data-value", "0"); // untried: pulled first
  await page.getByTestId("hand-agent").click();
  await expect(page.getByTestId("hand-info")).toHaveAttribute("data-t", "4");
  await expect(viz.getByTestId("bandit-count-0").or(viz.getByTestId("bandit-count-3")).first()).toBeAttached();

  // Thompson sampling shows a posterior panel
  await page.getByTestId("hand-strategy").selectOption("thompson");
  await page.getByTestId("hand-new").click();
  await expect(viz.getByTestId("bandit-panel-posterior")).toBeVisible();

  const expected = cpython(`
import json
from rlf import playground as pg
pg.bandit_compare_new("gaussian", k=10, n_runs=50, n_steps=300, seed=0)
out = [pg.bandit_compare_run(s, p) for s, p in (("eps", 0.1), ("ucb", 1.414), ("boltzmann", 0.1), ("thompson", None))][-1]
print(json.dumps(out["summary"]))`);
  await page.getByTestId("cmp-runs").fill("50");
  await page.getByTestId("cmp-steps").fill("300");
  const t0 = Date.now();
  await page.getByTestId("cmp-run").click();
  await expect(page.getByTestId("pg-live")).toContainText("Comparison finished", { timeout: 120_000 });
  console.log(`[playgrounds] bandit: 4 strategies x 50 runs x 300 steps in ${Date.now() - t0} ms in the page`);
  for (const s of expected) {
    await expect(page.getByTestId(`cmp-regret-${s.id}`)).toHaveAttribute("data-value", String(s.final_regret));
    await expect(page.getByTestId(`cmp-optimal-${s.id}`)).toHaveAttribute("data-value", String(s.pct_optimal_last));
  }
  await expect(page.getByTestId("cmp-curve").getByTestId("lc-count-regret-ucb")).toHaveAttribute("data-value", "300");
  expect(errors).toEqual([]);
});

test("backup: FrozenLake s14 with V = 0 backs up to 0.25 (expectation) and 1/3 (optimality), by keyboard", async ({ page }) => {
  const errors = await open(page, "backup");
  await page.getByTestId("state-0").focus();
  for (const key of ["ArrowDown", "ArrowDown", "ArrowDown", "ArrowRight", "ArrowRight"]) await page.keyboard.press(key);
  await expect(page.getByTestId("state-14")).toBeFocused();
  await page.keyboard.press("Enter");
  await expect(page.getByTestId("state-14")).toHaveAttribute("aria-pressed", "true");
  const viz = page.getByTestId("backup-viz");
  // uniform pi: 3 of the 4 actions reach the goal (r = 1) with p = 1/3 -> 0.25 * (0 + 3 * 1/3)
  await expect(viz.getByTestId("backup-result")).toHaveAttribute("data-value", "0.25");
  await viz.getByTestId("backup-mode-optimality").focus();
  await page.keyboard.press("Enter");
  await expect(viz.getByTestId("backup-result")).toHaveAttribute("data-value", "0.333333");
  await expect(page.getByTestId("pg-live")).toContainText("Optimality");
  // Q backup of (s14, right) on Q = lookahead of V = 0: 1/3 + 0.9 * 1/3 * 1/3
  await page.getByTestId("kind-q").check();
  await page.getByTestId("action").selectOption("2");
  await expect(viz.getByTestId("backup-result")).toHaveAttribute("data-value", "0.433333");
  await page.getByTestId("kind-v").check();
  // one value-iteration sweep, then the backup uses V_1 (0 except V_1(s14) = 1/3)
  await page.getByTestId("sweep").click();
  await expect(page.getByTestId("v-info")).toHaveAttribute("data-sweeps", "1");
  const v1 = JSON.parse(await page.getByTestId("v-info").getAttribute("data-v"));
  expect(v1[14]).toBe(0.333333);
  expect(v1.filter((x) => x !== 0).length).toBe(1);
  // step through the next sweep
  await page.getByTestId("show-sweep").click();
  const sweep = page.getByTestId("sweep-viz");
  await expect(sweep.getByTestId("sweep-status")).toBeVisible();
  await sweep.getByTestId("sweep-next").focus();
  await page.keyboard.press("Enter");
  await expect(sweep.getByTestId("sweep-status")).toContainText("2");
  // 2x2 grid: hand-checkable -0.52 / -0.04 at the start
  await page.getByTestId("mdp").selectOption("two_by_two");
  await page.getByTestId("load").click();
  await page.getByTestId("state-0").click();
  await viz.getByTestId("backup-mode-expectation").click();
  await expect(viz.getByTestId("backup-result")).toHaveAttribute("data-value", "-0.52");
  expect(errors).toEqual([]);
});

for (const name of ["gridworld", "bandit", "backup"]) {
  test(`axe-core: no serious or critical violation on the ${name} playground`, async ({ page }) => {
    await open(page, name);
    if (name === "gridworld") await page.getByTestId("vi-step").click();
    if (name === "bandit") await page.getByTestId("hand-viz").getByTestId("bandit-pull-0").click();
    if (name === "backup") await page.getByTestId("show-sweep").click();
    await page.waitForTimeout(300);
    expect(await seriousA11yViolations(page)).toEqual([]);
  });
}
