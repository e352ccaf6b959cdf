import { describe, expect, test } from "vitest";
import { PROGRESS_MIME, eventsFromData, eventsFromHtml, eventsFromIopub, eventsText } from "../../site/src/shell/progress-events.js";
import {
  applyEvent, emptyProgress, eventError, exportProgress, lessonSummary, mergeProgress, overallSummary, parseProgress, summaryText,
} from "../../site/src/shell/progress-store.js";

const ev = (exercise, status, extra = {}) => ({ schema: "rlf.progress/1", type: "attempt", lesson: "06a-q", exercise, status, ...extra });

describe("progress store", () => {
  test("attempts count up, a pass sticks, the best score is kept", () => {
    let s = emptyProgress();
    s = applyEvent(s, ev("s6-a1", "incorrect", { points: 0, max_points: 2 }), "t1");
    s = applyEvent(s, ev("s6-a1", "correct", { points: 2, max_points: 2 }), "t2");
    s = applyEvent(s, ev("s6-a1", "incorrect", { points: 1, max_points: 2 }), "t3");
    expect(s.exercises["06a-q/s6-a1"]).toMatchObject({ attempts: 3, passed: true, best: 2, status: "incorrect", first: "t1", last: "t3" });
  });
  test("invalid and repeated events change nothing", () => {
    const s0 = emptyProgress();
    expect(applyEvent(s0, { ...ev("s6-a1", "correct"), schema: "x" })).toBe(s0);
    expect(applyEvent(s0, ev("s6-a1", "great"))).toBe(s0);
    expect(applyEvent(s0, ev("../../etc", "correct"))).toBe(s0);
    expect(eventError(ev("s6-a1", "correct", { points: "2" }))).toMatch(/points/);
    const s1 = applyEvent(s0, ev("s6-a1", "correct", { id: "e1" }));
    expect(applyEvent(s1, ev("s6-a1", "correct", { id: "e1" }))).toBe(s1);
  });
  test("summaries per lesson and overall; visits count as opened", () => {
    let s = emptyProgress();
    s = applyEvent(s, { schema: "rlf.progress/1", type: "visit", lesson: "06a-q" });
    s = applyEvent(s, ev("s6-a1", "correct"));
    s = applyEvent(s, ev("s6-a2", "incorrect"));
    expect(lessonSummary(s, "06a-q", ["s6-a1", "s6-a2", "s6-a3"])).toEqual({ total: 3, attempted: 2, passed: 1, recorded: 0, visited: true });
    expect(summaryText(lessonSummary(s, "06a-q"))).toBe("1 of 2 passed, 1 tried");
    const o = overallSummary(s, [{ id: "06a-q" }, { id: "04a" }]);
    expect(o).toMatchObject({ lessons: 2, visited: 1, total: 2, attempted: 2, passed: 1 });
    expect(summaryText(lessonSummary(s, "04a"))).toBe("");
  });
  test("a check run without an answer (Run all) is no attempt; a pass or a real answer stays", () => {
    let s = emptyProgress();
    s = applyEvent(s, ev("s6-a1", "unanswered"));
    s = applyEvent(s, ev("s6-a2", "unanswered"));
    expect(s.exercises).toEqual({});
    expect(summaryText(lessonSummary(s, "06a-q", ["s6-a1", "s6-a2"]))).toBe("0 of 2 passed");
    s = applyEvent(s, ev("s6-a1", "correct"), "t1");
    s = applyEvent(s, ev("s6-a1", "unanswered"), "t2"); // Run all again later
    expect(s.exercises["06a-q/s6-a1"]).toMatchObject({ attempts: 1, passed: true, status: "unanswered", last: "t2" });
    // a record kept before issue 33, where unanswered runs counted as attempts: not "tried"
    const old = { ...emptyProgress(), exercises: { "12/s12-a1": { lesson: "12", exercise: "s12-a1", attempts: 2, passed: false, status: "unanswered" } } };
    expect(summaryText(lessonSummary(old, "12", ["s12-a1", "s12-a2"]))).toBe("0 of 2 passed");
  });
  test("a graded question's recorded answer reaches the store and is said as recorded, not tried", () => {
    let s = applyEvent(emptyProgress(), { ...ev("s9-a3", "recorded"), lesson: "09" });
    s = applyEvent(s, { ...ev("s9-a1", "correct"), lesson: "09" });
    expect(s.exercises["09/s9-a3"]).toMatchObject({ attempts: 1, passed: false, status: "recorded" });
    expect(lessonSummary(s, "09", ["s9-a1", "s9-a2", "s9-a3"])).toMatchObject({ attempted: 2, passed: 1, recorded: 1 });
    expect(summaryText(lessonSummary(s, "09", ["s9-a1", "s9-a2", "s9-a3"]))).toBe("1 of 3 passed, 1 answer recorded for grading");
    const html = '<div class="rlf-check rlf-recorded" role="status"><strong style="color:#0969da">● s9-a3: recorded</strong> <span>(1 point, judged on submission)</span></div>';
    expect(eventsFromHtml(html, "09")).toEqual([{ schema: "rlf.progress/1", type: "attempt", lesson: "09", exercise: "s9-a3", status: "recorded" }]);
    // the header says what happened ("Recorded: s9-a3 unanswered" said the opposite)
    expect(eventsText([...eventsFromHtml(html, "09"), ev("s9-a2", "unanswered")]))
      .toBe("Checked: s9-a3 answer recorded, graded on submission; s9-a2 no answer yet.");
  });
  test("export then import round-trips; a foreign file is refused with a reason", () => {
    let s = applyEvent(emptyProgress(), ev("s6-a1", "correct", { points: 1, max_points: 1 }));
    const text = exportProgress(s, { studentId: "s123", now: "2026-01-01" });
    const back = parseProgress(text);
    expect(back.studentId).toBe("s123");
    expect(back.state.exercises).toEqual(s.exercises);
    expect(() => parseProgress("{}")).toThrow(/progress file/);
    expect(() => parseProgress("not json")).toThrow(/not JSON/);
  });
  test("the export carries the student's notebooks and their bases; an import takes only lesson notebooks", () => {
    const nb = { nbformat: 4, metadata: {}, cells: [{ cell_type: "code", source: "ans = 1", metadata: {}, outputs: [] }] };
    const h = "a".repeat(64);
    const text = exportProgress(emptyProgress(), { studentId: "s9", notebooks: { "lessons/04c-q-learning.ipynb": nb }, bases: { "04c-q-learning": h } });
    const back = parseProgress(text);
    expect(back.notebooks).toEqual({ "lessons/04c-q-learning.ipynb": nb });
    expect(back.bases).toEqual({ "04c-q-learning": h });
    expect(back.studentId).toBe("s9");
    // hostile or damaged entries are dropped, not written
    const bad = JSON.parse(text);
    bad.notebooks = { "../x.ipynb": nb, "lessons/a.ipynb": { cells: "no" }, "lessons/b.txt": nb, "lessons/c.ipynb": { cells: [{ cell_type: "evil" }] } };
    bad.bases = { "04c-q-learning": "not a hash" };
    bad.student_id = { not: "a string" };
    const clean = parseProgress(JSON.stringify(bad));
    expect(clean.notebooks).toEqual({});
    expect(clean.bases).toEqual({});
    expect(clean.studentId).toBeNull();
    // an older export without notebooks still imports
    expect(parseProgress(exportProgress(emptyProgress(), {})).notebooks).toEqual({});
  });
  test("merging is idempotent and keeps passes from either side", () => {
    const a = applyEvent(emptyProgress(), ev("s6-a1", "incorrect"), "t1");
    const b = applyEvent(applyEvent(emptyProgress(), ev("s6-a1", "correct"), "t2"), ev("s6-a2", "partial"), "t3");
    const m = mergeProgress(a, b);
    expect(m.exercises["06a-q/s6-a1"]).toMatchObject({ passed: true, attempts: 1, first: "t1" });
    expect(Object.keys(m.exercises)).toHaveLength(2);
    expect(mergeProgress(m, b).exercises).toEqual(m.exercises);
  });
});

