// rlf.viz.BackupWidget and rlf.viz.BanditWidget inside a real lesson notebook (JupyterLite's
// widget manager, anywidget, the course's Pyodide kernel), driven as a student drives them:
// clicks, keys, selects, pulls. Every number the views show is checked against the same
// rlf.viz.sessions calls in CPython (tabular sweeps and seeded bandits are bit-for-bit the
// same in CPython and Pyodide).
import { execFileSync } from "node:child_process";
import { join } from "node:path";
import { expect, test } from "@playwright/test";
import { AXE, ROOT, cellText, manifest, notebookFrame, runNewCell, waitForKernelIdle, waitForNotebook } from "./shell-helpers.mjs";
import { venvPython } from "../../tools/venv.mjs";

const lesson = manifest().lessons[0];
const PY = venvPython();
const ARMS = "[0.1, 0.3, 0.7, 0.2, 0.5]";
test.describe.configure({ mode: "serial" });

function cpython(script) {
  const code = `import json, sys\nsys.path.insert(0, ${JSON.stringify(join(ROOT, "py"))})\nfrom rlf.viz.sessions import BackupSession, BanditSession, BanditComparison, BANDIT_STRATEGIES\nfrom rlf.envs import five_by_five\n${script}`;
  return JSON.parse(execFileSync(PY, ["-c", code], { encoding: "utf8" }));
}

let page;
let frame;
const backup = () => frame.locator("[data-testid=backup-widget]").last();
const bandit = () => frame.locator("[data-testid=bandit-widget]").last();
const nums = async (loc, attr) => (await loc.getAttribute(attr)).split(",").map(Number);

test.beforeAll(async ({ browser }) => {
  page = await browser.newPage();
  page.on("console", (m) => { if (m.type() === "error") console.log("[page error]", m.text()); });
  await page.goto(`lesson.html?id=${lesson.id}`);
  await waitForKernelIdle(page);
  await runNewCell(page, "from rlf.viz import BackupWidget\nfrom rlf.envs import five_by_five\nb = BackupWidget(five_by_five(), gamma=0.9, mode='optimality')\nb");
  frame = notebookFrame(page);
  await expect(backup()).toBeVisible({ timeout: 60_000 });
});
test.afterAll(async () => page.close());

test("backup: a clicked state, sweeps, Q and the greedy policy show the kernel's numbers, equal to CPython's", async () => {
  const diagram = frame.getByTestId("bw-diagram");
  await backup().locator("[data-testid=bw-state-13]").click();
  await expect(diagram).toHaveAttribute("data-state", "13");
  for (let k = 1; k <= 3; k++) {
    await frame.getByTestId("bw-sweep").click();
    await expect(backup()).toHaveAttribute("data-sweeps", String(k));
  }
  const ref = cpython(`s = BackupSession(five_by_five(), gamma=0.9); s.sweep(1); s.sweep(1); s.sweep(1)
v = s.view(13, mode="optimality")["payload"]["variants"]
q = s.view(13, kind="q", action=2, policy="greedy")["payload"]["variants"]
print(json.dumps({"v": s.v.tolist(), "opt": v["optimality"]["result"], "exp": v["expectation"]["result"], "q_exp": q["expectation"]["result"], "q_opt": q["optimality"]["result"]}))`);
  await expect(diagram).toHaveAttribute("data-optimality", String(ref.opt));
  expect(Number(await diagram.getAttribute("data-expectation"))).toBe(ref.exp);
  // the picker shows the same V, state by state
  for (const s of [0, 4, 13, 19]) {
    expect(Number(await backup().locator(`[data-testid=bw-state-${s}]`).getAttribute("data-value"))).toBeCloseTo(ref.v[s], 9);
  }
  await expect(backup().getByTestId("bw-status")).toHaveText(/^V after 3 value-iteration sweeps/);
  // Q(s13, right) under the greedy policy
  await frame.getByTestId("bw-kind-q").check();
  await frame.getByTestId("bw-action").selectOption("2");
  await frame.getByTestId("bw-policy").selectOption("greedy");
  await expect.poll(() => diagram.getAttribute("data-expectation")).toBe(String(ref.q_exp));
  expect(Number(await diagram.getAttribute("data-optimality"))).toBe(ref.q_opt);
  // the diagram's own toggle tells the kernel
  await diagram.getByTestId("backup-mode-expectation").click();
  await expect(diagram.getByTestId("backup-diagram")).toHaveAttribute("data-mode", "expectation");
  const i = await runNewCell(page, "print(b.state, b.kind, b.action, b.policy, b.mode, b.sweeps)");
  expect(await cellText(page, i)).toBe("13 q 2 greedy expectation 3\n");
});

