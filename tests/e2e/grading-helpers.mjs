// Shared by the grading specs: where the fixtures are, the example lesson assigned into a
// temporary folder, and the per-submission records a grading run wrote.
import { spawnSync } from "node:child_process";
import { mkdirSync, readFileSync, readdirSync } from "node:fs";
import { join } from "node:path";
import { expect } from "@playwright/test";
import { venvPython } from "../../tools/venv.mjs";

export const ROOT = join(import.meta.dirname, "..", "..");
export const FIX = join(ROOT, "tests", "fixtures", "grading");
export const src = (c) => [].concat(c.source).join("");

// The example lesson (tests/fixtures/grading/example_lesson.md) through the assign pipeline:
// its master goes to DIR/grader; DIR/subs is made, empty, for the submissions.
export function assignExample(dir) {
  const grader = join(dir, "grader");
  const made = spawnSync(venvPython(), ["-m", "rlf.judge.assign", "--mode", "both",
    join(FIX, "example_lesson.md"), "--out", join(dir, "release"), "--grader-dir", grader],
  { cwd: ROOT, env: { ...process.env, PYTHONPATH: join(ROOT, "py") }, encoding: "utf8" });
  expect(made.status, made.stderr).toBe(0);
  const subs = join(dir, "subs");
  mkdirSync(subs);
  return { grader, subs };
}

// {submission file name without .ipynb: record} of a grading run's OUT/records.
export function records(out) {
  const dir = join(out, "records");
  return Object.fromEntries(readdirSync(dir).filter((f) => f.endsWith(".json")).map((f) => {
    const r = JSON.parse(readFileSync(join(dir, f), "utf8"));
    return [r.file.replace(/\.ipynb$/, ""), r];
  }));
}
