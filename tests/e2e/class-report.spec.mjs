// The class report (grades/report.html, tools/class_report.py) as an instructor opens it: from
// file://, with no network, at desktop and phone widths: the exercise that most needs attention
// first, its numbers as computed, the charts drawn by the inlined Plotly, no serious or critical
// axe finding, nothing clipped sideways at 390 px.
import { spawnSync } from "node:child_process";
import { mkdtempSync, readFileSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";
import { pathToFileURL } from "node:url";
import { expect, test } from "@playwright/test";
import { ROOT, seriousA11yViolations } from "./shell-helpers.mjs";
import { venvPython } from "../../tools/venv.mjs";

// A made-up class of 12 (tests/py/test_class_report.py checks the statistics by hand).
const MAKE = String.raw`
import sys
sys.path[:0] = ["tools", "py"]
from class_report import write_class_report
from rlf.grading.results import CheckResult, GradeReport
reps = []
for i in range(12):
    strong = i < 6
    reps.append(GradeReport("04c-q-learning", f"student-{i:02d}", [
        CheckResult("s43-a1", "mcq", 1.0 if strong else 0.0, 1.0, "correct" if strong else "incorrect",
                    details={} if strong else {"answer": ["Q-learning is on-policy"]}),
        CheckResult("s43-b1", "numeric", 1.0 if i % 3 else 0.0, 1.0, "correct" if i % 3 else "incorrect",
                    details={"answer": 0.009 if i % 3 == 0 else 0.09}),
        CheckResult("s43-b2", "numeric", 0.0 if strong else 1.0, 1.0, "incorrect" if strong else "correct"),
        CheckResult("s43-r1", "rubric", 2.0 if i < 9 else 0.0, 2.0, "correct" if i < 9 else "manual"),
    ]))
    if i < 10:
        reps.append(GradeReport("09-gate-corner", f"student-{i:02d}", [
            CheckResult("s9-a1", "mcq", 1.0 if i < 7 else 0.0, 1.0, "correct" if i < 7 else "unanswered")]))
print(write_class_report(reps, sys.argv[1]))
`;

test("the class report opens from file:// with no network, worst exercise first, charts drawn, accessible, fits a phone", async ({ browser }) => {
  const dir = mkdtempSync(join(tmpdir(), "rlf-report-"));
  const made = spawnSync(venvPython(), ["-c", MAKE, dir], { cwd: ROOT, encoding: "utf8" });
  expect(made.status, made.stderr).toBe(0);
  const file = join(dir, "report.html");
  const stats = JSON.parse(readFileSync(join(dir, "report.json"), "utf8"));
  for (const width of [1280, 390]) {
    const context = await browser.newContext({ viewport: { width, height: 900 } });
    const outside = [];
    await context.route(/^(https?|wss?):/, (route) => { outside.push(route.request().url()); return route.abort(); });
    const page = await context.newPage();
    await page.goto(pathToFileURL(file).href);
    // the first row is the rubric with answers to mark, the second the exercise the weak students got right
    const rows = page.getByRole("region", { name: "exercises table, scrolls sideways" }).locator("tbody tr");
    await expect(rows.nth(0).locator("th")).toHaveText("s43-r1");
    await expect(rows.nth(0)).toContainText("3 answers to mark");
    await expect(rows.nth(1).locator("th")).toHaveText("s43-b2");
    await expect(rows.nth(1)).toContainText("negative discrimination");
    const b1 = page.locator("tr", { has: page.locator("th", { hasText: /^s43-b1$/ }) });
    await expect(b1).toContainText("67%"); // 8 of 12 right
    await expect(b1).toContainText("0.009 (4)");
    // Plotly drew one bar chart per lesson, with the counts of the table
    await expect(page.locator(".chart .main-svg").first()).toBeVisible();
    expect(await page.locator(".chart").count()).toBe(stats.lessons.length);
    expect(await page.locator(".chart g.point").count()).toBeGreaterThan(0);
    await expect(page.locator('[aria-label^="04c-q-learning: 12 students"]')).toHaveCount(1);
    await expect(page.getByRole("region", { name: "students table, scrolls sideways" }).locator("tbody tr").first().locator("th")).toHaveText(/student-1[01]/); // missing 09 first
    expect(await seriousA11yViolations(page)).toEqual([]);
    // nothing wider than the page but the tables' own scroll boxes
    const sideways = await page.evaluate(() => document.documentElement.scrollWidth - window.innerWidth);
    expect(sideways).toBeLessThanOrEqual(0);
    await page.screenshot({ path: test.info().outputPath(`report-${width}.png`), fullPage: true });
    expect(outside).toEqual([]);
    await context.close();
  }
});
