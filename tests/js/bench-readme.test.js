// README.md's performance figures are generated from the committed bench/reports/bench.json by
// tools/bench-readme.mjs (`npm run bench -- --readme`): this fails when they disagree, i.e. when
// a figure was typed by hand or the report changed without regenerating the README.
import { readFileSync } from "node:fs";
import { describe, expect, test } from "vitest";
import { README, REPORT, REPORTS, deepBlock, gradeBlock, networkBlock, renderReadme, staleBlocks, testTimesBlock, widgetsBlock } from "../../tools/bench-readme.mjs";

const report = JSON.parse(readFileSync(REPORTS.deep, "utf8"));
const startupReport = JSON.parse(readFileSync(REPORT, "utf8"));
const gradeReport = JSON.parse(readFileSync(REPORTS.grade, "utf8"));
const widgetsReport0 = JSON.parse(readFileSync(REPORTS.widgets, "utf8"));
const networkReport = JSON.parse(readFileSync(REPORTS.network, "utf8"));
const testTimesReport = JSON.parse(readFileSync(REPORTS.testTimes, "utf8"));
const reports = { bench: startupReport, deep: report, grade: gradeReport, widgets: widgetsReport0, network: networkReport,
  testTimes: testTimesReport };
const readme = readFileSync(README, "utf8");

const row = (agent, runtime, seed, steps, seconds, extra = {}) => ({ agent, runtime, seed, steps_to_475: steps,
  seconds_to_475: seconds, total_steps: steps ?? 400_000, seconds: seconds ?? 99.5, budget: 400_000, tuning_seed: false,
  best_mean100: steps ? 480 : 410, final_mean100: steps ? 490 : null, load_start: [1, 1, 1], ...extra });
const tiny = { date: "2026-12-18T01:00:00Z", machine: { cpu: "Test CPU", cpus: 2, load_start: [1.5, 1, 1], load_end: [2.5, 2, 1] },
  results: [row("dqn", "pyodide", 100, 100_000, 20), row("dqn", "pyodide", 101, null, null), row("dqn", "pyodide", 102, 200_000, 30),
    row("dqn", "pyodide", 0, 1000, 0.1, { tuning_seed: true }),
    row("cleanrl-dqn", "cpython-torch", 100, 250_000, 60, { peer: true, ours: "dqn", torch_threads: 1, budget: undefined })] };

describe("README performance figures", () => {
  test("the README's generated blocks are what the committed report generates", () => {
    expect(readme).toContain("<!-- bench:deep-rl -->");
    expect(staleBlocks(readme, reports)).toEqual([]);
    expect(readme).toContain("<!-- bench:grade -->");
    // and the block names the machine and date of that report
    expect(readme).toContain(`${report.machine.cpu}, ${report.machine.cpus} cores, ${report.date.slice(0, 10)}`);
  });

  test("a figure changed by hand, or a changed report, is caught", () => {
    const block = deepBlock(report);
    const edited = readme.replace(block, block.replace(/\d\.\d s \|/, "1.0 s |"));
    expect(edited).not.toBe(readme);
    expect(staleBlocks(edited, reports)).toEqual(["deep-rl"]);
    const changed = structuredClone(report);
    const r = changed.results.find((x) => "steps_to_475" in x && !x.tuning_seed);
    if (r.seconds_to_475 != null) r.seconds_to_475 += 7;
    else r.seconds += 7; // a failed seed: counted at the seconds it ran
    expect(staleBlocks(readme, { ...reports, deep: changed })).toEqual(["deep-rl"]);
    expect(staleBlocks("no blocks here", reports)).toEqual(["deep-rl (missing)", "widgets (missing)"]);
  });

  test("the table counts a failure at its budget, names it, leaves tuning seeds out, and the ratio is in-run", () => {
    const text = deepBlock(tiny);
    expect(text).toContain("Test CPU, 2 cores, 2026-12-18, load average 1.5 at the start and 2.5 at the end");
    // seeds 100/101/102; 101 failed: counted as 400,000 steps, 99.5 s; medians 200,000 and 30.0 s
    expect(text).toContain("| `dqn` | Pyodide (Chromium) | 100,000 / ✗ 400,000 / 200,000 | 20.0 / ✗ 99.5 / 30.0 | 101 | 200,000 | 30.0 s |");
    expect(text).not.toContain("1,000"); // the tuning seed's row
    expect(text).toContain("| `cleanrl-dqn` (1 torch thread) | native | 250,000 | 60.0 | none | 250,000 | 60.0 s |");
    expect(text).toContain("`dqn` over CleanRL's `cleanrl-dqn` (1 torch thread) 0.5× in Pyodide");
    const rendered = renderReadme("a\n<!-- bench:deep-rl -->\nold\n<!-- /bench:deep-rl -->\nb", { deep: tiny });
    expect(rendered).toBe(`a\n<!-- bench:deep-rl -->\n${text}\n<!-- /bench:deep-rl -->\nb`);
  });

  test("the grading block lists each setting's runs and median, and a hand edit is caught", () => {
    const run = (ahead, perMinute, load) => ({ bench: "grade-throughput", jobs: 2, ahead, submissions: 20, per_minute: perMinute,
      median_seconds: 10, not_graded: 0, exit_status: 0, load_start: [load, 1, 1] });
    const tinyGrade = { date: "2026-12-18T02:00:00Z", machine: tiny.machine,
      results: [run(0, 12, 1), run(2, 9, 2), run(0, 10, 3), run(2, 10, 4), run(0, 11, 5), run(2, 11, 6)] };
    const text = gradeBlock(tinyGrade);
    expect(text).toContain("| 2 | 0 | 12.00 / 10.00 / 11.00 | 11.00 | 10.0 | 0 | 1 / 3 / 5 |");
    expect(text).toContain("| 2 | 2 | 9.00 / 10.00 / 11.00 | 10.00 | 10.0 | 0 | 2 / 4 / 6 |");
    const block = gradeBlock(gradeReport);
    const edited = readme.replace(block, block.replace(/\| (\d+\.\d\d) \|/, "| 99.99 |"));
    expect(edited).not.toBe(readme);
    expect(staleBlocks(edited, reports)).toEqual(["grade"]);
  });
});

