// tools/test-times.mjs: seconds per spec and the slowest tests from Playwright's JSON report.
import { describe, expect, it } from "vitest";
import { e2eTimes, formatTimes } from "../../tools/test-times.mjs";

const result = (seconds, status = "passed") => ({ duration: seconds * 1000, status });
const REPORT = {
  stats: { duration: 125_000 },
  suites: [
    { file: "lessons.spec.mjs", specs: [
      { title: "lesson 01", tests: [{ projectName: "main", results: [result(20)] }] },
      { title: "lesson 06c", tests: [{ projectName: "main", results: [result(100)] }] },
    ], suites: [] },
    { file: "grading.spec.mjs", specs: [], suites: [
      // a describe block: its specs count for the file it is in
      { title: "a block", specs: [{ title: "every lesson", tests: [{ projectName: "grading", results: [result(30, "failed"), result(40)] }] }] },
    ] },
  ],
};

describe("e2eTimes", () => {
  it("sums each spec file's test seconds, retries included, and lists the slowest tests", () => {
    const t = e2eTimes(REPORT, { slowest: 2 });
    expect(t.wallSeconds).toBe(125);
    expect(t.testSeconds).toBe(190);
    expect(t.specs).toEqual([
      { project: "main", file: "lessons.spec.mjs", seconds: 120, tests: 2 },
      { project: "grading", file: "grading.spec.mjs", seconds: 70, tests: 2 },
    ]);
    expect(t.slowest.map((x) => [x.title, x.seconds])).toEqual([["lesson 06c", 100], ["every lesson", 40]]);
  });

  it("takes an empty or partial report (a run that stopped early) without throwing", () => {
    expect(e2eTimes({})).toEqual({ wallSeconds: null, testSeconds: 0, specs: [], slowest: [] });
  });
});

describe("formatTimes", () => {
  it("prints stage minutes and the costliest specs first", () => {
    const lines = formatTimes({ stages: { pytest: 258, Playwright: 1337 }, e2e: e2eTimes(REPORT) }, { specs: 1 });
    expect(lines).toEqual([
      "time: pytest 4.3 min, Playwright 22.3 min",
      "Playwright: 190 test-seconds over both workers; by spec:",
      "    120 s  lessons.spec.mjs [main] (2 tests)",
    ]);
  });
});
