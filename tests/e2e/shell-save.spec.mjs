// A student's work is never lost (issue 18): edits are saved continuously, so a reload right
// after typing, or a crashed tab, keeps them; no "Leave site?" prompt. And clicks land on the
// cell under the pointer after scrolling (JupyterLab's windowing, lite/overrides.json).
// No Python is needed here: Pyodide is kept from booting.
import { readFileSync } from "node:fs";
import { join } from "node:path";
import { expect, test } from "@playwright/test";
import { DIST, cellSources, manifest, notebookFrame, waitForNotebook } from "./shell-helpers.mjs";

const { lessons } = manifest();
const lesson = lessons[0];

test.beforeEach(async ({ context }) => {
  if (process.env.RUN) return;
  await context.route("**/lite/static/pyodide/**", (route) => route.abort());
});

async function firstCodeCell(page) {
  return notebookFrame(page).evaluate(() => {
    const cells = window.jupyterapp.shell.currentWidget.content.model.cells;
    for (let i = 0; i < cells.length; i++) if (cells.get(i).type === "code") return i;
    return -1;
  });
}

// Type into cell `index` through its editor, as a student would.
async function typeInto(page, index, text) {
  const cell = page.frameLocator("#lesson-frame").locator(".jp-Notebook .jp-Cell").nth(index);
  await cell.locator(".cm-content").click();
  await page.keyboard.press("Control+End");
  await page.keyboard.type(text);
}

test("an edit survives a reload straight after typing, and a crashed tab, with no Leave-site prompt", async ({ page, context, browser }) => {
  const dialogs = [];
  page.on("dialog", (d) => {
    dialogs.push(d.type());
    d.accept();
  });
  await page.goto(`lesson.html?id=${lesson.id}`);
  await waitForNotebook(page);
  const index = await firstCodeCell(page);
  expect(index).toBeGreaterThanOrEqual(0);

  // 1. reload immediately (no wait for the debounced save: the page-hide path must keep it)
  await typeInto(page, index, "\n# typed-before-reload");
  await page.reload();
  await waitForNotebook(page);
  expect((await cellSources(page))[index]).toContain("# typed-before-reload");
  expect(dialogs).toEqual([]);

  // 2. the tab's process dies about a second after the last keystroke
  await typeInto(page, index, "\n# typed-before-crash");
  await page.waitForTimeout(1200);
  const cdp = await context.newCDPSession(page);
  const crashed = page.waitForEvent("crash");
  cdp.send("Page.crash").catch(() => {});
  await crashed;
  const again = await context.newPage();
  await again.goto(`lesson.html?id=${lesson.id}`);
  await waitForNotebook(again);
  const sources = await cellSources(again);
  expect(sources[index]).toContain("# typed-before-reload");
  expect(sources[index]).toContain("# typed-before-crash");
  await again.close();

  // 3. one record of the course: the export carries this work and the student id, and a new
  // browser that imports it opens the lesson with the work in it
  const front = await context.newPage();
  await front.goto("index.html");
  await front.getByLabel("Student id").fill("s1234567");
  await front.getByRole("button", { name: "Save id" }).click();
  const download = front.waitForEvent("download");
  await front.getByRole("button", { name: /Export/ }).click();
  const file = await (await download).path();
  await expect(front.locator("#progress-message")).toContainText("with your copy of 1 lesson");
  const exported = JSON.parse(readFileSync(file, "utf8"));
  expect(exported.student_id).toBe("s1234567");
  expect([].concat(exported.notebooks[lesson.path].cells[index].source).join("")).toContain("# typed-before-crash");
  await front.close();

  const fresh = await browser.newContext();
  await fresh.route("**/lite/static/pyodide/**", (route) => route.abort());
  const other = await fresh.newPage();
  await other.goto("index.html");
  await other.locator("#progress-import").setInputFiles(file);
  await expect(other.locator("#progress-message")).toContainText("your copy of 1 lesson, student id s1234567");
  await expect(other.getByLabel("Student id")).toHaveValue("s1234567");
  await other.goto(`lesson.html?id=${lesson.id}`);
  await waitForNotebook(other);
  expect((await cellSources(other))[index]).toContain("# typed-before-crash");
  await fresh.close();
});

test("after scrolling the longest lesson, a click makes the cell under the pointer the active one", async ({ page }) => {
  const cellsOf = (l) => JSON.parse(readFileSync(join(DIST, "lite", "files", l.path), "utf8")).cells.length;
  const longest = process.env.L ? lessons.find((l) => l.id.startsWith(process.env.L)) : [...lessons].sort((a, b) => cellsOf(b) - cellsOf(a))[0];
  await page.goto(`lesson.html?id=${longest.id}`);
  await waitForNotebook(page);
  if (process.env.RUN) await notebookFrame(page).evaluate(() => window.jupyterapp.commands.execute("notebook:run-all-cells"));
  const frame = page.frameLocator("#lesson-frame");
  const count = await notebookFrame(page).evaluate(() => window.jupyterapp.shell.currentWidget.content.model.cells.length);
  expect(count).toBeGreaterThan(10);
  const box = await page.locator("#lesson-frame").boundingBox();
  for (let step = 0; step < 4; step++) {
    // scroll as a student does, with the wheel over the notebook
    await page.mouse.move(box.x + box.width / 2, box.y + box.height / 2);
    await page.mouse.wheel(0, 1500 + 700 * step);
    await page.waitForTimeout(400);
    // the cell that shows (not windowed away) across the middle of the frame
    const target = await notebookFrame(page).evaluate(() => {
      const mid = innerHeight / 2;
      const widgets = window.jupyterapp.shell.currentWidget.content.widgets;
      const index = widgets.findIndex((w) => {
        const r = w.node.getBoundingClientRect();
        return r.height > 0 && r.top <= mid && r.bottom > mid && getComputedStyle(w.node).opacity !== "0" && w.node.isConnected;
      });
      if (index < 0) return null;
      return { index, x: widgets[index].node.getBoundingClientRect().left + 80, y: mid };
    });
    expect(target, "a cell shows in the middle of the notebook").not.toBeNull();
    await page.mouse.click(box.x + target.x, box.y + target.y);
    await expect.poll(() => notebookFrame(page).evaluate(() => window.jupyterapp.shell.currentWidget.content.activeCellIndex)).toBe(target.index);
  }
});
