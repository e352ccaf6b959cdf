import { readFileSync } from "node:fs";
import { describe, expect, test } from "vitest";
import { canonicalCells, compareNotebooks, hashNotebook, lessonState, lineDiff, normalizeSource, summarizeChanges } from "../../site/src/shell/notebook-diff.js";
import { assetsInHtml, deployVersion, formatMegabytes, importsInJs, offlinePlan, precacheBytes, precachePaths } from "../../site/src/shell/offline-list.js";
import { parseStopText, stopRequestText } from "../../site/src/shell/stop-protocol.js";
import { idInSource, identityCellIndex, normalizeStudentId, parseSubmissionFileName, reconcileIds, submissionFileName, submissionNotebook, withStudentId, withoutFilledId } from "../../site/src/shell/submission.js";
import { identityCellId } from "../../tools/submission-id.mjs";

const cell = (id, source, type = "code", extra = {}) => ({ id, cell_type: type, source, metadata: {}, ...extra });
const nb = (...cells) => ({ nbformat: 4, nbformat_minor: 5, metadata: { rlf: { title: "t" } }, cells });

describe("content hash", () => {
  test("outputs, counts, metadata and trailing whitespace do not change it; a source edit does", async () => {
    const a = nb(cell("c1", ["x = 1\n", "print(x)  \n"]), cell("m1", "# Title", "markdown"));
    const b = nb(cell("c1", "x = 1\r\nprint(x)\n\n", "code", { outputs: [{ output_type: "stream", text: "1" }], execution_count: 3 }),
      cell("m1", "# Title\n", "markdown"));
    b.metadata.kernelspec = { name: "python" };
    expect(await hashNotebook(a)).toBe(await hashNotebook(b));
    expect(await hashNotebook(a)).toMatch(/^[0-9a-f]{64}$/);
    const c = nb(cell("c1", "x = 2\nprint(x)"), cell("m1", "# Title", "markdown"));
    expect(await hashNotebook(c)).not.toBe(await hashNotebook(a));
    expect(canonicalCells(a)).toBe('[["code","x = 1\\nprint(x)"],["markdown","# Title"]]');
    expect(normalizeSource(["a \n", "b\t\n\n"])).toBe("a\nb");
  });
});

describe("comparing the student's copy with the course's", () => {
  const original = nb(cell("a", "one"), cell("b", "two"), cell("c", "three"), cell("d", "four"));
  test("cells pair by id: modified, added, removed are placed where they were", () => {
    const student = nb(cell("a", "one"), cell("new", "mine"), cell("b", "TWO"), cell("d", "four"));
    const rows = compareNotebooks(original, student);
    expect(rows.map((r) => [r.status, r.original?.id ?? null, r.student?.id ?? null])).toEqual([
      ["same", "a", "a"], ["added", null, "new"], ["modified", "b", "b"], ["removed", "c", null], ["same", "d", "d"],
    ]);
    expect(summarizeChanges(rows)).toEqual({ modified: 1, added: 1, removed: 1 });
  });
  test("without ids, identical cells still pair (LCS)", () => {
    const o = nb(cell(undefined, "one"), cell(undefined, "two"));
    const s = nb(cell(undefined, "zero"), cell(undefined, "one"), cell(undefined, "two"));
    expect(compareNotebooks(o, s).map((r) => r.status)).toEqual(["added", "same", "same"]);
  });
  test("line diff marks the course's lines - and the student's +", () => {
    expect(lineDiff("a\nb\nc", "a\nB\nc\nd")).toEqual([
      { op: " ", text: "a" }, { op: "-", text: "b" }, { op: "+", text: "B" }, { op: " ", text: "c" }, { op: "+", text: "d" },
    ]);
  });
  test("the three-way state: pristine, edited, course updated (edited or not)", () => {
    expect(lessonState({ shipped: "v1", stored: null, base: null })).toBe("pristine");
    expect(lessonState({ shipped: "v1", stored: "v1", base: "v0" })).toBe("pristine");
    expect(lessonState({ shipped: "v1", stored: "mine", base: "v1" })).toBe("modified");
    expect(lessonState({ shipped: "v2", stored: "v1", base: "v1" })).toBe("stale-unedited");
    expect(lessonState({ shipped: "v2", stored: "mine", base: "v1" })).toBe("update-available");
    expect(lessonState({ shipped: "v2", stored: "mine", base: null })).toBe("update-available");
  });
});

