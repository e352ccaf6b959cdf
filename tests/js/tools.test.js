// The command-line tools' contracts: clear failures for a missing browser and a busy port,
// argument checking and sharding for the grader, and reading Python values back.
import { spawnSync } from "node:child_process";
import { mkdirSync, mkdtempSync, readFileSync, writeFileSync } from "node:fs";
import { createServer } from "node:net";
import { tmpdir } from "node:os";
import { join } from "node:path";
import { describe, expect, test } from "vitest";
import { cellError, collectSubmissions, identify, parseArgs, parsePyStr, runGradeCli, shardOf } from "../../tools/grade.mjs";
import { identityCellId, whoSubmitted } from "../../tools/submission-id.mjs";
import { submissionFileName, submissionNotebook } from "../../site/src/shell/submission.js";
import { serve } from "../../tools/serve.mjs";

const ROOT = join(import.meta.dirname, "..", "..");

describe("browser discovery", () => {
  test("no Chromium: a message naming how to install one, and exit status 1", () => {
    const r = spawnSync(process.execPath, ["-e", "import('./tools/browser.mjs').then((m) => m.findBrowser({ required: true }))"], {
      cwd: ROOT, encoding: "utf8", env: { ...process.env, RLF_CHROMIUM: "/nonexistent/chrome" },
    });
    expect(r.status).toBe(1);
    expect(r.stderr).toContain("RLF_CHROMIUM=/nonexistent/chrome does not exist");
    expect(r.stderr).toContain("apt-get install -y chromium");
    expect(r.stderr).toContain("npx playwright install chromium");
  });
});

describe("static server", () => {
  test("a port in use is reported with the PORT variable to change it", async () => {
    const blocker = createServer();
    await new Promise((r) => blocker.listen(0, "127.0.0.1", r));
    const { port } = blocker.address();
    await expect(serve({ root: join(ROOT, "tests", "fixtures", "site"), port })).rejects.toThrow(
      new RegExp(`port ${port} on 127.0.0.1 is already in use.*PORT=8001 npm start`),
    );
    blocker.close();
  });

  test("paths cannot escape the site root", async () => {
    const { resolvePath } = await import("../../tools/serve.mjs");
    const root = join(ROOT, "tests", "fixtures", "site");
    expect(resolvePath(root, "/../../package.json")).toBe(null);
    expect(resolvePath(root, "/index.html?x=1")).toBe(join(root, "index.html"));
  });
});

