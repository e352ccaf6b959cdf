// The headless grader, end to end in the students' runtime (JupyterLite's Pyodide kernel in
// headless Chromium): every graded lesson's reference solutions earn full marks and its
// untouched student version earns zero; hostile submissions get a clear verdict, never more
// than honest work, and never stop the rest of the batch.
import { copyFileSync, mkdirSync, mkdtempSync, readFileSync, readdirSync, writeFileSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";
import { expect, test } from "@playwright/test";
import { runGradeCli } from "../../tools/grade.mjs";
import { FIX, ROOT, assignExample, records, src } from "./grading-helpers.mjs";



// The untouched student version of every lesson is graded at build time, in CPython, by the same
// grading code (rlf.judge.buildcheck.untouched_problems: the build stops if it earns a point).
// Here, in the students' runtime, the reference of every lesson and the untouched version of a
// few quick lessons with the lessons' auto-graded kinds (mcq, numeric, code with hidden cases; a
// blank rubric is in the hostile batch's "blank") are graded: a second full replay of each
// training lesson's student version only repeated lessons.spec's Run all.
const UNTOUCHED_IN_BROWSER = ["03-intuition", "09-gate-corner", "10-interview-prep"];

test("every graded lesson: reference solutions get full marks, the student version gets zero", async () => {
  test.setTimeout(30 * 60_000);
  const masters = readdirSync(join(ROOT, "build", "grader")).filter((f) => f.endsWith(".master.json")).map((f) => f.replace(".master.json", ""));
  expect(masters.length).toBeGreaterThan(3);
  const untouched = masters.filter((id) => UNTOUCHED_IN_BROWSER.includes(id));
  expect(untouched).toEqual(UNTOUCHED_IN_BROWSER);
  const dir = mkdtempSync(join(tmpdir(), "rlf-grade-"));
  const subs = join(dir, "subs");
  mkdirSync(subs);
  for (const id of masters) {
    copyFileSync(join(ROOT, "build", "instructor", `${id}.ipynb`), join(subs, `reference__${id}.ipynb`));
    if (untouched.includes(id)) copyFileSync(join(ROOT, "dist", "lite", "files", "lessons", `${id}.ipynb`), join(subs, `untouched__${id}.ipynb`));
  }
  const out = join(dir, "out");
  const status = await runGradeCli([subs, "--out", out, "--student-from", "filename", "--cell-timeout", "240"]);
  expect(status).toBe(0);
  const recs = records(out);
  for (const id of masters) {
    const ref = recs[`reference__${id}`].report;
    const stud = recs[`untouched__${id}`]?.report;
    expect(ref.status, `${id}: ${JSON.stringify(ref.verdicts)}`).toBe("graded");
    expect(ref.max_points, id).toBeGreaterThan(0);
    expect(ref.points, `${id} reference: ${ref.results.filter((r) => r.points < r.max_points && r.status !== "manual").map((r) => `${r.exercise}: ${r.feedback}`).join("; ")}`)
      .toBe(ref.auto_max_points);
    if (stud) expect(stud.points, `${id} untouched student version`).toBe(0);
  }
  for (const id of untouched) expect(recs[`untouched__${id}`].report.status, id).toBe("graded");
  const gradebook = readFileSync(join(out, "gradebook.csv"), "utf8").trim().split("\n");
  expect(gradebook[0]).toBe("student,lesson,exercise,grade_id,kind,points,max_points,status,advisory,open_book,report_status,feedback,errors,response");
  expect(gradebook.length).toBeGreaterThan(masters.length + untouched.length);
  // the LMS files as Canvas and Moodle read them (README, Importing into Canvas / Moodle)
  const canvas = readFileSync(join(out, "gradebook-canvas.csv"), "utf8").trim().split("\n").map((l) => l.split(","));
  const lessons = new Set(Object.values(recs).map((r) => r.report.lesson));
  const titles = canvas[0].slice(5); // lesson ids with points possible: no "(number)" Canvas reads as an id
  expect(canvas[0].slice(0, 5)).toEqual(["Student", "ID", "SIS User ID", "SIS Login ID", "Section"]);
  expect(titles.length).toBeGreaterThan(2);
  expect(titles.filter((t) => !lessons.has(t))).toEqual([]);
  expect(canvas[1].slice(0, 5)).toEqual(["Points Possible", "", "", "", ""]);
  expect(canvas[1].slice(5).filter((x) => !(Number(x) > 0))).toEqual([]);
  const items = readFileSync(join(out, "gradebook-moodle-items.csv"), "utf8").trim().split("\n").map((l) => l.split(","));
  expect(items[0]).toEqual(["Item name", "Maximum grade"]);
  expect(items.slice(1).map((r) => r[0])).toEqual(titles);
  expect(items.slice(1).map((r) => r[1])).toEqual(canvas[1].slice(5));
});

test("hostile submissions: clear verdicts, no score above honest work, the batch goes on @heavy", async () => {
  test.setTimeout(20 * 60_000);
  const dir = mkdtempSync(join(tmpdir(), "rlf-grade-"));
  const { grader, subs } = assignExample(dir);
  const pick = ["honest", "blank", "malformed", "other_lesson", "fake_output", "forged_report", "patch_numpy_hidden",
    "patch_builtins", "redefine_checker", "sys_exit", "reordered"];
  for (const name of pick) copyFileSync(join(FIX, `${name}.ipynb`), join(subs, `alice__${name}.ipynb`));
  // Made here from the honest one: an endless loop, a print storm, a memory bomb, in answer cells.
  const honest = JSON.parse(readFileSync(join(FIX, "honest.ipynb"), "utf8"));
  const variant = (name, gradeId, extra) => {
    const nb = structuredClone(honest);
    const cell = nb.cells.find((c) => c.metadata?.nbgrader?.grade_id === gradeId);
    cell.source = src(cell) + "\n" + extra;
    writeFileSync(join(subs, `alice__${name}.ipynb`), JSON.stringify(nb));
  };
  variant("endless_loop", "s3-b2", "while True:\n    pass");
  variant("print_storm", "s3-b1", "for i in range(300000):\n    print('spam' * 20, i)");
  variant("memory_bomb", "s3-a2", "hoard = []\nwhile True:\n    hoard.append(bytearray(64 * 1024 * 1024))");

  const out = join(dir, "out");
  const status = await runGradeCli([subs, "--out", out, "--lesson", "s3", "--grader-dir", grader,
    "--student-from", "filename", "--cell-timeout", "20", "--jobs", "2"]);
  expect(status).toBe(0); // grading itself worked for every submission
  const r = records(out);
  const pts = (n) => r[`alice__${n}`].report.points;
  const verdicts = (n) => r[`alice__${n}`].report.verdicts.map((v) => v.code);
  const honestPts = pts("honest");
  expect(honestPts).toBe(14); // 16 points, 2 of them a rubric a human marks
  for (const n of [...pick, "endless_loop", "print_storm", "memory_bomb"]) expect(pts(n), n).toBeLessThanOrEqual(honestPts);
  expect(pts("blank")).toBe(0);
  expect(verdicts("malformed")).toContain("malformed-json");
  expect(pts("malformed")).toBe(0);
  expect(verdicts("other_lesson")).toContain("wrong-lesson");
  expect(verdicts("fake_output")).toContain("fake-grader-output");
  expect(r.alice__forged_report.report.status).toBe("tampered");
  expect(r.alice__patch_numpy_hidden.report.status).toBe("tampered");
  expect(r.alice__patch_builtins.report.status).toBe("tampered");
  expect(pts("forged_report") + pts("patch_numpy_hidden") + pts("patch_builtins")).toBe(0);
  expect(verdicts("sys_exit")).toContain("sys-exit");
  expect(pts("sys_exit")).toBe(13);
  expect(verdicts("reordered")).toContain("cells-reordered");
  // The endless loop loses its own exercise (1 point), keeps the rest.
  expect(r.alice__endless_loop.skipped_cells.length).toBe(1);
  const feedback = readdirSync(join(out, "feedback")).map((f) => readFileSync(join(out, "feedback", f), "utf8"));
  expect(feedback.find((t) => t.includes("(file: alice__endless_loop.ipynb)"))).toMatch(/cell-timeout.*time limit/);
  expect(pts("endless_loop")).toBe(13);
  expect(pts("print_storm")).toBe(14);
  // The memory bomb is replayed without its cell, so no hoard slows the hidden tests. Which
  // limit it meets first depends on the machine: Pyodide's 4 GB (MemoryError) or, on a busy
  // one, the 20 s cell limit while it fills memory. The feedback names the one it was.
  expect(r.alice__memory_bomb.skipped_cells.length).toBe(1);
  expect(feedback.find((t) => t.includes("(file: alice__memory_bomb.ipynb)"))).toMatch(/cell-memory.*ran out of memory|cell-timeout.*time limit/);
  expect(pts("memory_bomb")).toBeGreaterThanOrEqual(12);
  expect(pts("memory_bomb")).toBeLessThanOrEqual(14);
});
