// rlf.viz.GridWorldWidget inside a real lesson notebook: JupyterLite's widget manager, anywidget
// and the course's Pyodide kernel. The view is driven as a student drives it (clicks, keys,
// sliders, paint) and every number it shows is checked against the same rlf calls in CPython
// (tabular runs are bit-for-bit the same in CPython and Pyodide).
import { execFileSync } from "node:child_process";
import { join } from "node:path";
import { expect, test } from "@playwright/test";
import { AXE, ROOT, cellText, manifest, notebookFrame, runNewCell, waitForKernelIdle, waitForNotebook } from "./shell-helpers.mjs";
import { venvPython } from "../../tools/venv.mjs";

const lesson = manifest().lessons[0];
const PY = venvPython();
test.describe.configure({ mode: "serial" });

// What GridWorldCore gives in CPython for a run history (and optional changes after it).
function cpython(script) {
  const code = `import json, sys\nsys.path.insert(0, ${JSON.stringify(join(ROOT, "py"))})\nfrom rlf.viz.widgets import GridWorldCore\n${script}`;
  return JSON.parse(execFileSync(PY, ["-c", code], { encoding: "utf8" }));
}

let page;
let frame;
// What a student would see in the console: a widget model that cannot be found, or anywidget's
// deprecation notice about our bundle's exports (the first seen on reopening 04c, issue 33).
const consoleProblems = [];
const widget = () => frame.locator("[data-testid=gridworld-widget]").last();
const episodes = async () => Number(await widget().getAttribute("data-episodes"));
const ack = async () => Number(await widget().getAttribute("data-ack"));

test.beforeAll(async ({ browser }) => {
  page = await browser.newPage();
  page.on("console", (m) => {
    if (m.type() === "error") console.log("[page error]", m.text());
    if (/model not found|anywidget\] Deprecation/i.test(m.text())) consoleProblems.push(m.text().slice(0, 200));
  });
  await page.goto(`lesson.html?id=${lesson.id}`);
  await waitForKernelIdle(page);
  await runNewCell(page, "from rlf.viz import GridWorldWidget\nw = GridWorldWidget(seed=7, chunk=200)\nw");
  frame = notebookFrame(page);
  await expect(widget()).toBeVisible({ timeout: 60_000 });
});
test.afterAll(async () => page.close());

test("train, step and click a state: the view shows the kernel's numbers, equal to CPython's", async () => {
  await expect(frame.getByTestId("gw-train")).toHaveText("Train 200 episodes");
  await frame.getByTestId("gw-train").click();
  await expect.poll(episodes).toBe(200);
  await frame.getByTestId("gw-train").click();
  await expect.poll(episodes).toBe(400);
  await frame.getByTestId("gw-step").click();
  await expect.poll(episodes).toBe(401);
  await widget().locator("[data-testid=q-cell-14]").click();
  const detail = frame.getByTestId("gw-detail-text");
  await expect(detail).toHaveAttribute("data-state", "14");
  const ref = cpython(`c = GridWorldCore(seed=7); c.replay([200, 200, 1]); d = c.select(14)
print(json.dumps({"q": d["q"], "target": d["target"], "steps": c.steps, "q_all": c.q.tolist()}))`);
  expect((await detail.getAttribute("data-q")).split(",").map(Number)).toEqual(ref.q);
  expect(Number(await detail.getAttribute("data-target"))).toBe(ref.target);
  expect(Math.max(...ref.q)).toBeGreaterThan(0.1); // it has learned something to show
  const greedy = ["left", "down", "right", "up"][ref.q.indexOf(Math.max(...ref.q))];
  await expect(detail).toContainText(`Optimality backup of Q(s14, ${greedy}) under the true model = ${ref.target.toFixed(3)}`);
  await expect(frame.getByTestId("gw-status")).toContainText(`401 episodes, ${ref.steps.toLocaleString("en-US")} steps`);
  // the heatmap's cells carry the same table
  for (const s of [0, 6, 10, 14]) {
    const q = (await widget().locator(`[data-testid=q-cell-${s}]`).getAttribute("data-q")).split(",").map(Number);
    expect(q.map((x) => x.toFixed(3))).toEqual(ref.q_all[s].map((x) => Number(x.toFixed(4)).toFixed(3)));
  }
  // and the backup diagram below it is the rlf.viz.backup payload of that state
  await expect(frame.getByTestId("gw-detail").getByTestId("backup-diagram")).toBeVisible();
});

