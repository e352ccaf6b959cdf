// Every built lesson runs top to bottom in the real JupyterLite UI, with every request that
// leaves the site blocked and recorded. Timings go to reports/lesson-timings.json.
import { mkdirSync, writeFileSync } from "node:fs";
import { join } from "node:path";
import { expect, test } from "@playwright/test";
import { builtLessons, formatFailure, openWarmProfile, runNotebook } from "../../tools/run-lessons.mjs";
import { AXE } from "./shell-helpers.mjs";

const REPORTS = join(import.meta.dirname, "..", "..", "reports");
const timings = {};

// One browser profile per worker (tools/run-lessons.mjs, openWarmProfile): each lesson starts with
// the site's storage empty and its own kernel, but with the HTTP and code caches of the lessons
// before it, as on a student's later visits; 2.4 CPU-s less per lesson than a fresh context (7
// short lessons, 110 against 93 CPU-s, 2 cores, 2026-12-22). First visits are shell-offline's.
let profile = null;
const warm = async (baseURL) => (profile ??= await openWarmProfile(baseURL));

test.afterAll(async () => {
  mkdirSync(REPORTS, { recursive: true });
  writeFileSync(join(REPORTS, `lesson-timings-${process.pid}.json`), JSON.stringify(timings, null, 1));
  await profile?.close();
  profile = null;
});

// The lessons run on both Playwright workers (each test opens its own context), the ones that
// train for minutes first: run in file order on one worker, this file was the suite's long pole
// (fresh-clone run of 173cc91: the other worker idle for the last 12 of 35.6 min).
test.describe.configure({ mode: "parallel" });
const LONG_FIRST = ["06a", "04f", "04e", "11", "04g", "12", "04c", "06b", "06c", "04d"];
const weight = (name) => {
  const i = LONG_FIRST.findIndex((p) => name.startsWith(p));
  return i < 0 ? LONG_FIRST.length : i;
};

for (const lesson of builtLessons().sort((a, b) => weight(a.name) - weight(b.name))) {
  test(`lesson ${lesson.name} runs with no error and no external request`, async ({ browser, baseURL }) => {
    // The training lessons take 2-8 min on a loaded 2-core machine (11-lab-lander: 7.9 min in a
    // fresh-clone run, over 10 min once while the grading specs ran on the other worker); each
    // cell still has a limit: 300 s, or 600 s in these (11-lab-lander's Double DQN cell ran past
    // 300 s in CI at stop 21, with the grading specs on the other worker).
    const long = weight(lesson.name) < LONG_FIRST.length;
    if (long) test.setTimeout(25 * 60_000);
    const r = await runNotebook(browser, baseURL, lesson, { cellTimeoutMs: (long ? 600 : 300) * 1000,
      inspect: AXE_LESSONS.includes(lesson.name) ? axeInNotebook : undefined, profile: await warm(baseURL) });
    timings[lesson.name] = { kernelIdleSeconds: r.kernelIdleSeconds, runAllSeconds: r.runAllSeconds };
    expect(r.externalRequests, "requests that left the site").toEqual([]);
    expect(r.ok, r.error ? formatFailure(r) : "").toBe(true);
    // JupyterLite asks the server for the listing of every folder, also of folders that exist
    // only in the browser (the runner's uploads/): that 404 is by design ("nothing's broken")
    const errors = r.consoleErrors.filter((e) => !/404 \(Not Found\) \[[^\]]*\/lite\/api\/contents\/.*all\.json\]$/.test(e));
    expect(errors, "errors in the browser console during the run").toEqual([]);
    if (r.inspected) expect(r.inspected, "serious or critical axe violations in the notebook after Run all").toEqual([]);
    if (lesson.name === "06a-q-learning-frozenlake") checkFrozenLake(r);
  });
}

// What a student meets: the student version of a graded lesson, opened fresh, no id set, Run all.
// The placeholder set_student("") must not stop it (the other CPython-quick graded lessons are
// run the same way in tests/py/test_lessons.py).
test("a graded lesson's student version runs all its cells with no student id set", async ({ browser, baseURL }) => {
  const lesson = builtLessons().find((l) => l.name === "03-intuition");
  const r = await runNotebook(browser, baseURL, { name: lesson.name, path: `lessons/${lesson.name}.ipynb` }, { profile: await warm(baseURL) });
  expect(r.externalRequests).toEqual([]);
  expect(r.ok, r.error ? formatFailure(r) : "").toBe(true);
  const text = r.cells.map((c) => c.text).join("\n");
  expect(text).toContain("No student id yet");
  expect(text).toMatch(/s3-a1: sample values \(no student id set\)/);
});

function checkFrozenLake(r) {
  const text = r.cells.map((c) => c.text).join("\n");
  const rate = Number(/reached the goal in (\d+) of 1000 episodes/.exec(text)?.[1]) / 1000;
  expect(rate).toBeGreaterThanOrEqual(0.7);
  expect(rate).toBeLessThanOrEqual(0.8); // the best achievable is about 0.74: more means a bug
  // The policy grid: 4 rows of 4, holes and goal lettered, every other cell an arrow.
  const grid = r.cells.map((c) => c.text).find((t) => /^[←↓→↑HG ]+$/m.test(t) && t.includes("G"));
  const rows = grid.trim().split("\n").map((row) => row.split(" "));
  expect(rows.map((row) => row.length)).toEqual([4, 4, 4, 4]);
  const letters = rows.flat().map((c, i) => (/[HG]/.test(c) ? `${i}${c}` : null)).filter(Boolean);
  expect(letters).toEqual(["5H", "7H", "11H", "12H", "15G"]);
  for (const c of rows.flat()) expect(c).toMatch(/^[←↓→↑HG]$/);
}

// axe-core inside the notebook app after Run all (issue 18), on lessons with visuals and charts.
const AXE_LESSONS = ["04c-q-learning", "06b-dqn-cartpole"];

async function axeInNotebook(page) {
  await page.addScriptTag({ path: AXE });
  return page.evaluate(async () => {
    const r = await window.axe.run(document, { resultTypes: ["violations"] });
    return r.violations.filter((v) => v.impact === "serious" || v.impact === "critical")
      .map((v) => ({ id: v.id, impact: v.impact, nodes: v.nodes.length, first: v.nodes[0].target.join(" ") }));
  });
}