describe("grader arguments", () => {
  test("bad options fail with a clear message", () => {
    expect(() => parseArgs([])).toThrow("give the submissions to grade");
    expect(() => parseArgs(["x", "--shard", "0/4"])).toThrow("--shard takes i/n with 1 <= i <= n");
    expect(() => parseArgs(["x", "--shard", "5/4"])).toThrow("--shard takes i/n");
    expect(() => parseArgs(["x", "--frobnicate"])).toThrow("unknown option --frobnicate");
    expect(() => parseArgs(["x", "--student-from", "email"])).toThrow("--student-from is metadata or filename");
    // --marks alone merges marks into an existing gradebook (no submissions needed)
    const m = parseArgs(["--out", "g", "--marks", "a.csv", "--marks", "b.json"]);
    expect(m.marks.map((f) => f.split("/").pop())).toEqual(["a.csv", "b.json"]);
    expect(m.inputs).toEqual([]);
    expect(() => parseArgs(["--out", "g"])).toThrow("give the submissions to grade");
    expect(parseArgs(["--", "x", "--shard", "2/3", "--jobs", "4"]).shard).toEqual([2, 3]);
  });

  test("shards partition the batch: every file in exactly one shard", () => {
    const files = Array.from({ length: 23 }, (_, i) => `f${i}.ipynb`);
    const parts = [1, 2, 3, 4, 5].map((i) => shardOf(files, [i, 5]));
    expect(parts.flat().sort()).toEqual([...files].sort());
    expect(Math.max(...parts.map((p) => p.length)) - Math.min(...parts.map((p) => p.length))).toBeLessThanOrEqual(1);
  });

  test("submissions are found recursively, sorted, .ipynb only", () => {
    const found = collectSubmissions([join(ROOT, "tests", "fixtures", "grading")]);
    expect(found.length).toBeGreaterThan(10);
    expect(found.every((f) => f.endsWith(".ipynb"))).toBe(true);
    expect([...found].sort()).toEqual(found);
    expect(() => collectSubmissions(["/nonexistent/folder"])).toThrow("does not exist");
  });

  test("lesson and student come from metadata, else from the file name", () => {
    const masters = new Map([["04c-q-learning", { lesson: "s43" }], ["09-gate-corner", { lesson: "s9" }]]);
    const nb = JSON.stringify({ metadata: { rlf: { id: "09-gate-corner", student_id: "bob" } } });
    expect(identify("x/whatever.ipynb", nb, masters, "metadata")).toMatchObject({ lesson: "09-gate-corner", student: "bob", identity: [] });
    const noMeta = identify("x/alice__04c-q-learning.ipynb", "{not json", masters, "metadata");
    expect(noMeta).toMatchObject({ lesson: "04c-q-learning", student: "alice" });
    expect(noMeta.identity).toEqual([expect.stringContaining("no student id in metadata.rlf.student_id")]);
    expect(identify("x/carol__hw.ipynb", JSON.stringify({ metadata: { rlf: { lesson: "s43" } } }), masters, "filename"))
      .toMatchObject({ lesson: "04c-q-learning", student: "carol", identity: [] });
    expect(identify("x/dave.ipynb", "{}", masters, "metadata").lesson).toBe(null);
  });

  test("the lesson page's download name gives the same student by file name and by metadata", () => {
    const masters = new Map([["16-extra-practice", { lesson: "s16" }]]);
    const name = submissionFileName("16-extra-practice", "bob");
    const nb = submissionNotebook({ metadata: { rlf: { id: "16-extra-practice" } }, cells: [] }, { studentId: "bob", lessonId: "16-extra-practice" });
    const byName = identify(`subs/${name}`, JSON.stringify(nb), masters, "filename");
    const byMeta = identify(`subs/${name}`, JSON.stringify(nb), masters, "metadata");
    expect(byName).toEqual({ lesson: "16-extra-practice", student: "bob", identity: [] });
    expect(byMeta).toEqual(byName);
  });

  test("a missing or disagreeing student id is a problem for the gradebook, never silent", () => {
    const idCell = (id) => ({ cell_type: "code", metadata: { rlf: { kind: "identity" } }, source: [`set_student("${id}")  # YOUR STUDENT ID HERE`] });
    const nb = (meta, id) => ({ metadata: { rlf: meta }, cells: id === undefined ? [] : [idCell(id)] });
    expect(identityCellId(nb({}, "stud-042"))).toBe("stud-042");
    expect(identityCellId(nb({}, ""))).toBe(null);
    // set_student("stud-042") in the notebook, another id typed in the download dialog
    const mismatch = whoSubmitted("s/stud-043__09-gate-corner.ipynb", nb({ student_id: "stud-043" }, "stud-042"));
    expect(mismatch.student).toBe("stud-043");
    expect(mismatch.problems).toEqual([expect.stringMatching(/ids disagree: metadata.rlf.student_id says stud-043, .*set_student\(\.\.\.\) says stud-042/)]);
    // the old download name and no metadata: no guessing a student from "16-extra-practice-bob"
    const old = whoSubmitted("s/16-extra-practice-bob.ipynb", nb({}, ""));
    expect(old.problems.join(" ")).toMatch(/no student id in metadata.*no student id found/);
    expect(whoSubmitted("s/bob__09-gate-corner.ipynb", nb({}, ""), "filename").problems).toEqual([]);
    expect(whoSubmitted("s/bob.ipynb", nb({ student_id: "bob" }, "Bob "), "filename").problems)
      .toEqual([expect.stringContaining("does not follow <student id>__<lesson id>.ipynb")]); // case and spaces are one id
    expect(whoSubmitted("s/bob__x.ipynb", nb({ student_id: "BOB" }, "bob")).problems).toEqual([]);
  });

  test("--marks without submissions merges marks into the gradebook, with no browser", async () => {
    const out = mkdtempSync(join(tmpdir(), "rlf-marks-"));
    mkdirSync(join(out, "records"));
    const report = { schema: "rlf.grade/1", lesson: "s3", student: "alice", status: "graded", verdicts: [],
      results: [{ exercise: "s3-d1", kind: "rubric", points: 0, max_points: 2, status: "manual", feedback: [], grade_id: "s3-d1",
        details: { response: "It bootstraps." } }] };
    writeFileSync(join(out, "records", "00000.json"), JSON.stringify({ file: "alice__03-intuition.ipynb", student: "alice",
      lesson: "03-intuition", identity: [], report }));
    writeFileSync(join(out, "m.csv"), "student,lesson,exercise,points\nalice,03-intuition,s3-d1,2\n");
    expect(await runGradeCli(["--out", out, "--marks", join(out, "m.csv")])).toBe(0);
    const rows = JSON.parse(readFileSync(join(out, "gradebook.json"), "utf8")).rows;
    expect(rows).toMatchObject([{ student: "alice", exercise: "s3-d1", points: 2, status: "correct" }]);
    expect(await runGradeCli(["--out", join(out, "nothing-here"), "--marks", join(out, "m.csv")])).toBe(1);
  });

  test("Python string reprs read back exactly", () => {
    expect(parsePyStr(`'{"a": "b\\\\n", "c": 1}'`)).toBe('{"a": "b\\n", "c": 1}');
    expect(parsePyStr(`"it's"`)).toBe("it's");
    expect(parsePyStr(`'caf\\xe9 \\u2192 \\U0001f600'`)).toBe("café → 😀");
    expect(() => parsePyStr("42")).toThrow("not a Python string literal");
  });
});

describe("grader: what a session cell reports", () => {
  const result = (rec) => ({ outputs: [{ output_type: "execute_result", data: { "text/plain": `'${JSON.stringify(rec)}'` } }] });
  test("a cell that ran out of memory is told apart (the runner replays without it)", () => {
    expect(cellError(result({ k: 3, status: "error", error: "MemoryError", duration: 1.2 }))).toBe("MemoryError");
    expect(cellError(result({ k: 3, status: "error", error: "ValueError" }))).toBe("ValueError");
    expect(cellError(result({ k: 3, status: "ok" }))).toBe(null);
    expect(cellError({ outputs: [] })).toBe(null); // no value: not an error the session recorded
    // the student's code emitted a result of its own: none is believed
    const forged = result({ k: 3, status: "error", error: "MemoryError" });
    forged.outputs.push(...result({ k: 3, status: "ok" }).outputs);
    expect(cellError(forged)).toBe(null);
  });
});