describe("progress events from notebook outputs", () => {
  test("the rlf progress MIME type: an object, an array or JSON text; the lesson is filled in", () => {
    expect(eventsFromData({ [PROGRESS_MIME]: { exercise: "s6-a1", status: "correct" } }, "06a-q"))
      .toEqual([{ schema: "rlf.progress/1", type: "attempt", lesson: "06a-q", exercise: "s6-a1", status: "correct" }]);
    expect(eventsFromData({ [PROGRESS_MIME]: JSON.stringify([ev("a1", "correct"), ev("a2", "partial")]) }, "x")).toHaveLength(2);
    expect(eventsFromData({ [PROGRESS_MIME]: "{oops" }, "x")).toEqual([]);
  });
  test("the HTML rlf.grading shows today (CheckResult.html) is understood", () => {
    const html = '<div class="rlf-check rlf-partial" role="status" style="border-left:4px solid #9a6700"><strong style="color:#9a6700">◐ s6-b2: partial</strong> <span>(1.5/3 points)</span><ul><li>close</li></ul></div>';
    expect(eventsFromHtml(html, "06a-q")).toEqual([ev("s6-b2", "partial", { points: 1.5, max_points: 3 })]);
    expect(eventsFromHtml("<div>plain</div>", "06a-q")).toEqual([]);
  });
  test("iopub: display_data and execute_result count, streams do not", () => {
    const msg = (t, data) => ({ header: { msg_type: t }, content: { data } });
    expect(eventsFromIopub(msg("display_data", { [PROGRESS_MIME]: ev("s6-a1", "correct") }), "06a-q")).toHaveLength(1);
    expect(eventsFromIopub(msg("stream", { [PROGRESS_MIME]: ev("s6-a1", "correct") }), "06a-q")).toHaveLength(0);
  });
});
