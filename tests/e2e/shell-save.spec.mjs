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

// JupyterLab's "full" windowing kept the active cell, once scrolled off screen, at opacity 0 and
// height 0 with its content still overflowing onto the cells below: in 04c, after scrolling down
// to the import cell under "Graded check", a click on it selected cell 0 (issue 18). Each check
// here is that scenario: open the lesson (cell 0 active), scroll with the wheel in small steps
// until the target cell shows, click its text. Both tests fail against a copy of the site with
// windowingMode "full" (04c: "a click on cell 11 ... the point is on cell 0"; 12: cell 24, the
// same) and pass with "defer".
async function scrollToAndClick(page, lessonId, pick, arg) {
  await page.goto(`lesson.html?id=${lessonId}`);
  await waitForNotebook(page);
  const frame = notebookFrame(page);
  const target = await frame.evaluate(pick, arg);
  const box = await page.locator("#lesson-frame").boundingBox();
  const place = (i) => frame.evaluate((i) => {
    const w = window.jupyterapp.shell.currentWidget.content.widgets[i];
    const text = w.node.querySelector(".jp-InputArea-editor, .jp-MarkdownOutput") || w.node;
    const r = text.getBoundingClientRect();
    const shows = w.node.isConnected && getComputedStyle(w.node).opacity !== "0" && r.height > 0;
    return shows && r.top > 80 && r.top < innerHeight - 120 ? { x: r.left + 40, y: r.top + Math.min(r.height, 60) / 2 } : null;
  }, i);
  let at = null;
  for (let step = 0; step < 200 && !(at = await place(target)); step++) {
    await page.mouse.move(box.x + box.width / 2, box.y + box.height / 2);
    await page.mouse.wheel(0, 400);
    await page.waitForTimeout(200);
  }
  expect(at, `cell ${target} of ${lessonId} came into view`).not.toBeNull();
  // Deferred windowing renders cells as they come into view and swaps estimated heights for
  // real ones, so the page can still be moving for a while after the last wheel step on a
  // loaded machine (CI, stop 21: the click hit cell 62 but it was not selected). Click only
  // once the target stands still: the same place twice, 300 ms apart.
  for (let i = 0; i < 30; i++) {
    await page.waitForTimeout(300);
    const again = await place(target);
    if (again && Math.abs(again.x - at.x) < 1 && Math.abs(again.y - at.y) < 1) break;
    at = again || at;
  }
  const hit = await frame.evaluate(({ x, y }) => {
    const cell = document.elementFromPoint(x, y)?.closest(".jp-Cell");
    return cell ? window.jupyterapp.shell.currentWidget.content.widgets.findIndex((w) => w.node === cell) : null;
  }, at);
  await page.mouse.click(box.x + at.x, box.y + at.y);
  await expect.poll(() => frame.evaluate(() => window.jupyterapp.shell.currentWidget.content.activeCellIndex),
    { message: `${lessonId}: a click on cell ${target} selects it (the point is on cell ${hit})`, timeout: 10_000 }).toBe(target);
}

test("after scrolling lesson 04c to its import cell, a click selects that cell, not cell 0", async ({ page }) => {
  const id = lessons.find((l) => l.id.startsWith("04c")).id;
  await scrollToAndClick(page, id, () => {
    const cells = window.jupyterapp.shell.currentWidget.content.model.cells;
    for (let i = 0; i < cells.length; i++) if (cells.get(i).sharedModel.getSource().startsWith("from rlf.grading import")) return i;
    return -1;
  });
});

test("after scrolling the longest lesson, a click selects the cell under the pointer", async ({ page }) => {
  const cellsOf = (l) => JSON.parse(readFileSync(join(DIST, "lite", "files", l.path), "utf8")).cells.length;
  const longest = [...lessons].sort((a, b) => cellsOf(b) - cellsOf(a))[0];
  expect(cellsOf(longest)).toBeGreaterThan(100);
  for (const fraction of [0.2, 0.5, 0.85]) {
    await scrollToAndClick(page, longest.id, (f) => Math.floor(window.jupyterapp.shell.currentWidget.content.widgets.length * f), fraction);
  }
});
