// The course shell without Python: the contents, search, lesson navigation, progress that
// survives a reload (export / import / reset), and axe-core on both pages.
import { readFileSync } from "node:fs";
import { expect, test } from "@playwright/test";
import { manifest, seriousA11yViolations } from "./shell-helpers.mjs";

const { lessons } = manifest();

// These tests do not need Python: keep Pyodide from booting in the lesson iframe.
test.beforeEach(async ({ context }) => {
  await context.route("**/lite/static/pyodide/**", (route) => route.abort());
});

test("the contents list every lesson in order with time and Bloom level, each opening its lesson page", async ({ page }) => {
  await page.goto("index.html");
  const items = page.locator("#lessons li");
  await expect(items).toHaveCount(lessons.length);
  expect(await items.evaluateAll((lis) => lis.map((li) => li.dataset.lesson))).toEqual(lessons.map((l) => l.id));
  for (const l of lessons.slice(0, 3)) {
    const li = page.locator(`li[data-lesson="${l.id}"]`);
    await expect(li.locator("a")).toHaveAttribute("href", `./lesson.html?id=${encodeURIComponent(l.id)}`);
    if (l.minutes) await expect(li.locator(".facts")).toContainText(`${l.minutes} min`);
    if (l.bloom) await expect(li.locator(".facts")).toContainText(l.bloom);
  }
  // the built playgrounds are linked (a slot whose page is missing stays hidden instead)
  await expect(page.locator("#playgrounds")).toBeVisible();
  await expect(page.locator("#playgrounds a")).toHaveCount(3);
});

test("search narrows the contents by title and section", async ({ page }) => {
  await page.goto("index.html");
  await expect(page.locator("#lessons li")).toHaveCount(lessons.length);
  const target = lessons[lessons.length - 1];
  const word = target.title.split(/[^A-Za-z]+/).filter((w) => w.length > 4).pop();
  await page.getByLabel("Search the lessons").fill(word);
  const visible = page.locator("#lessons li:not([hidden])");
  await expect(visible.first()).toHaveAttribute("data-lesson", target.id);
  await expect(page.locator("#lesson-status")).toContainText("match");
  await page.getByLabel("Search the lessons").fill("zzzzqqq");
  await expect(visible).toHaveCount(0);
  await page.getByLabel("Search the lessons").fill("");
  await expect(visible).toHaveCount(lessons.length);
});

test("previous / next / contents navigation, by mouse and keyboard", async ({ page }) => {
  test.skip(lessons.length < 3, "needs three lessons");
  const [a, b, c] = lessons;
  await page.goto(`lesson.html?id=${b.id}`);
  await expect(page.locator("#lesson-title")).toContainText(b.title.replace(/^[\d.]+\s*/, ""));
  await expect(page.locator("#nav-prev")).toHaveAttribute("href", `./lesson.html?id=${a.id}`);
  await expect(page.locator("#nav-next")).toHaveAttribute("href", `./lesson.html?id=${c.id}`);
  await expect(page.locator("#lesson-frame")).toHaveAttribute("src", `./lite/notebooks/index.html?path=${encodeURIComponent(b.path)}`);
  await page.locator("#nav-next").focus();
  await page.keyboard.press("Enter");
  await expect(page).toHaveURL(new RegExp(`lesson\\.html\\?id=${c.id}$`));
  await page.locator("#nav-prev").waitFor();
  await page.keyboard.press("Alt+Shift+ArrowLeft");
  await expect(page).toHaveURL(new RegExp(`lesson\\.html\\?id=${b.id}$`));
  await page.locator("#nav-contents").click();
  await expect(page).toHaveURL(/index\.html#contents$/);
  // the first lesson has no previous one
  await page.goto(`lesson.html?id=${a.id}`);
  await expect(page.locator("#nav-next")).toBeVisible();
  await expect(page.locator("#nav-prev")).toBeHidden();
  await page.goto("lesson.html?id=no-such-lesson");
  await expect(page.locator("#lesson-title")).toHaveText("No such lesson");
});

test("progress reported by a lesson persists across reloads, exports, resets with confirmation and imports", async ({ page }) => {
  const l = lessons[0];
  await page.goto(`lesson.html?id=${l.id}`);
  await expect(page.locator("#lesson-frame")).toHaveAttribute("src", /notebooks/);
  // a playground or a JavaScript output reports over the BroadcastChannel
  await page.evaluate((lesson) => {
    const ch = new BroadcastChannel("rlf-progress");
    ch.postMessage({ schema: "rlf.progress/1", type: "attempt", lesson, exercise: "s1-a1", status: "incorrect", points: 0, max_points: 1 });
    ch.postMessage({ schema: "rlf.progress/1", type: "attempt", lesson, exercise: "s1-a1", status: "correct", points: 1, max_points: 1 });
    ch.postMessage({ schema: "rlf.progress/1", type: "attempt", lesson, exercise: "s1-a2", status: "partial", points: 1, max_points: 2 });
    ch.close();
  }, l.id);
  await page.goto("index.html");
  const row = page.locator(`li[data-lesson="${l.id}"] .lesson-progress`);
  await expect(row).toHaveText("— 1 of 2 passed, 1 tried");
  await page.reload();
  await expect(row).toHaveText("— 1 of 2 passed, 1 tried");
  // overall: every exercise the course lists, plus the one tried here that no lesson lists
  const listed = new Set(lessons.flatMap((x) => (x.exercises || []).map((e) => `${x.id}/${e}`)));
  const total = new Set([...listed, `${l.id}/s1-a1`, `${l.id}/s1-a2`]).size;
  await expect(page.locator("#progress-summary")).toContainText(`1 exercise passed of ${total}`);

  const download = page.waitForEvent("download");
  await page.getByRole("button", { name: "Export progress" }).click();
  const file = await (await download).path();
  const exported = JSON.parse(readFileSync(file, "utf8"));
  expect(exported.schema).toBe("rlf.progress-export/1");
  expect(exported.progress.exercises[`${l.id}/s1-a1`]).toMatchObject({ attempts: 2, passed: true });

  // reset asks first; cancelling keeps everything
  await page.getByRole("button", { name: "Reset progress…" }).click();
  await page.locator("#confirm-reset").getByRole("button", { name: "Cancel" }).click();
  await expect(row).toHaveText("— 1 of 2 passed, 1 tried");
  await page.getByRole("button", { name: "Reset progress…" }).click();
  await page.locator("#confirm-reset-yes").click();
  // after a reset only what the course lists is left, none of it passed
  const fresh = (l.exercises || []).length ? `— 0 of ${l.exercises.length} passed` : "";
  await expect(row).toHaveText(fresh);
  await page.reload();
  await expect(row).toHaveText(fresh);

  await page.locator("#progress-import").setInputFiles(file);
  await expect(page.locator("#progress-message")).toContainText("Imported 2 exercise records");
  await expect(row).toHaveText("— 1 of 2 passed, 1 tried");
  await page.reload();
  await expect(row).toHaveText("— 1 of 2 passed, 1 tried");
});

test("axe-core: no serious or critical violation on the front page or the lesson page", async ({ page }) => {
  await page.goto("index.html");
  await expect(page.locator("#lessons li")).toHaveCount(lessons.length);
  expect(await seriousA11yViolations(page)).toEqual([]);
  await page.goto(`lesson.html?id=${lessons[0].id}`);
  await expect(page.locator("#lesson-title")).not.toHaveText("Lesson");
  expect(await seriousA11yViolations(page)).toEqual([]);
});