test("a slider retrains on the same episodes; the keyboard selects states", async () => {
  // every slider spans the range the kernel takes (rlf.viz.widget_spec, declared once)
  const limits = cpython(`from rlf.viz.widget_spec import spec_payload\nprint(json.dumps(spec_payload("gridworld")["limits"]))`);
  for (const name of ["alpha", "epsilon", "gamma"]) {
    const el = frame.getByTestId(`gw-${name}`);
    expect(await Promise.all(["min", "max", "step"].map(async (k) => Number(await el.getAttribute(k))))).toEqual([limits[name].min, limits[name].max, limits[name].step]);
  }
  expect(limits.gamma.min).toBe(0); // the view's sliders used to start at 0.5
  const slider = frame.getByTestId("gw-alpha");
  await slider.focus();
  await slider.press("End"); // alpha = 1.0, one change event
  await expect(frame.getByTestId("gw-alpha-value")).toHaveText("1.00");
  const ref = cpython(`c = GridWorldCore(seed=7); c.replay([200, 200, 1]); c.configure(alpha=1.0); d = c.select(14)
print(json.dumps({"q": d["q"]}))`);
  await expect.poll(async () => (await frame.getByTestId("gw-detail-text").getAttribute("data-q")).split(",").map(Number)).toEqual(ref.q);
  expect(await episodes()).toBe(401);
  // and the algorithm: SARSA on the same episodes, with the same alpha
  await frame.getByTestId("gw-algorithm").selectOption("sarsa");
  const sarsa = cpython(`c = GridWorldCore(seed=7, alpha=1.0, algorithm="sarsa"); c.replay([200, 200, 1])
print(json.dumps({"q": c.select(14)["q"]}))`);
  await expect.poll(async () => (await frame.getByTestId("gw-detail-text").getAttribute("data-q")).split(",").map(Number)).toEqual(sarsa.q);
  await expect(widget().getByTestId("q-table-title")).toHaveText("Q-table after 401 episodes (sarsa)");
  // keyboard: focus the grid's active cell, move right, select with Enter
  await widget().locator("[data-testid=q-cell-14]").press("ArrowRight");
  await expect(widget().locator("[data-testid=q-cell-15]")).toBeFocused();
  await widget().locator("[data-testid=q-cell-15]").press("Enter");
  await expect(frame.getByTestId("gw-detail-text")).toHaveAttribute("data-state", "15");
  await expect(frame.getByTestId("gw-detail-text")).toContainText("State 15 ends the episode");
  await expect(widget().locator("[data-testid=q-cell-15]")).toHaveAttribute("aria-selected", "true");
});

test("painting a hole changes the kernel's env; bad paint is refused with a message", async () => {
  await frame.getByTestId("gw-tool-H").check();
  await widget().locator("[data-testid=q-cell-6]").click();
  await expect.poll(episodes).toBe(0);
  const i = await runNewCell(page, "print(w.core.desc, w.core.env.desc[1].tobytes().decode(), w.episodes)");
  expect(await cellText(page, i)).toBe("['SFFF', 'FHHH', 'FFFH', 'HFFG'] FHHH 0\n");
  await expect(widget().locator("[data-testid=q-cell-6]")).toHaveAttribute("data-terminal", "true");
  await widget().locator("[data-testid=q-cell-0]").click(); // the start cell
  await expect(frame.getByTestId("gw-error")).toHaveText("Not done: the start cell cannot be painted");
  await frame.getByTestId("gw-tool-inspect").check();
});

test("Play trains in the background with live updates, Pause stops it, the kernel still answers", async () => {
  const before = Number(await widget().getAttribute("data-updates"));
  await frame.getByTestId("gw-play").click();
  await expect(frame.getByTestId("gw-play")).toHaveText("Pause");
  await expect.poll(episodes, { timeout: 30_000 }).toBeGreaterThan(300);
  await frame.getByTestId("gw-play").click();
  await expect(frame.getByTestId("gw-play")).toHaveText("Play");
  const stopped = await episodes();
  const redraws = Number(await widget().getAttribute("data-updates")) - before;
  expect(redraws).toBeGreaterThan(3); // updates arrived while it trained, not only at the end
  await page.waitForTimeout(500);
  expect(await episodes()).toBe(stopped);
  const i = await runNewCell(page, "print(w.running, w.episodes == w.core.episodes, w.core.episodes)");
  expect(await cellText(page, i)).toBe(`False True ${stopped}\n`);
});

