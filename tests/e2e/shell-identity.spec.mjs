// One student id per course (issue 17): given once (front page, the first download, or the
// notebook's set_student cell), the lesson page writes it into every notebook's identity cell,
// the submission's metadata and its file name, so the grader reads one id from all three.
// A notebook that says another id is asked about at download. No Python is needed here.
import { readFileSync, readdirSync } from "node:fs";
import { join } from "node:path";
import { expect, test } from "@playwright/test";
import { identify } from "../../tools/grade.mjs";
import { ROOT, manifest, notebookFrame, waitForNotebook } from "./shell-helpers.mjs";

const { lessons } = manifest();
const graded = lessons.filter((l) => l.graded);
const [first, second] = [graded.find((l) => l.id.startsWith("02")), graded.find((l) => l.id.startsWith("09"))];
const masters = new Map(readdirSync(join(ROOT, "build", "grader")).filter((f) => f.endsWith(".master.json"))
  .map((f) => [f.replace(".master.json", ""), JSON.parse(readFileSync(join(ROOT, "build", "grader", f), "utf8"))]));

test.beforeEach(async ({ context }) => {
  await context.route("**/lite/static/pyodide/**", (route) => route.abort());
});

const identitySource = (page) => notebookFrame(page).evaluate(() => {
  const cells = window.jupyterapp.shell.currentWidget.content.model.cells;
  for (let i = 0; i < cells.length; i++) {
    const c = cells.get(i);
    if ((c.toJSON().metadata.rlf || {}).kind === "identity") return c.sharedModel.getSource();
  }
  return null;
});

const typeIdentity = (page, source) => notebookFrame(page).evaluate((source) => {
  const cells = window.jupyterapp.shell.currentWidget.content.model.cells;
  for (let i = 0; i < cells.length; i++) {
    const c = cells.get(i);
    if ((c.toJSON().metadata.rlf || {}).kind === "identity") c.sharedModel.setSource(source);
  }
}, source);

async function download(page, { answer } = {}) {
  const done = page.waitForEvent("download", { timeout: answer ? 30_000 : 10_000 });
  await page.getByRole("button", { name: "Download submission" }).click();
  if (answer) await answer();
  const d = await done;
  const text = readFileSync(await d.path(), "utf8");
  return { name: d.suggestedFilename(), text, nb: JSON.parse(text) };
}

// The front page saves the id s1112223; then `lesson` opens with it in its set_student cell.
async function openWithSavedId(page, lesson) {
  await page.goto("index.html");
  await page.getByLabel("Student id").fill("s1112223");
  await page.getByRole("button", { name: "Save id" }).click();
  await page.goto(`lesson.html?id=${lesson.id}`);
  await waitForNotebook(page);
  await expect.poll(() => identitySource(page)).toMatch(/^set_student\("s1112223"\)/);
}

function expectOneId(file, lessonId, student) {
  expect(file.name).toBe(`${student}__${lessonId}.ipynb`);
  expect(file.nb.metadata.rlf.student_id).toBe(student);
  const byName = identify(`subs/${file.name}`, file.text, masters, "filename");
  expect(byName).toEqual({ lesson: lessonId, student, identity: [] }); // no disagreement anywhere
  expect(identify(`subs/${file.name}`, file.text, masters, "metadata")).toEqual(byName);
}

test("an id saved on the front page fills every lesson's set_student cell, and the download uses it without asking", async ({ page }) => {
  await page.goto("index.html");
  // the top of the front page says the id and points to its field at the bottom (issue 33)
  const pointer = page.locator("#student-pointer");
  await expect(pointer).toContainText("Your student id: not set yet");
  expect((await pointer.boundingBox()).y).toBeLessThan((await page.locator("#contents").boundingBox()).y);
  await page.getByLabel("Student id").fill("s1112223");
  await page.getByRole("button", { name: "Save id" }).click();
  await expect(pointer).toContainText("Your student id: s1112223");
  await pointer.getByRole("link", { name: "set or change it" }).click();
  await expect(page.getByLabel("Student id")).toBeInViewport();
  for (const lesson of [first, second]) {
    await page.goto(`lesson.html?id=${lesson.id}`);
    await waitForNotebook(page);
    await expect.poll(() => identitySource(page)).toMatch(/^set_student\("s1112223"\)/);
    const file = await download(page); // no dialog: the id is known
    expectOneId(file, lesson.id, "s1112223");
    await expect(page.locator("#lesson-message")).toContainText("hand this file in");
  }
});

