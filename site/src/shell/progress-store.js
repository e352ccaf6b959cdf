// The student's progress: which exercises were attempted and passed, per lesson and overall.
// Pure state transitions; the page keeps the state in localStorage (see storage.js).
// Events follow the "rlf.progress/1" protocol documented in README.md.

export const EVENT_SCHEMA = "rlf.progress/1";
export const STORE_SCHEMA = "rlf.progress-store/1";
export const EXPORT_SCHEMA = "rlf.progress-export/1";

// "recorded": a graded question's answer was read and kept; the course grader judges it on
// submission. "unanswered": the check ran with no answer yet, which is no attempt (issue 33).
export const STATUSES = ["correct", "partial", "incorrect", "unanswered", "error", "manual", "recorded"];
const ID = /^[A-Za-z0-9][A-Za-z0-9._-]{0,79}$/;

export function emptyProgress() {
  return { schema: STORE_SCHEMA, exercises: {}, visited: {}, seen: [] };
}

// Check an event; returns an error message, or null when it is valid.
export function eventError(e) {
  if (!e || typeof e !== "object") return "not an object";
  if (e.schema !== EVENT_SCHEMA) return `schema is not ${EVENT_SCHEMA}`;
  if (e.type === "visit") return ID.test(e.lesson || "") ? null : "bad lesson id";
  if (e.type !== "attempt") return `unknown type ${e.type}`;
  if (!ID.test(e.lesson || "")) return "bad lesson id";
  if (!ID.test(e.exercise || "")) return "bad exercise id";
  if (!STATUSES.includes(e.status)) return `unknown status ${e.status}`;
  for (const k of ["points", "max_points"]) {
    if (e[k] !== undefined && !(typeof e[k] === "number" && Number.isFinite(e[k]))) return `${k} is not a number`;
  }
  return null;
}

const key = (lesson, exercise) => `${lesson}/${exercise}`;

// Apply one event and return the new state (the old one is not changed). Invalid or repeated
// events (same `id`) leave the state as it is.
export function applyEvent(state, event, now = new Date().toISOString()) {
  if (eventError(event)) return state;
  if (event.id && state.seen.includes(event.id)) return state;
  const next = { ...state, exercises: { ...state.exercises }, visited: { ...state.visited } };
  if (event.id) next.seen = [...state.seen, event.id].slice(-200);
  const time = typeof event.time === "string" ? event.time : now;
  if (event.type === "visit") {
    next.visited[event.lesson] = time;
    return next;
  }
  const k = key(event.lesson, event.exercise);
  if (event.status === "unanswered") { // a check run without an answer (Run all): no attempt
    if (state.exercises[k]) next.exercises[k] = { ...state.exercises[k], status: "unanswered", last: time };
    return next;
  }
  const old = state.exercises[k] || { lesson: event.lesson, exercise: event.exercise, attempts: 0, passed: false, first: time };
  const points = event.points ?? null;
  next.exercises[k] = {
    ...old,
    attempts: old.attempts + 1,
    status: event.status,
    passed: old.passed || event.status === "correct",
    best: points === null ? old.best ?? null : Math.max(points, old.best ?? -Infinity),
    max_points: event.max_points ?? old.max_points ?? null,
    last: time,
  };
  return next;
}

// Per-lesson summary. `expected` (optional) lists the lesson's exercise ids, when the build
// provides them (lessons.json `exercises`), so untouched exercises count too.
export function lessonSummary(state, lessonId, expected = []) {
  const rows = Object.values(state.exercises).filter((x) => x.lesson === lessonId);
  const ids = new Set([...expected, ...rows.map((r) => r.exercise)]);
  // answered at least once (a record from before issue 33 may count unanswered runs as attempts)
  const answered = rows.filter((r) => r.attempts > 0 && (r.passed || r.status !== "unanswered"));
  const passed = rows.filter((r) => r.passed).length;
  const recorded = answered.filter((r) => !r.passed && r.status === "recorded").length;
  return { total: ids.size, attempted: answered.length, passed, recorded, visited: Boolean(state.visited[lessonId]) };
}

export function overallSummary(state, lessons) {
  const per = lessons.map((l) => ({ id: l.id, ...lessonSummary(state, l.id, l.exercises || []) }));
  const sum = (k) => per.reduce((a, p) => a + p[k], 0);
  return {
    lessons: lessons.length,
    visited: per.filter((p) => p.visited).length,
    total: sum("total"),
    attempted: sum("attempted"),
    passed: sum("passed"),
    recorded: sum("recorded"),
    per,
  };
}