describe("README widget figures", () => {
  const widgetsReport = JSON.parse(readFileSync(REPORTS.widgets, "utf8"));
  test("the widgets block is what the committed report generates, and a hand edit is caught", () => {
    const all = { ...reports, widgets: widgetsReport };
    expect(readme).toContain("<!-- bench:widgets -->");
    expect(staleBlocks(readme, all)).toEqual([]);
    const block = widgetsBlock(widgetsReport);
    const edited = readme.replace(block, block.replace(/\| (\d+\.\d) ms \|/, "| 1.0 ms |"));
    expect(edited).not.toBe(readme);
    expect(staleBlocks(edited, all)).toEqual(["widgets"]);
  });

  test("a goal that is missed says so, and rows without a goal claim none", () => {
    const machine = { cpu: "Test CPU", cpus: 2, load_start: [1, 1, 1], load_end: [2, 2, 2] };
    const text = widgetsBlock({ date: "2026-12-21T00:00:00Z", machine, results: [
      { name: "widget-click", what: "a click", n: 10, median_ms: 120, p95_ms: 200, goal_median_ms: 100 },
      { name: "widget-x", what: "a pull", n: 5, median_ms: 50, p95_ms: 60 },
      { name: "widget-play", what: "play", updates_per_s: 12.3, episodes_per_s: 999, goal_updates_per_s: 10 },
    ] });
    expect(text).toContain("| `widget-click` | a click | 10 | 120.0 ms | 200.0 ms | median ≤ 100 ms | **no** |");
    expect(text).toContain("| `widget-x` | a pull | 5 | 50.0 ms | 60.0 ms | – | – |");
    expect(text).toContain("| `widget-play` | play | 5 s | 12.3 redraws/s (999 episodes/s) | – | ≥ 10 redraws/s | yes |");
  });
});

describe("README test-suite figure", () => {
  const times = { when: "2026-12-25T12:00:00Z", machine: { cpus: 2, cpu: "Test CPU", memory_gb: 23, load1: 3.5 },
    stages: { "set-up and build": 90, pytest: 240, vitest: 12, Playwright: 1000, total: 1342 },
    e2e: { testSeconds: 1900.4, specs: [{ file: "lessons.spec.mjs", project: "main", seconds: 800.2, tests: 3 },
      { file: "grading.spec.mjs", project: "grading", seconds: 98, tests: 4 }] } };
  test("the block states the run's machine, date, stage minutes and largest specs", () => {
    const text = testTimesBlock(times);
    expect(text).toContain("Test CPU, 2 cores, 2026-12-25 (load average 3.5 at its end): **22.4 min** in all");
    expect(text).toContain("set-up and build 1.5, pytest 4.0, vitest 0.2, Playwright 16.7; minutes");
    expect(text).toContain("Playwright's 1,900 test-seconds over both workers, the largest specs: lessons 800 s, grading 98 s.");
    expect(testTimesBlock({})).toBe("No test-suite times in the committed report.");
  });
  test("the README's block is the committed report's", () => {
    expect(readme).toContain(testTimesBlock(testTimesReport));
    expect(testTimesBlock(testTimesReport)).toMatch(/\*\*\d+\.\d min\*\* in all/);
  });
  test("a hand edit of the block is caught", () => {
    const doc = renderReadme("<!-- bench:test-times -->\n<!-- /bench:test-times -->", { testTimes: times });
    expect(staleBlocks(doc, { testTimes: times }, [])).toEqual([]);
    expect(staleBlocks(doc.replace("22.4 min", "19.9 min"), { testTimes: times }, [])).toEqual(["test-times"]);
  });
});

describe("README first-visit figures", () => {
  test("the network block is the committed report's, before and after, and a hand edit is caught", () => {
    const block = networkBlock(networkReport);
    expect(block).toMatch(/\| 10 Mbit\/s, 40 ms \| cold \| \d+\.\d → \*\*\d+\.\d\*\*/);
    expect(readme).toContain(block);
    const edited = readme.replace(block, block.replace(/\*\*(\d+)\.(\d)\*\*/, "**0.1**"));
    expect(edited).not.toBe(readme);
    expect(staleBlocks(edited, reports)).toEqual(["network"]);
  });
});
