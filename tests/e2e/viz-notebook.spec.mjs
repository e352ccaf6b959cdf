// The visualisers inside a real JupyterLite notebook: rlf.viz outputs render with the kernel's
// numbers, stream live during training, are keyboard reachable, and pass axe.
import { createRequire } from "node:module";
import { expect, test } from "@playwright/test";
import { runNotebook } from "../../tools/run-lessons.mjs";

const require = createRequire(import.meta.url);
const code = (source) => ({ cell_type: "code", metadata: {}, outputs: [], execution_count: null, source });
const notebook = (cells) => ({ nbformat: 4, nbformat_minor: 5, cells,
  metadata: { kernelspec: { name: "python", display_name: "Python (Pyodide)", language: "python" } } });

test("a Q-table heatmap drawn in the notebook shows the kernel's numbers and arrows", async ({ browser, baseURL }) => {
  const nb = notebook([
    code("import numpy as np, gymnasium as gym\nfrom rlf.viz import show_q_table\n"
      + "env = gym.make('FrozenLake-v1')\nq = np.round(np.arange(64).reshape(16, 4) / 64, 4)\n"
      + "print('VALUES', [float(q[s].max()) for s in range(16)])\nshow_q_table(q, env)"),
  ]);
  const r = await runNotebook(browser, baseURL, { name: "viz-q-table", notebook: nb }, {
    inspect: async (page) => {
      await page.locator('[data-rendered="q-table"]').waitFor({ timeout: 60_000 });
      const cells = await page.$$eval('[data-testid^="q-cell-text-"]', (els) => els.map((e) => e.textContent.trim()));
      const terminal = await page.$$eval('[data-testid^="q-cell-"][data-terminal="true"]', (els) => els.length);
      const arrows = await page.$$eval('[data-testid^="q-arrow-"]', (els) => els.map((e) => e.dataset.testid));
      await page.addScriptTag({ path: require.resolve("axe-core/axe.min.js") });
      const axe = await page.evaluate(async () => {
        const res = await window.axe.run(document.querySelector(".rlf-viz"), { resultTypes: ["violations"] });
        return res.violations.filter((v) => ["serious", "critical"].includes(v.impact)).map((v) => v.id);
      });
      await page.locator('.rlf-viz [tabindex="0"]').first().focus();
      const focused = await page.evaluate(() => document.activeElement.closest(".rlf-viz") !== null);
      return { cells, terminal, arrows, axe, focused };
    },
  });
  expect(r.ok, JSON.stringify(r.error)).toBe(true);
  const values = JSON.parse(/VALUES (\[.*\])/.exec(r.cells[0].text)[1]);
  // Cell s shows max_a q[s, a] (FrozenLake: holes 5, 7, 11, 12 and goal 15 are terminal).
  const { cells, terminal, arrows, axe, focused } = r.inspected;
  expect(cells.length).toBe(16);
  for (const s of [0, 1, 2, 3, 4, 6, 8, 9, 10, 13, 14]) expect(Number(cells[s])).toBeCloseTo(values[s], 2);
  expect(terminal).toBe(5);
  for (const s of [5, 7, 11, 12, 15]) expect(arrows.filter((a) => a.startsWith(`q-arrow-${s}-`))).toEqual([]);
  expect(arrows).toContain("q-arrow-0-3"); // q rises with the action index: "up" is greedy everywhere
  expect(axe).toEqual([]);
  expect(focused).toBe(true);
});

test("a live learning curve grows while a training loop runs", async ({ browser, baseURL }) => {
  const nb = notebook([
    code("from rlf.viz import LiveView\nimport time\nview = LiveView(every=5, title='demo')\n"
      + "start = time.time() * 1000\n"
      + "for ep in range(120):\n    view.log(**{'return': float(ep % 7), 'epsilon': 1 / (ep + 1)})\n    time.sleep(0.05)\n"
      + "end = time.time() * 1000\nview.close(png=False)\nprint('WINDOW', int(start), int(end))"),
  ]);
  const r = await runNotebook(browser, baseURL, { name: "viz-live", notebook: nb }, {
    inspect: async (page) => {
      await page.locator('[data-rendered="learning-curve"]').waitFor({ timeout: 60_000 });
      const count = await page.$eval('[data-testid="lc-count-return"]', (e) => e.textContent.trim());
      return { count, log: await page.evaluate(() => globalThis.__rlfVizLog) };
    },
  });
  expect(r.ok, JSON.stringify(r.error)).toBe(true);
  const [start, end] = /WINDOW (\d+) (\d+)/.exec(r.cells[0].text).slice(1).map(Number);
  // 120 episodes over ~6 s, one push every 5 (24 pushes): the first full payload, then deltas
  // drawn while the loop still runs (the first draw loads plotly once, stalling the page briefly).
  // How many of the 24 are drawn before the loop ends depends on the machine's load (12+ when
  // quiet, 9 on a 2-core machine at load ~15); what must hold is that the curve grows live, in
  // several steps, not once at the end, and that every point arrives.
  const during = r.inspected.log.filter((e) => e.t >= start && e.t <= end);
  expect(during.length).toBeGreaterThanOrEqual(6);
  expect(during.filter((e) => e.schema === "rlf.viz.learning-curve-delta/1").length).toBeGreaterThanOrEqual(5);
  expect(r.inspected.count).toContain("120");
});
