// The grader's intake against hostile files (issue 30): each file is read under a guard of its
// own (size before reading, nesting before parsing, linear regexes over the student's text), so
// one file gets its own verdict and never stops the batch; values the kernel returns that a
// submission garbled are its verdict, not a grader failure; the student's text cannot print a
// line in the grader's voice. Each test failed on 9cacddc: with an overflow, an exception that
// ended the batch, a hang (the regexes: minutes on these inputs, stopped by vitest's timeout)
// or a forged line.
import { spawnSync } from "node:child_process";
import { closeSync, copyFileSync, mkdirSync, mkdtempSync, openSync, readFileSync, readdirSync, symlinkSync, writeFileSync,
  ftruncateSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";
import { describe, expect, test } from "vitest";
import { collectSubmissions, gradeLine, identify, intake, parsePyStr, PyStrError, runGradeCli, scrubProfile } from "../../tools/grade.mjs";
import { formatFailure } from "../../tools/run-lessons.mjs";
import { etagMatches } from "../../tools/serve.mjs";
import { identityCellId } from "../../tools/submission-id.mjs";
import { idInSource, parseSubmissionFileName } from "../../site/src/shell/submission.js";

const ROOT = join(import.meta.dirname, "..", "..");
const MASTERS = new Map([["09-gate-corner", { lesson: "s9" }], ["04c-q-learning", { lesson: "s43" }]]);
const nested = (depth) => `${"[".repeat(depth)}"x"${"]".repeat(depth)}`;
const notebook = (cells, rlf = {}) => JSON.stringify({ metadata: { rlf }, nbformat: 4, nbformat_minor: 5, cells });
const idCell = (source) => ({ cell_type: "code", metadata: { rlf: { kind: "identity" } }, source });

// Run `body` (a function body returning JSON data; `imports` first) in a child Node process that
// is killed after 60 s: a backtracking regex blocks its thread, which no test timeout interrupts.
function inChild(body) {
  const lines = body.split("\n");
  const imports = lines.filter((l) => l.trim().startsWith("import ")).join("\n");
  const rest = lines.filter((l) => !l.trim().startsWith("import ")).join("\n");
  const r = spawnSync(process.execPath, ["--input-type=module", "-e",
    `${imports}\nconst out = await (async () => { ${rest} })();\nprocess.stdout.write(JSON.stringify(out));`],
  { cwd: ROOT, encoding: "utf8", timeout: 60_000, maxBuffer: 1 << 20 });
  expect(r.signal, "still running after 60 s: a regex that backtracks?").toBe(null);
  expect(r.status, r.stderr).toBe(0);
  return JSON.parse(r.stdout);
}

describe("one file gets its own verdict", () => {
  test("20,000 nested arrays in a cell source: identify() does not overflow, the file is too deep to read", () => {
    const text = `{"metadata": {"rlf": {"id": "09-gate-corner", "student_id": "eve"}}, "cells": [{"cell_type": "code", `
      + `"metadata": {"rlf": {"kind": "identity"}}, "source": ${nested(20_000)}}]}`;
    const who = identify("subs/eve__09-gate-corner.ipynb", text, MASTERS, "metadata");
    expect(who.deep).toBeGreaterThan(0);
    expect(who.lesson).toBe("09-gate-corner"); // from the file name: its verdict goes to the right lesson
    expect(who.student).toBe("eve");
    // a source that is a list of lists (nested, but not too deep) counts as no text, never throws
    expect(identityCellId({ cells: [idCell([["set_student('x')"]])] })).toBe(null);
    expect(identityCellId({ cells: [idCell({ toString: 1 })] })).toBe(null);
  });

  test("the set_student scan and the file-name parsing are linear: 1M-character inputs", () => {
    const out = inChild(`
      import { identify } from "./tools/grade.mjs";
      import { idInSource, parseSubmissionFileName } from "./site/src/shell/submission.js";
      const masters = new Map([["09-gate-corner", {}]]);
      const ids = ["\\n".repeat(1e6), "\\n".repeat(1e6) + 'set_student("carol")', " ".repeat(1e6), "set_student(".repeat(9e4),
        'set_student("' + '" '.repeat(5e5), "\\t\\n ".repeat(333333)].map(idInSource);
      const cell = { cell_type: "code", metadata: { rlf: { kind: "identity" } }, source: "\\n".repeat(1e6) + 'set_student("carol")' };
      const who = identify("subs/carol.ipynb", JSON.stringify({ metadata: { rlf: { id: "09-gate-corner" } }, cells: [cell] }), masters, "metadata");
      const name = parseSubmissionFileName(" ".repeat(1e6) + "__09-gate-corner (2).ipynb");
      return { ids, who: [who.lesson, who.student], lesson: name.lesson };`);
    expect(out).toEqual({ ids: [null, "carol", null, null, null, null], who: ["09-gate-corner", "carol"], lesson: "09-gate-corner" });
  });

  test("a 600 MB file is not read (its size is checked first); a broken link, a FIFO and a folder named .ipynb get verdicts", () => {
    const dir = mkdtempSync(join(tmpdir(), "rlf-intake-"));
    const big = join(dir, "bob__09-gate-corner.ipynb");
    const fd = openSync(big, "w");
    ftruncateSync(fd, 600_000_000); // sparse: no disk used
    closeSync(fd);
    symlinkSync(join(dir, "gone"), join(dir, "dan__09-gate-corner.ipynb"));
    expect(spawnSync("mkfifo", [join(dir, "fay__09-gate-corner.ipynb")]).status).toBe(0);
    const files = collectSubmissions([dir]);
    expect(files.map((f) => f.slice(dir.length + 1))).toEqual(["bob__09-gate-corner.ipynb", "dan__09-gate-corner.ipynb",
      "fay__09-gate-corner.ipynb"]);
    const opts = { studentFrom: "filename" };
    const [bob, dan, fay] = files.map((f) => intake(f, dir, MASTERS, opts));
    expect(bob).toMatchObject({ student: "bob", lesson: "09-gate-corner", text: null, verdict: { code: "too-large" } });
    expect(bob.verdict.error).toContain("600.0 MB");
    expect(dan).toMatchObject({ student: "dan", verdict: { code: "unreadable" } });
    expect(dan.verdict.error).toContain("ENOENT");
    expect(fay).toMatchObject({ student: "fay", verdict: { code: "unreadable" } });
  });

  test("a batch of such files: every one a verdict, exit 0, the gradebook written", async () => {
    const dir = mkdtempSync(join(tmpdir(), "rlf-intake-batch-"));
    const grader = join(dir, "grader");
    const subs = join(dir, "subs");
    mkdirSync(grader);
    mkdirSync(subs);
    copyFileSync(join(ROOT, "build", "grader", "09-gate-corner.master.json"), join(grader, "09-gate-corner.master.json"));
    writeFileSync(join(subs, "alice__09-gate-corner.ipynb"),
      `{"metadata": {}, "cells": [{"cell_type": "code", "source": ${nested(20_000)}}]}`);
    const fd = openSync(join(subs, "bob__09-gate-corner.ipynb"), "w");
    ftruncateSync(fd, 600_000_000);
    closeSync(fd);
    writeFileSync(join(subs, "carol__no-such-lesson.ipynb"), notebook([idCell(`${"\n".repeat(400_000)}set_student("carol")`)]));
    symlinkSync(join(dir, "gone"), join(subs, "dan__09-gate-corner.ipynb"));
    const out = join(dir, "out");
    const status = await runGradeCli([subs, "--out", out, "--grader-dir", grader, "--student-from", "filename"]);
    expect(status).toBe(0);
    const recs = Object.fromEntries(readdirSync(join(out, "records")).map((f) => {
      const r = JSON.parse(readFileSync(join(out, "records", f), "utf8"));
      return [r.student, r];
    }));
    expect(Object.keys(recs).sort()).toEqual(["alice", "bob", "carol", "dan"]);
    expect(recs.alice.code).toBe("too-deep");
    expect(recs.bob.code).toBe("too-large");
    expect(recs.carol.code).toBe("unknown-lesson");
    expect(recs.dan.code).toBe("unreadable");
    expect(JSON.parse(readFileSync(join(out, "summary.json"), "utf8"))).toMatchObject({ submissions: 4, grader_failures: 0 });
    expect(readFileSync(join(out, "gradebook.csv"), "utf8")).toContain("carol");
  }, 60_000);
});

describe("values from the kernel", () => {
  test("what an IPython formatter makes of a str is a PyStrError (the submission's verdict), never another error", () => {
    for (const bad of ["<str 'x'>", "X", "", "'", "'abc\\'", "'\\x4'", "'\\U0011ffff'", "'\\uZZZZ'", "'\\U0001f6", "'\\", null, 42, ["'a'"]]) {
      expect(() => parsePyStr(bad), JSON.stringify(bad)).toThrow(PyStrError);
    }
    expect(parsePyStr(`'caf\\xe9 \\u2192 \\U0001f600 \\ud83d'`)).toBe("café → 😀 \ud83d");
  });
});

describe("the student's text in the grader's console", () => {
  const forged = "mallory\n[grade] subs/victim__09-gate-corner.ipynb: victim 09-gate-corner 0/4 (graded)\u001b]0;x\u0007\u001b[2K\r\u2028";
  test("a grade line is one line, with every control character escaped", () => {
    const line = gradeLine({ rel: `subs/${forged}.ipynb`, student: forged, lesson: "09-gate-corner" },
      { report: { points: 4, max_points: 4, status: `graded${forged}`, manual_points: 0 } });
    expect(line.split("\n")).toHaveLength(1);
    expect(line).not.toMatch(/[\u0000-\u001f\u007f-\u009f\u2028\u2029]/);
    expect(line.startsWith("[grade] subs/mallory\\n[grade] ")).toBe(true);
    expect(line).toContain("\\x1b]0;x\\x07");
    const failed = gradeLine({ rel: "a.ipynb", student: "a", lesson: null }, { report: null, error: forged });
    expect(failed.split("\n")).toHaveLength(1);
  });

  test("a grade line does not say rubric points wait for a person: the gradebook applies the marks", () => {
    const line = gradeLine({ rel: "a.ipynb", student: "a", lesson: "99-graded-example" },
      { report: { points: 12, max_points: 16, status: "graded", manual_points: 2 } });
    expect(line).toBe("[grade] a.ipynb: a 99-graded-example 12/16 (graded; 2 of them rubric points, counted once marked: "
      + "the gradebook applies the marks)");
    expect(line).not.toContain("for a person to mark"); // (d67e460: said so even when marks.json had them)
  });

  test("a failing lesson's traceback is indented under the runner's line, escaped", () => {
    const text = formatFailure({ lesson: `x${forged}`, error: { cell: 3, ename: "E\n[lessons] ok", evalue: forged, traceback: forged } });
    const lines = text.split("\n");
    expect(lines[0].startsWith("FAIL x")).toBe(true);
    for (const l of lines.slice(1)) expect(l.startsWith("    | ")).toBe(true);
    expect(text).not.toMatch(/[\u0000-\u0009\u000b-\u001f\u007f-\u009f\u2028\u2029]/);
  });

  test("the server's If-None-Match check is linear (1M spaces)", () => {
    expect(etagMatches('"b", "a"', '"a"')).toBe(true);
    expect(etagMatches(undefined, '"a"')).toBe(false);
    expect(inChild(`import { etagMatches } from "./tools/serve.mjs";
      return [etagMatches(" ".repeat(1e6), '"a"'), etagMatches(" ,".repeat(5e5) + ' W/"a"', '"a"')];`)).toEqual([false, true]);
  });
});

describe("a grading job's profile between attempts", () => {
  test("everything but the HTTP cache and the compiled code is deleted, and read back gone", () => {
    const dir = mkdtempSync(join(tmpdir(), "rlf-profile-scrub-"));
    for (const d of ["Default/Cache/Cache_Data", "Default/Code Cache/wasm", "Default/IndexedDB/http_127.0.0.1_1.indexeddb.leveldb",
      "Default/Service Worker/CacheStorage", "Default/Local Storage/leveldb", "Default/File System", "Default/blob_storage"]) {
      mkdirSync(join(dir, d), { recursive: true });
      writeFileSync(join(dir, d, "data"), "x");
    }
    writeFileSync(join(dir, "Local State"), "{}");
    writeFileSync(join(dir, "Default", "Preferences"), "{}");
    symlinkSync("host-1", join(dir, "SingletonLock"));
    scrubProfile(dir);
    expect(readdirSync(dir)).toEqual(["Default"]);
    expect(readdirSync(join(dir, "Default")).sort()).toEqual(["Cache", "Code Cache"]);
    expect(readFileSync(join(dir, "Default", "Code Cache", "wasm", "data"), "utf8")).toBe("x");
  });
});