describe("submission", () => {
  test("the student id goes into metadata.rlf.student_id; the original is not changed", () => {
    const original = nb(cell("a", "x"));
    const sub = submissionNotebook(original, { studentId: "s1234567", lessonId: "06a-q", contentHash: "abc", now: "T" });
    expect(sub.metadata.rlf).toEqual({ title: "t", student_id: "s1234567", lesson_id: "06a-q", submitted_at: "T", content_hash: "abc" });
    expect(original.metadata.rlf.student_id).toBeUndefined();
    expect(submissionFileName("06a-q", "a b/c")).toBe("a_b_c~539138d518__06a-q.ipynb"); // slug + hash: student-id.js
  });
  test("the download's file name and the grader's reading of it agree", () => {
    for (const id of ["bob", "s1234567", "a.b@uni-x", "x__y", "Alice-2"]) {
      for (const lesson of ["16-extra-practice", "04c-q-learning", "09-gate-corner"]) {
        const name = submissionFileName(lesson, id);
        expect(parseSubmissionFileName(name)).toEqual({ student: id, lesson });
        expect(parseSubmissionFileName(`subs/week 3/${name.replace(".ipynb", " (1).ipynb")}`)).toEqual({ student: id, lesson });
      }
    }
    expect(submissionFileName("16-extra-practice", "bob")).toBe("bob__16-extra-practice.ipynb");
    expect(parseSubmissionFileName("16-extra-practice-bob.ipynb")).toBeNull(); // the old convention
    expect(parseSubmissionFileName("__04c-q.ipynb")).toBeNull();
  });
  test("student ids: trimmed; spaces, slashes and empty ids refused", () => {
    expect(normalizeStudentId("  s123 ")).toBe("s123");
    expect(normalizeStudentId("a.b@uni-x")).toBe("a.b@uni-x");
    expect(normalizeStudentId("a b")).toBeNull();
    expect(normalizeStudentId("")).toBeNull();
    expect(normalizeStudentId("../x")).toBeNull();
  });
});

describe("offline list and stop flag", () => {
  test("every lesson, the Pyodide core and every locked package, the pages and their assets", () => {
    const paths = precachePaths({
      lessons: [{ path: "lessons/a.ipynb" }],
      lock: { packages: { numpy: { file_name: "numpy-2.0.2-cp312.whl" }, far: { file_name: "https://x/y.whl" } } },
      assets: assetsInHtml('<script type="module" src="./assets/index-abc.js"></script><link rel="stylesheet" href="./assets/s-1.css"><a href="https://x">'),
    });
    for (const p of ["index.html", "lesson.html", "lessons.json", "lite/files/lessons/a.ipynb", "lite/static/pyodide/pyodide.asm.wasm",
      "lite/static/pyodide/numpy-2.0.2-cp312.whl", "assets/index-abc.js", "assets/s-1.css", "lite/notebooks/index.html"]) expect(paths).toContain(p);
    expect(paths.some((p) => p.includes("https"))).toBe(false);
    expect(precachePaths({ manifest: { schema: "rlf.precache/1", files: [{ path: "lite/build/1.js" }] } })).toContain("lite/build/1.js");
    expect(deployVersion("a", "b")).not.toBe(deployVersion("a", "c"));
  });
  test("a script's imports resolve against its own path and stay in the site", () => {
    const js = 'import{n}from"../assets/viz-CHF.js";const p=()=>import("./plotly-basic.min-DQ.js");fetch("https://x/y.js")';
    expect(importsInJs(js, "viz/rlf-viz.js")).toEqual(["assets/viz-CHF.js", "viz/plotly-basic.min-DQ.js"]);
    expect(importsInJs('import("./plotly-basic.min-DQ.js")', "assets/viz-CHF.js")).toEqual(["assets/plotly-basic.min-DQ.js"]);
    // the service worker's URL in offline.js is not mistaken for an import of assets/sw.js (a 404)
    const offlineSrc = readFileSync(new URL("../../site/src/shell/offline.js", import.meta.url), "utf8");
    expect(offlineSrc).toMatch(/new URL\("sw\.js", location\.href\)/);
    expect(importsInJs(offlineSrc, "assets/submission-x.js").filter((p) => p.endsWith("sw.js"))).toEqual([]);
    expect(importsInJs('new URL("./sw.js", location.href)', "assets/submission-x.js")).toEqual(["assets/sw.js"]); // the old spelling
  });
  test("stop flag text round-trips; empty or foreign text is no request", () => {
    expect(parseStopText(stopRequestText("tok", 5))).toEqual({ schema: "rlf.stop/1", token: "tok", requested: 5 });
    expect(parseStopText("")).toBeNull();
    expect(parseStopText('{"token":"x"}')).toBeNull();
  });
});