test("backup: the keyboard moves through the grid and backs up the focused state; Reset zeroes V", async () => {
  await backup().locator("[data-testid=bw-state-13]").press("ArrowDown");
  await expect(backup().locator("[data-testid=bw-state-18]")).toBeFocused();
  await backup().locator("[data-testid=bw-state-18]").press("Enter");
  await expect(frame.getByTestId("bw-diagram")).toHaveAttribute("data-state", "18");
  await expect(backup().locator("[data-testid=bw-state-18]")).toHaveAttribute("aria-pressed", "true");
  await frame.getByTestId("bw-reset").click();
  await expect(backup()).toHaveAttribute("data-sweeps", "0");
  await expect(backup().getByTestId("bw-status")).toHaveText("V = 0 (no sweeps yet)");
  expect(Number(await backup().locator("[data-testid=bw-state-13]").getAttribute("data-value"))).toBe(0);
});

test("bandit: pulls by hand and by the strategy, reveal and compare show the kernel's numbers, equal to CPython's", async () => {
  await runNewCell(page, `from rlf.viz import BanditWidget\nh = BanditWidget("ucb", "bernoulli", means=${ARMS}, seed=0, compare_runs=50, compare_steps=200)\nh`);
  await expect(bandit()).toBeVisible({ timeout: 60_000 });
  const arms = frame.getByTestId("bd-arms");
  // Plotly came from the course site: the arms are a chart, not the off-site table
  await expect(arms.locator("[data-testid=bandit-panel-arms] .main-svg").first()).toBeVisible({ timeout: 30_000 });
  for (let k = 1; k <= 3; k++) {
    await arms.locator("[data-testid=bandit-pull-2]").click();
    await expect(arms).toHaveAttribute("data-t", String(k));
  }
  await frame.getByTestId("bd-agent10").click();
  await expect(arms).toHaveAttribute("data-t", "13");
  const ref = cpython(`h = BanditSession("ucb", "bernoulli", means=${ARMS}, seed=0)
for _ in range(3): h.pull(2)
for _ in range(10): out = h.pull(None)
p = out["payload"]
c = BanditComparison("bernoulli", 5, 50, 200, seed=0, means=${ARMS})
for sid in BANDIT_STRATEGIES: cmp = c.run(sid)
print(json.dumps({"counts": p["counts"], "estimates": p["estimates"], "summary": cmp["summary"]}))`);
  expect(await nums(arms, "data-counts")).toEqual(ref.counts);
  expect(await nums(arms, "data-estimates")).toEqual(ref.estimates);
  await frame.getByTestId("bd-reveal").check();
  await expect(bandit().getByTestId("bd-status")).toContainText("regret so far");
  await frame.getByTestId("bd-compare").click();
  for (const row of ref.summary) {
    await expect(frame.getByTestId(`bd-summary-${row.id}`)).toHaveAttribute("data-regret", String(row.final_regret), { timeout: 30_000 });
  }
  await expect(frame.getByTestId("bd-curves").getByTestId("learning-curve")).toBeVisible();
  const i = await runNewCell(page, "print(h.session.t, h.session.revealed, sorted(r['id'] for r in h.comparison['summary']))");
  expect(await cellText(page, i)).toBe("13 True ['boltzmann', 'eps', 'thompson', 'ucb']\n");
});

