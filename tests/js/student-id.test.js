// The one student-id rule in JavaScript (site/src/shell/student-id.js) against the vectors that
// py/rlf/grading/ids.py wrote (tests/fixtures/student-ids.json; tests/py/test_student_ids.py
// checks Python against the same file and compares the two languages on every code point).
import { createHash } from "node:crypto";
import { readFileSync } from "node:fs";
import { describe, expect, it } from "vitest";
import { PLAIN_ID, idFileStem, jsonText, printable, sha256Hex, studentIdProblem, studentKey } from "../../site/src/shell/student-id.js";
import { parseSubmissionFileName, reconcileIds, submissionFileName } from "../../site/src/shell/submission.js";
import { whoSubmitted } from "../../tools/submission-id.mjs";

const { vectors } = JSON.parse(readFileSync(new URL("../fixtures/student-ids.json", import.meta.url), "utf8"));

describe("student ids: one rule, the same in Python and JavaScript", () => {
  it("gives every shared vector its key, problem and file-name stem", () => {
    expect(vectors.length).toBeGreaterThan(40);
    const got = vectors.map((v) => ({ id: v.id, key: studentKey(v.id), problem: studentIdProblem(v.id), stem: idFileStem(v.id) }));
    expect(got).toEqual(vectors);
  });

  it("folds roß with ross, keeps ı apart from i, and flags empty and control-character ids", () => {
    expect(studentKey("roß")).toBe(studentKey("ROSS"));
    expect(studentKey("Σίσυφος")).toBe("σίσυφοσ"); // no final-sigma context, as Python's casefold
    expect(studentKey("ıi")).not.toBe(studentKey("ii"));
    expect(studentIdProblem(" \t")).toBe("empty");
    expect(studentIdProblem("bob\u202e")).toBe("control");
    expect(studentKey("a\x1b[2J")).toBe("a\\x1b[2j");
  });

  it("names files after plain ids, and bounds and tells apart every other one (with its '@' kept)", () => {
    expect(idFileStem("a.b@uni-x")).toBe("a.b@uni-x");
    expect(PLAIN_ID.test("a\n")).toBe(false);
    const long = idFileStem("é".repeat(300));
    expect(long.length).toBeLessThanOrEqual(51);
    expect(new Set(["a b", "a_b", "a/b", "a\u00a0b", "A b"].map(idFileStem)).size).toBe(5);
  });

  it("escapes control characters but those it is told to keep", () => {
    expect(printable("ok\x1b[31m\n\u2028")).toBe("ok\\x1b[31m\\x0a\\u2028");
    expect(printable("a\nb", "\n")).toBe("a\nb");
    expect(printable("\u{e0041}")).toBe("\\u{e0041}"); // lower case: a key folds to itself
  });

  it("hashes like node:crypto's SHA-256", () => {
    let seed = 30;
    const rand = () => ((seed = (seed * 1103515245 + 12345) % 2 ** 31) / 2 ** 31);
    for (let n = 0; n < 300; n++) {
      const bytes = Uint8Array.from({ length: Math.floor(rand() * 200) }, () => Math.floor(rand() * 256));
      expect(sha256Hex(bytes)).toBe(createHash("sha256").update(bytes).digest("hex"));
    }
  });

  it("is the rule of the page's download name and of the grader's id check", () => {
    // the grader's check compares keys: one spelling under NFKC + casefold is no disagreement
    const nb = (id) => ({ metadata: { rlf: { student_id: id } }, cells: [] });
    expect(whoSubmitted("subs/ross__04c-q.ipynb", nb("Roß"), "metadata")).toEqual({ student: "Roß", problems: [] });
    expect(whoSubmitted("subs/ross__04c-q.ipynb", nb("ＲＯＳＳ"), "metadata").problems).toEqual([]);
    expect(whoSubmitted("subs/rose__04c-q.ipynb", nb("Roß"), "metadata").problems[0]).toMatch(/the student ids disagree/);
    expect(reconcileIds("Alice", "alice")).toMatchObject({ id: "Alice", conflict: false });
    // a page id (with its "@") is its own file name and reads back; any other is bounded
    expect(parseSubmissionFileName(submissionFileName("04c-q", "a.b@uni-x"))).toEqual({ student: "a.b@uni-x", lesson: "04c-q" });
    expect(submissionFileName("04c-q", "x".repeat(300)).length).toBeLessThan(70);
  });
});

describe("jsonText: the records' JSON (tools/grade.mjs)", () => {
  it("escapes C1, bidi and the other format characters JSON.stringify leaves raw, and keeps the data", () => {
    const rec = { student: "eve\n\x1b[2K\x9b", answer: "ok \u202eevil\u2066\u2028", tag: "\u{e0001}", fine: "é😀名" };
    const raw = /[\x7f-\x9f\u200b-\u200f\u2028-\u202e\u2066-\u2069\u{e0001}]/u;
    expect(JSON.stringify(rec, null, 1)).toMatch(raw); // what JSON alone writes
    const text = jsonText(rec, 1);
    expect(text).not.toMatch(raw);
    expect(JSON.parse(text)).toEqual(rec);
    expect(text).toContain('"answer": "ok \\u202eevil\\u2066\\u2028"');
    expect(text).toContain('"tag": "\\udb40\\udc01"');
    expect(text).toContain('"fine": "é😀名"');
  });
});
