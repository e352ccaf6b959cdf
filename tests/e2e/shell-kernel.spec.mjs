// The lesson page with Python running: the Stop control (cooperative via rlf.runtime's flag,
// then a kernel restart as the last resort), progress reported by formative checks, and the
// one-click submission with the student id in its metadata.
import { copyFileSync, mkdirSync, mkdtempSync, readFileSync, readdirSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";
import { expect, test } from "@playwright/test";
import { identify, runGradeCli } from "../../tools/grade.mjs";
import { cellText, manifest, runNewCell, waitForKernelIdle } from "./shell-helpers.mjs";

const lesson = manifest().lessons[0];
test.describe.configure({ mode: "serial" });

let page;
test.beforeAll(async ({ browser }) => {
  page = await browser.newPage();
  await page.goto(`lesson.html?id=${lesson.id}`);
  await waitForKernelIdle(page);
});
test.afterAll(async () => page.close());

test("Stop ends a loop that checks stop_requested() cooperatively within a few seconds, keeping the kernel", async () => {
  const index = await runNewCell(page, [
    "from rlf.runtime import stop_requested",
    "kept = 'still here'",
    "n = 0",
    "print('looping', flush=True)",
    "while not stop_requested():",
    "    n += 1",
    "print(f'stopped cooperatively after {n} iterations')",
  ].join("\n"), { wait: false });
  await expect(page.locator("#kernel-status")).toHaveAttribute("data-status", "busy");
  // importing rlf loads its wheel (and numpy) first: wait until the loop itself runs
  await expect.poll(() => cellText(page, index), { timeout: 60_000 }).toContain("looping");
  await page.waitForTimeout(1000); // let it spin
  const t0 = Date.now();
  await page.getByRole("button", { name: /Stop/ }).click();
  // how long it took is a figure (annotated below, and in the bench), not a pass/fail: on a loaded
  // machine it took 4.5-5.9 s; what must hold is that it stopped by itself, keeping the kernel
  await expect(page.locator("#kernel-status")).toHaveAttribute("data-status", "idle", { timeout: 20_000 });
  const seconds = (Date.now() - t0) / 1000;
  await expect(page.locator("#lesson-message")).toContainText("Stopped");
  await expect(page.locator("#lesson-alert")).toBeHidden();
  expect(await cellText(page, index)).toMatch(/stopped cooperatively after \d+ iterations/);
  // the same Python process: variables survive, and a new loop does not inherit the old Stop
  const after = await runNewCell(page, "from rlf.runtime import stop_requested\nprint(kept, n > 0, stop_requested())");
  expect(await cellText(page, after)).toBe("still here True False\n");
  test.info().annotations.push({ type: "stop latency (cooperative)", description: `${seconds.toFixed(2)} s` });
});

test("Stop ends a plain endless loop by restarting Python, and says what was lost", async () => {
  const index = await runNewCell(page, "lost = 42\nprint('looping', flush=True)\nwhile True:\n    pass", { wait: false });
  await expect.poll(() => cellText(page, index), { timeout: 60_000 }).toContain("looping");
  const t0 = Date.now();
  await page.getByRole("button", { name: /Stop/ }).click();
  const alert = page.getByRole("alert");
  await expect(alert).toContainText("Python was restarted", { timeout: 30_000 }); // after the 8 s grace
  await expect(alert).toContainText("Lost: every variable");
  const seconds = (Date.now() - t0) / 1000;
  await waitForKernelIdle(page);
  const check = await runNewCell(page, "print('lost' in globals())");
  expect(await cellText(page, check)).toBe("False\n");
  test.info().annotations.push({ type: "stop latency (restart decided)", description: `${seconds.toFixed(2)} s` });
});

test("formative checks report attempts: the rlf progress MIME output and rlf.grading's HTML", async () => {
  await runNewCell(page, [
    "from IPython.display import display, HTML",
    "display({'application/vnd.rlf.progress+json': {'schema': 'rlf.progress/1', 'type': 'attempt', 'exercise': 's1-z1',",
    "         'status': 'correct', 'points': 1, 'max_points': 1}, 'text/plain': 'checked'}, raw=True)",
    "from rlf.grading.results import CheckResult",
    "display(HTML(CheckResult('s1-z2', 'numeric', 0.5, 2, 'partial', ['close']).html()))",
  ].join("\n"));
  const stored = await page.waitForFunction((id) => {
    const p = JSON.parse(localStorage.getItem("rlf.progress/1") || "{}");
    const ex = p.exercises || {};
    return ex[`${id}/s1-z1`] && ex[`${id}/s1-z2`] ? ex : null;
  }, lesson.id);
  const ex = await stored.jsonValue();
  expect(ex[`${lesson.id}/s1-z1`]).toMatchObject({ passed: true, attempts: 1 });
  expect(ex[`${lesson.id}/s1-z2`]).toMatchObject({ passed: false, status: "partial", best: 0.5, max_points: 2 });
});

test("Download submission asks for the student id once and puts it in metadata.rlf.student_id", async () => {
  let download = page.waitForEvent("download");
  await page.getByRole("button", { name: "Download submission" }).click();
  await page.getByRole("textbox", { name: "Student id" }).fill("s7654321");
  await page.getByRole("button", { name: "Save and download" }).click();
  let nb = JSON.parse(readFileSync(await (await download).path(), "utf8"));
  const name = (await download).suggestedFilename();
  expect(name).toBe(`s7654321__${lesson.id}.ipynb`); // the grader's convention (tools/submission-id.mjs)
  const saved = await (await download).path();
  expect(nb.metadata.rlf).toMatchObject({ student_id: "s7654321", lesson_id: lesson.id });
  expect(nb.metadata.rlf.content_hash).toMatch(/^[0-9a-f]{64}$/);
  expect(nb.cells.some((c) => [].concat(c.source).join("").includes("print('lost' in globals())"))).toBe(true);
  // second time: one click, no question
  download = page.waitForEvent("download");
  await page.getByRole("button", { name: "Download submission" }).click();
  nb = JSON.parse(readFileSync(await (await download).path(), "utf8"));
  expect(nb.metadata.rlf.student_id).toBe("s7654321");

  // the grader reads the same student from the file name and from the metadata, with no problem
  const root = join(import.meta.dirname, "..", "..");
  const masters = new Map(readdirSync(join(root, "build", "grader")).filter((f) => f.endsWith(".master.json"))
    .map((f) => [f.replace(".master.json", ""), JSON.parse(readFileSync(join(root, "build", "grader", f), "utf8"))]));
  const text = readFileSync(saved, "utf8");
  const byName = identify(`subs/${name}`, text, masters, "filename");
  expect(byName).toEqual({ lesson: lesson.id, student: "s7654321", identity: [] });
  expect(identify(`subs/${name}`, text, masters, "metadata")).toEqual(byName);
  if (!masters.has(lesson.id)) return;
  // and grades it as that student: nothing in the errors column
  test.setTimeout(5 * 60_000);
  const dir = mkdtempSync(join(tmpdir(), "rlf-download-"));
  mkdirSync(join(dir, "subs"));
  copyFileSync(saved, join(dir, "subs", name));
  expect(await runGradeCli([join(dir, "subs"), "--out", join(dir, "out"), "--student-from", "filename", "--jobs", "1"])).toBe(0);
  const rows = JSON.parse(readFileSync(join(dir, "out", "gradebook.json"), "utf8")).rows;
  expect(rows.length).toBeGreaterThan(0);
  for (const row of rows) expect(row).toMatchObject({ student: "s7654321", errors: "" });
});