test("bandit: a new strategy starts again on the same arms; Play pulls in the background, Pause stops it", async () => {
  await frame.getByTestId("bd-strategy").selectOption("eps");
  await frame.getByTestId("bd-param").fill("0.25");
  await frame.getByTestId("bd-apply").click();
  const arms = frame.getByTestId("bd-arms");
  await expect(arms).toHaveAttribute("data-t", "0");
  await expect(bandit().getByTestId("bandit-title")).toContainText("eps-greedy(eps=0.25)");
  await frame.getByTestId("bd-play").click();
  await expect(frame.getByTestId("bd-play")).toHaveText("Pause");
  await expect.poll(async () => Number(await arms.getAttribute("data-t")), { timeout: 30_000 }).toBeGreaterThan(100);
  await frame.getByTestId("bd-play").click();
  await expect(frame.getByTestId("bd-play")).toHaveText("Play");
  await page.waitForTimeout(500);
  const t = Number(await arms.getAttribute("data-t"));
  await page.waitForTimeout(500);
  expect(Number(await arms.getAttribute("data-t"))).toBe(t);
  const ref = cpython(`h = BanditSession("eps", "bernoulli", means=${ARMS}, seed=0, param=0.25)
for _ in range(${t}): out = h.pull(None)
print(json.dumps({"counts": out["payload"]["counts"]}))`);
  expect(await nums(arms, "data-counts")).toEqual(ref.counts);
  // a bad parameter is refused with a message, and nothing changes
  await frame.getByTestId("bd-param").fill("-1");
  await frame.getByTestId("bd-apply").click();
  await expect(frame.getByTestId("bd-error")).toContainText("Not done:");
  expect(Number(await arms.getAttribute("data-t"))).toBe(t);
});

const CORRIDOR = `import numpy as np
def walk(seed=0, p=0.3):
    rng = np.random.default_rng(seed)
    while True:
        s, t = 0, 0
        while s < 3 and t < 500:
            s = s + 1 if rng.random() < p else max(s - 1, 0); t += 1
        yield {"return": -t, "p": p}
        p = min(0.9, p + 0.001)`;

test("learning curve: Play grows the curve live, the smoothing window is the kernel's running mean, Pause stops", async () => {
  await runNewCell(page, `${CORRIDOR}\nfrom rlf.viz import LearningCurveWidget\nc = LearningCurveWidget(lambda: walk(0), window=20, chunk=50, smooth=("return",), title="walk")\nc`);
  const widget = frame.locator("[data-testid=curve-widget]").last();
  await expect(widget).toBeVisible({ timeout: 60_000 });
  const chart = widget.getByTestId("lc-chart");
  const episodes = async () => Number(await widget.getAttribute("data-episodes"));
  await widget.getByTestId("lc-step").click();
  await expect.poll(episodes).toBe(50);
  await expect(chart.locator(".main-svg").first()).toBeVisible({ timeout: 30_000 }); // the site's Plotly
  const before = Number(await widget.getAttribute("data-updates"));
  await widget.getByTestId("lc-play").click();
  await expect(widget.getByTestId("lc-play")).toHaveText("Pause");
  await expect.poll(episodes, { timeout: 30_000 }).toBeGreaterThan(400);
  await widget.getByTestId("lc-play").click();
  await expect(widget.getByTestId("lc-play")).toHaveText("Play");
  expect(Number(await widget.getAttribute("data-updates")) - before).toBeGreaterThan(3); // redrawn while it ran
  await page.waitForTimeout(400);
  const n = await episodes();
  await page.waitForTimeout(400);
  expect(await episodes()).toBe(n);
  // the smoothing slider: the kernel recomputes the running mean with the new window
  const slider = widget.getByTestId("lc-window");
  await slider.focus();
  await slider.press("Home"); // window 1: the running mean is the last return itself
  await expect(chart).toHaveAttribute("data-window", "1");
  const ref = cpython(`import itertools\nfrom rlf.viz import running_mean\n${CORRIDOR}
r = [e["return"] for e in itertools.islice(walk(0), ${n})]
print(json.dumps({"w1": running_mean(r, 1)[-1], "w20": running_mean(r, 20)[-1]}))`);
  expect(Number(await chart.getAttribute("data-running-mean"))).toBe(ref.w1);
  await slider.press("ArrowRight"); // window 2, then back to 20 by the kernel's own API
  await expect(chart).toHaveAttribute("data-window", "2");
  const i = await runNewCell(page, "c.configure(window=20); print(c.n_episodes, c.recorder.window)");
  expect(await cellText(page, i)).toBe(`${n} 20\n`);
  await expect(chart).toHaveAttribute("data-window", "20");
  expect(Number(await chart.getAttribute("data-running-mean"))).toBeCloseTo(ref.w20, 6);
});