describe("the offline copy: its size and when it starts by itself (issue 18)", () => {
  test("sums the deploy's bytes and says them in MB", () => {
    const m = { schema: "rlf.precache/1", files: [{ path: "a", bytes: 60_400_000 }, { path: "b", bytes: 700_000 }, { path: "c" }] };
    expect(precacheBytes(m)).toBe(61_100_000);
    expect(formatMegabytes(precacheBytes(m))).toBe("61 MB");
    expect(precacheBytes({ files: [] })).toBeNull();
    expect(formatMegabytes(null)).toBe("");
  });
  test("starts by itself on an ordinary connection, asks on mobile data or data saver, and keeps a no", () => {
    expect(offlinePlan({})).toBe("auto");
    expect(offlinePlan({ connection: { type: "wifi", effectiveType: "4g", saveData: false } })).toBe("auto");
    expect(offlinePlan({ connection: { saveData: true } })).toBe("ask");
    expect(offlinePlan({ connection: { type: "cellular" } })).toBe("ask");
    expect(offlinePlan({ connection: { effectiveType: "slow-2g" } })).toBe("ask");
    expect(offlinePlan({ choice: "yes", connection: { type: "cellular" } })).toBe("auto");
    expect(offlinePlan({ choice: "no" })).toBe("declined");
  });
});

describe("one student id per course (issue 17)", () => {
  const it = test;
  const placeholder = 'set_student("")  # YOUR STUDENT ID HERE (between the quotes)';

  it("reads the id of a set_student call, and nothing from a blank or missing one", () => {
    expect(idInSource('set_student("stud-042")')).toBe("stud-042");
    expect(idInSource("  set_student( 'bob' )  # mine")).toBe("bob");
    expect(idInSource(placeholder)).toBe(null);
    expect(idInSource("print('hi')")).toBe(null);
  });

  it("writes the course id into the identity cell, and what it writes reads back the same everywhere", () => {
    const filled = withStudentId(placeholder, "stud-042");
    expect(filled).toMatch(/^set_student\("stud-042"\)  # your course id/);
    expect(filled).not.toContain("YOUR STUDENT ID HERE");
    expect(idInSource(filled)).toBe("stud-042");
    // the grader's reader (tools/submission-id.mjs) sees the same id
    const nb = { cells: [{ cell_type: "code", metadata: { rlf: { kind: "identity" } }, source: filled }] };
    expect(identityCellId(nb)).toBe("stud-042");
    expect(identityCellIndex(nb.cells)).toBe(0);
    expect(withStudentId('set_student("old")', "new")).toBe('set_student("new")');
    expect(withStudentId("", "a1")).toMatch(/^set_student\("a1"\)/);
    expect(withStudentId(filled, "stud-042")).toBe(filled); // nothing to change
  });

  it("decides between the course's id and the notebook's", () => {
    expect(reconcileIds("s1", null)).toEqual({ id: "s1", fillCell: true, keepCourse: false, conflict: false });
    expect(reconcileIds(null, "s2")).toEqual({ id: "s2", fillCell: false, keepCourse: true, conflict: false });
    expect(reconcileIds("S1", "s1")).toMatchObject({ id: "S1", conflict: false, fillCell: false });
    expect(reconcileIds("s1", "s2")).toMatchObject({ id: null, conflict: true });
    expect(reconcileIds(null, null)).toMatchObject({ id: null, conflict: false });
    // an id the course would refuse counts as none
    expect(reconcileIds(null, "has space")).toMatchObject({ id: null, conflict: false });
  });
  it("the id the page fills in is not the student's edit; any other change to that cell is (issue 33)", async () => {
    const cell = (source) => ({ cell_type: "code", metadata: { rlf: { kind: "identity" } }, source, outputs: [] });
    const shipped = { cells: [{ cell_type: "markdown", source: "# L", metadata: {} }, cell(placeholder)] };
    const filled = { cells: [shipped.cells[0], cell(withStudentId(placeholder, "stud-042"))] };
    const undone = withoutFilledId(filled, shipped);
    expect(await hashNotebook(undone)).toBe(await hashNotebook(shipped));
    expect(compareNotebooks(shipped, undone).every((r) => r.status === "same")).toBe(true);
    expect(filled.cells[1].source).toMatch(/stud-042/); // the live notebook is not changed
    const edited = { cells: [shipped.cells[0], cell(withStudentId(placeholder, "stud-042") + "\nprint('mine')")] };
    expect(withoutFilledId(edited, shipped)).toBe(edited);
    expect(await hashNotebook(withoutFilledId(edited, shipped))).not.toBe(await hashNotebook(shipped));
    expect(withoutFilledId(shipped, shipped)).toBe(shipped); // no id: nothing to undo
  });
});