// A download while the autosave is still writing waits for it (site/src/shell/lesson-page.js,
// saveLive). Started beside it, JupyterLab's save saw the other save's newer time on the drive
// and asked "File Changed ... overwrite or revert?" instead, so no download came (the first test
// above, once in a loaded fresh-clone run, 2026-12-22). Here the drive holds every notebook save
// for 1.5 s after writing it, so the two saves overlap on every run.
test("a download while the autosave is still writing waits for it: no File Changed dialog", async ({ page }) => {
  await openWithSavedId(page, first);
  const frame = notebookFrame(page);
  // the autosave of the filled-in id has finished
  await expect.poll(() => frame.evaluate(() => window.jupyterapp.shell.currentWidget.context.model.dirty), { timeout: 30_000 }).toBe(false);
  await page.waitForTimeout(1000);
  await frame.evaluate(() => {
    const contents = window.jupyterapp.serviceManager.contents;
    const save = contents.save.bind(contents);
    window.rlfHeldSaves = 0;
    contents.save = async (path, options) => {
      const out = await save(path, options);
      if (options && options.type === "notebook") {
        window.rlfHeldSaves++;
        await new Promise((resolve) => setTimeout(resolve, 1500));
      }
      return out;
    };
    const cells = window.jupyterapp.shell.currentWidget.content.model.cells;
    for (let i = 0; i < cells.length; i++) {
      if (cells.get(i).type === "code") {
        cells.get(i).sharedModel.setSource(`${cells.get(i).sharedModel.getSource()}\n# edited while saving`);
        break;
      }
    }
  });
  await expect.poll(() => frame.evaluate(() => window.rlfHeldSaves), { intervals: [20] }).toBe(1); // the autosave is held
  const file = await download(page);
  expect(file.text).toContain("# edited while saving");
  expectOneId(file, first.id, "s1112223");
  await expect(frame.getByRole("dialog")).toHaveCount(0);
});

// (This test was retried once since 2026-12-18 for the same File Changed dialog: the race the
// test above pins down, fixed with it.)
test("a notebook that names another id is asked about at download, and the answer goes everywhere", async ({ page }) => {
  await openWithSavedId(page, first);
  await typeIdentity(page, 'set_student("s9998887")');
  const file = await download(page, {
    answer: async () => {
      const dialog = page.getByRole("dialog", { name: "Your student id" });
      await expect(dialog).toBeVisible();
      await expect(dialog).toContainText("s9998887");
      await expect(dialog).toContainText("s1112223");
      await expect(page.getByRole("textbox", { name: "Student id" })).toHaveValue("s9998887");
      await page.getByRole("button", { name: "Save and download" }).click();
    },
  });
  expectOneId(file, first.id, "s9998887");
  expect(await page.evaluate(() => localStorage.getItem("rlf.student/1"))).toBe("s9998887");
  // the other lesson now opens with the chosen id
  await page.goto(`lesson.html?id=${second.id}`);
  await waitForNotebook(page);
  await expect.poll(() => identitySource(page)).toMatch(/^set_student\("s9998887"\)/);
});

test("with no course id, the id typed in the notebook becomes the course's: no question, one id in the file", async ({ page }) => {
  await page.goto(`lesson.html?id=${first.id}`);
  await waitForNotebook(page);
  expect(await identitySource(page)).toContain('set_student("")'); // nothing to fill in
  await typeIdentity(page, 'set_student("s5550001")  # mine');
  const file = await download(page);
  expectOneId(file, first.id, "s5550001");
  await page.goto("index.html");
  await expect(page.getByLabel("Student id")).toHaveValue("s5550001");
});

// Issue 33: the page's own fill-in of the id is not the student's edit. Every graded lesson
// showed "Edited" and "You have edited this lesson" with nothing changed, and "Reset this cell"
// on the set_student cell blanked the id.
const saved = (page) => expect.poll(() => notebookFrame(page).evaluate(() => window.jupyterapp.shell.currentWidget.context.model.dirty), { timeout: 30_000 }).toBe(false);

test("the id the page fills in is no edit: no Edited badge, no panel, nothing in the differences", async ({ page }) => {
  await openWithSavedId(page, first);
  await saved(page);
  await page.reload(); // the filled-in copy is the stored one now
  await waitForNotebook(page);
  await expect.poll(() => identitySource(page)).toMatch(/^set_student\("s1112223"\)/);
  // (the page compares the copies before it opens the notebook)
  await expect(page.locator("#lesson-badge")).toBeHidden();
  await expect(page.locator("#update-panel")).toBeHidden();
});

test("a real edit shows Edited; Keep my version stays hidden; Reset this cell on set_student keeps the id", async ({ page }) => {
  await openWithSavedId(page, first);
  await typeIdentity(page, 'set_student("s1112223")  # your course id: the lesson page fills it in, change it on the front page\nprint("mine")');
  await saved(page);
  const badge = page.locator("#lesson-badge");
  await expect(badge).toHaveText("Edited");
  await badge.click();
  await expect(page.locator("#update-panel")).toBeVisible();
  await expect(page.getByRole("button", { name: "Keep my version" })).toBeHidden(); // only for a course update
  await page.getByRole("button", { name: "Show the differences" }).click();
  const cells = page.locator("#diff .diff-cell");
  await expect(cells).toHaveCount(1);
  await expect(cells.first()).toContainText('print("mine")');
  await cells.first().getByRole("button", { name: "Reset this cell to the course's" }).click();
  await expect(page.locator("#lesson-message")).toContainText("Cell reset");
  // the cell is the course's again, with the course's id in it, and the lesson is not "Edited"
  await expect.poll(() => identitySource(page)).toMatch(/^set_student\("s1112223"\)  # your course id/);
  expect(await identitySource(page)).not.toContain("mine");
  await expect(badge).toBeHidden();
});