export function summaryText(s) {
  if (!s.total) return s.visited ? "opened" : "";
  const recorded = s.recorded || 0;
  const tried = s.attempted - s.passed - recorded;
  return `${s.passed} of ${s.total} passed` + (recorded ? `, ${recorded} answer${recorded === 1 ? "" : "s"} recorded for grading` : "")
    + (tried > 0 ? `, ${tried} tried` : "");
}

// A downloadable file of the whole course record: progress, the student id, and the
// student's own copies of the lessons (`notebooks`: {path: notebook}) with the shipped
// version each started from (`bases`: {lessonId: nbhash}), so a new browser gets the work
// the progress describes, not only the ticks.
export function exportProgress(state, { studentId = null, notebooks = {}, bases = {}, now = new Date().toISOString() } = {}) {
  return JSON.stringify({ schema: EXPORT_SCHEMA, exported: now, student_id: studentId, progress: state, notebooks, bases }, null, 1);
}

const NOTEBOOK_PATH = /^lessons\/[A-Za-z0-9][A-Za-z0-9._-]{0,79}\.ipynb$/;
const HASH = /^[0-9a-f]{64}$/;

// The notebooks of an export that look like notebooks, at lesson paths only (an import must
// not write anywhere else in the student's drive).
export function importedNotebooks(data) {
  const out = {};
  const nbs = data && typeof data.notebooks === "object" && data.notebooks ? data.notebooks : {};
  for (const [path, nb] of Object.entries(nbs)) {
    if (NOTEBOOK_PATH.test(path) && nb && typeof nb === "object" && Array.isArray(nb.cells)
      && nb.cells.every((c) => c && ["code", "markdown", "raw"].includes(c.cell_type))) out[path] = nb;
  }
  return out;
}

function validState(p) {
  return p && p.schema === STORE_SCHEMA && p.exercises && typeof p.exercises === "object" && p.visited && typeof p.visited === "object";
}

// Read a state from stored or imported text; throws with a clear message when it is not one.
export function parseProgress(text) {
  let data;
  try {
    data = JSON.parse(text);
  } catch {
    throw new Error("this file is not JSON");
  }
  const state = data && data.schema === EXPORT_SCHEMA ? data.progress : data;
  if (!validState(state)) throw new Error(`this file is not an ${EXPORT_SCHEMA} progress file`);
  const clean = emptyProgress();
  for (const [k, x] of Object.entries(state.exercises)) {
    if (!x || !ID.test(x.lesson || "") || !ID.test(x.exercise || "") || key(x.lesson, x.exercise) !== k) continue;
    clean.exercises[k] = {
      lesson: x.lesson, exercise: x.exercise,
      attempts: Number.isInteger(x.attempts) && x.attempts >= 0 ? x.attempts : 0,
      passed: x.passed === true,
      status: STATUSES.includes(x.status) ? x.status : "incorrect",
      best: typeof x.best === "number" ? x.best : null,
      max_points: typeof x.max_points === "number" ? x.max_points : null,
      first: String(x.first || ""), last: String(x.last || ""),
    };
  }
  for (const [lesson, t] of Object.entries(state.visited)) if (ID.test(lesson)) clean.visited[lesson] = String(t);
  const exported = data.schema === EXPORT_SCHEMA;
  const bases = {};
  if (exported && data.bases && typeof data.bases === "object") {
    for (const [lesson, h] of Object.entries(data.bases)) if (ID.test(lesson) && HASH.test(String(h))) bases[lesson] = h;
  }
  const studentId = exported && typeof data.student_id === "string" ? data.student_id : null;
  return { state: clean, studentId, notebooks: exported ? importedNotebooks(data) : {}, bases };
}

// Merge two states (an import into what the browser has): attempts add up per exercise
// only when they are from different histories, so importing the same file twice is harmless:
// we keep the larger attempt count, passed if either passed, the best score, the latest time.
export function mergeProgress(a, b) {
  const out = { ...emptyProgress(), exercises: { ...a.exercises }, visited: { ...a.visited }, seen: [...(a.seen || [])] };
  for (const [k, x] of Object.entries(b.exercises)) {
    const y = out.exercises[k];
    if (!y) {
      out.exercises[k] = { ...x };
      continue;
    }
    const later = (x.last || "") > (y.last || "") ? x : y;
    out.exercises[k] = {
      ...later,
      attempts: Math.max(x.attempts, y.attempts),
      passed: x.passed || y.passed,
      best: x.best === null ? y.best : y.best === null ? x.best : Math.max(x.best, y.best),
      first: [x.first, y.first].filter(Boolean).sort()[0] || "",
    };
  }
  for (const [l, t] of Object.entries(b.visited)) if (!out.visited[l] || out.visited[l] < t) out.visited[l] = t;
  return out;
}