test("learning curve: a training loop in a cell streams its episodes into the view while the cell runs", async () => {
  await runNewCell(page, `from rlf.viz import LearningCurveWidget\nloop = LearningCurveWidget(title="a loop", smooth=("return",))\nloop`);
  const widget = frame.locator("[data-testid=curve-widget]").last();
  await expect(widget).toBeVisible({ timeout: 60_000 });
  // a cell that records 60 episodes, 0.05 s apart: the view must see some before it ends
  const run = runNewCell(page, "import time\nfor k in range(60):\n    loop.append(**{'return': float(k)})\n    t0 = time.time()\n    while time.time() - t0 < 0.05: pass\nloop.append(push=True, **{'return': 60.0})\nprint(loop.n_episodes)");
  const seen = [];
  for (let k = 0; k < 40 && seen.at(-1) !== 61; k++) {
    seen.push(Number(await widget.getAttribute("data-episodes")));
    await page.waitForTimeout(100);
  }
  const i = await run;
  expect(await cellText(page, i)).toBe("61\n");
  await expect(widget).toHaveAttribute("data-episodes", "61");
  expect(seen.some((v) => v > 0 && v < 61), `episodes seen while the cell ran: ${seen}`).toBe(true);
});

test("every widget is labelled and axe finds nothing serious in it", async () => {
  await page.frames().find((f) => f === frame).addScriptTag({ path: AXE });
  for (const testid of ["backup-widget", "bandit-widget", "curve-widget"]) {
    const violations = await frame.evaluate(async (id) => {
      const el = [...document.querySelectorAll(`[data-testid=${id}]`)].pop();
      const r = await window.axe.run(el, { resultTypes: ["violations"] });
      return r.violations.filter((v) => v.impact === "serious" || v.impact === "critical").map((v) => `${v.id}: ${v.nodes.map((n) => n.target.join(" ")).join("; ")}`);
    }, testid);
    expect(violations, testid).toEqual([]);
  }
});

test("the saved notebook keeps every widget's state: reopened, each view shows its last numbers", async () => {
  const last = async (testid, attr) => frame.locator(`[data-testid=${testid}]`).last().getAttribute(attr);
  const before = { sweeps: await last("backup-widget", "data-sweeps"), t: await last("bd-arms", "data-t"), episodes: await last("curve-widget", "data-episodes") };
  expect(Number(before.t)).toBeGreaterThan(0);
  expect(Number(before.episodes)).toBeGreaterThan(0);
  const views = await frame.evaluate(async () => {
    const panel = window.jupyterapp.shell.currentWidget;
    await panel.context.save();
    const state = panel.context.model.getMetadata("widgets")?.["application/vnd.jupyter.widget-state+json"]?.state ?? {};
    return Object.values(state).filter((m) => m.model_name === "AnyModel").map((m) => m.state._rlf_view).sort();
  });
  expect(views).toEqual(expect.arrayContaining(["backup", "bandit", "curve"]));
  await page.reload();
  await waitForNotebook(page);
  frame = notebookFrame(page);
  // no cell has run in the new kernel: the views come from the state saved in the notebook
  await expect(frame.locator("[data-testid=curve-widget]").last()).toBeVisible({ timeout: 60_000 });
  await expect.poll(() => last("backup-widget", "data-sweeps"), { timeout: 30_000 }).toBe(before.sweeps);
  await expect.poll(() => last("bd-arms", "data-t"), { timeout: 30_000 }).toBe(before.t);
  await expect.poll(() => last("curve-widget", "data-episodes"), { timeout: 30_000 }).toBe(before.episodes);
});