test("1,000 interactions later the kernel still answers at once", async () => {
  const start = await ack();
  await frame.evaluate(async (n) => {
    const root = [...document.querySelectorAll("[data-testid=gridworld-widget]")].pop();
    for (let k = 0; k < n; k++) {
      const want = Number(root.dataset.ack) + 1;
      root.querySelector(`[data-testid=q-cell-${k % 16}]`).dispatchEvent(new MouseEvent("click", { bubbles: true }));
      for (let t = 0; Number(root.dataset.ack) < want; t++) {
        if (t > 2000) throw new Error(`no answer to interaction ${k}`);
        await new Promise((r) => setTimeout(r, 5));
      }
    }
  }, 1000);
  expect(await ack()).toBe(start + 1000);
  const i = await runNewCell(page, "print(w.interactions, w.selected)");
  expect(await cellText(page, i)).toBe(`${start + 1000} ${(1000 - 1) % 16}\n`);
  const latencies = await frame.evaluate(() => [...document.querySelectorAll("[data-testid=gridworld-widget]")].pop().__rlfLatencies.slice(-1000));
  latencies.sort((a, b) => a - b);
  test.info().annotations.push({ type: "click-to-redraw (ms)", description: `median ${latencies[500].toFixed(1)}, p95 ${latencies[950].toFixed(1)}` });
});

test("the widget is labelled and axe finds nothing serious in it", async () => {
  await expect(widget()).toHaveAttribute("aria-label", "Tabular learning on a FrozenLake map");
  for (const name of ["alpha", "epsilon", "gamma"]) await expect(frame.getByTestId(`gw-${name}`)).toHaveAccessibleName(/\(/);
  await frame.locator("body").evaluate(() => null);
  await page.frames().find((f) => f === frame).addScriptTag({ path: AXE });
  const violations = await frame.evaluate(async () => {
    const el = [...document.querySelectorAll("[data-testid=gridworld-widget]")].pop();
    const r = await window.axe.run(el, { resultTypes: ["violations"] });
    return r.violations.filter((v) => v.impact === "serious" || v.impact === "critical").map((v) => `${v.id}: ${v.nodes.map((n) => n.target.join(" ")).join("; ")}`);
  });
  expect(violations).toEqual([]);
});

test("the saved notebook keeps the widget's state: reopened, it shows the last table, not a fallback", async () => {
  const before = await episodes();
  await frame.getByTestId("gw-train").click();
  await expect.poll(episodes).toBe(before + 200);
  const last = before + 200;
  const q14 = await widget().locator("[data-testid=q-cell-14]").getAttribute("data-q");
  const saved = await frame.evaluate(async () => {
    const panel = window.jupyterapp.shell.currentWidget;
    await panel.context.save();
    const state = panel.context.model.getMetadata("widgets")?.["application/vnd.jupyter.widget-state+json"]?.state ?? {};
    return Object.values(state).filter((m) => m.model_name === "AnyModel").map((m) => m.state.episodes);
  });
  expect(saved).toContain(last);
  await page.reload();
  await waitForNotebook(page);
  frame = notebookFrame(page);
  // no cell has run in this new kernel: the view is drawn from the state saved in the notebook
  await expect(widget()).toBeVisible({ timeout: 60_000 });
  await expect.poll(episodes, { timeout: 30_000 }).toBe(last);
  expect(await widget().locator("[data-testid=q-cell-14]").getAttribute("data-q")).toBe(q14);
  // its Python object is gone with the old kernel: a command says so instead of doing nothing
  await waitForKernelIdle(page);
  await frame.getByTestId("gw-train").click();
  await expect(frame.getByTestId("gw-error")).toContainText("No answer from Python", { timeout: 10_000 });
  expect(await episodes()).toBe(last);
  expect(consoleProblems).toEqual([]);
});
