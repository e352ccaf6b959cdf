// The notebook a student hands in: their copy with their id in metadata.rlf.student_id. Pure.
import { PLAIN_ID, idFileStem, studentKey } from "./student-id.js";

const STUDENT_ID = PLAIN_ID; // what the page accepts: ids that are their own file name

export function normalizeStudentId(raw) {
  const id = String(raw ?? "").trim();
  return STUDENT_ID.test(id) ? id : null;
}

export function submissionNotebook(nb, { studentId, lessonId, contentHash = null, now = new Date().toISOString() }) {
  const copy = JSON.parse(JSON.stringify(nb));
  copy.metadata = copy.metadata || {};
  copy.metadata.rlf = {
    ...(copy.metadata.rlf || {}),
    student_id: studentId,
    lesson_id: lessonId,
    submitted_at: now,
    ...(contentHash ? { content_hash: contentHash } : {}),
  };
  return copy;
}

// One file-name convention for the lesson page's download and the grader (tools/grade.mjs,
// `--student-from filename`): <student id>__<lesson id>.ipynb. Lesson ids never hold "_", so the
// last "__" splits the two; a valid student id (STUDENT_ID) survives the name unchanged, any
// other becomes a bounded slug and hash (idFileStem, the same as the grader's file names).
const safe = idFileStem;

export function submissionFileName(lessonId, studentId) {
  return `${safe(studentId)}__${safe(lessonId)}.ipynb`;
}

// {student, lesson} from a submission's file name (a path is fine; a browser's " (1)" copy suffix
// is ignored), or null when the name does not follow the convention.
export function parseSubmissionFileName(fileName) {
  const base = String(fileName).split(/[\\/]/).pop().replace(/\.ipynb$/, "");
  const copy = /\(\d+\)$/.exec(base); // (not /\s*\(\d+\)$/: quadratic on a run of spaces)
  const stem = copy ? base.slice(0, copy.index).trimEnd() : base;
  const cut = stem.lastIndexOf("__");
  if (cut <= 0) return null;
  const student = stem.slice(0, cut);
  const lesson = stem.slice(cut + 2);
  return lesson ? { student, lesson } : null;
}

// ── one id per student per course ─────────────────────────────────────────────
// The id lives in one place, the course's (localStorage, set on the front page or at the first
// download), and the lesson page writes it into each notebook's identity cell
// (`set_student("...")`, metadata.rlf.kind "identity"), into metadata.rlf.student_id and into the
// file name. The grader (tools/submission-id.mjs) reads the same three and reports any
// disagreement. Pure helpers here; lesson-page.js applies them to the live notebook.
// Leading indentation is spaces and tabs only: with \s there, every line start rescanned all the
// blank lines after it (quadratic: 400k newlines took minutes). Linear as written.
const SET_STUDENT = /^([ \t]*)set_student\(\s*(["'])(.*?)\2\s*\)/m;

// The id written in a set_student("...") call of this source, or null (none, or empty).
export function idInSource(source) {
  const m = SET_STUDENT.exec(String(source ?? ""));
  return m && m[3].trim() ? m[3].trim() : null;
}

// Index of the notebook's identity cell among `cells` (nbformat JSON cells), or -1.
export function identityCellIndex(cells) {
  return (cells || []).findIndex((c) => c && c.cell_type === "code" && ((c.metadata || {}).rlf || {}).kind === "identity");
}

// The identity cell's source with `id` in its set_student call (a valid id holds no quote or
// backslash, so it is a plain Python literal). The placeholder's comment goes with it.
export function withStudentId(source, id) {
  const lit = `"${id}"`;
  const src = String(source ?? "");
  const note = "# your course id: the lesson page fills it in, change it on the front page";
  if (!SET_STUDENT.test(src)) return `set_student(${lit})  ${note}` + (src.trim() ? `\n${src}` : "");
  return src.replace(SET_STUDENT, (_, indent) => `${indent}set_student(${lit})`).replace(/#\s*YOUR STUDENT ID HERE.*$/m, note);
}

const sameId = (a, b) => studentKey(a) === studentKey(b); // the one id rule: student-id.js

// What to do with the course's id and the one in a notebook's identity cell:
//   id         the id to use (null: ask the student)
//   fillCell   write `id` into the identity cell
//   keepCourse remember `id` as the course's id
//   conflict   the two disagree: ask which one is right
export function reconcileIds(courseId, notebookId) {
  const course = normalizeStudentId(courseId);
  const inNb = normalizeStudentId(notebookId);
  if (course && inNb) return sameId(course, inNb) ? { id: course, fillCell: false, keepCourse: false, conflict: false }
    : { id: null, fillCell: false, keepCourse: false, conflict: true };
  if (course) return { id: course, fillCell: true, keepCourse: false, conflict: false };
  if (inNb) return { id: inNb, fillCell: false, keepCourse: true, conflict: false };
  return { id: null, fillCell: false, keepCourse: false, conflict: false };
}

// `nb` with its identity cell as the course ships it (in `shipped`) when the only change there
// is the id the lesson page filled in: that fill-in is the page's, not the student's edit, so
// it must not make the lesson "Edited" nor show in the differences (issue 33). Any other change
// to the cell stays visible. Returns `nb` itself when there is nothing to undo.
export function withoutFilledId(nb, shipped) {
  const cells = nb && nb.cells;
  const i = identityCellIndex(cells);
  const j = identityCellIndex(shipped && shipped.cells);
  if (i < 0 || j < 0) return nb;
  const text = (s) => [].concat(s ?? "").join("");
  const mine = text(cells[i].source);
  const course = text(shipped.cells[j].source);
  const id = idInSource(mine);
  if (!id || idInSource(course) || withStudentId(course, id).trimEnd() !== mine.trimEnd()) return nb;
  const copy = { ...nb, cells: cells.slice() };
  copy.cells[i] = { ...cells[i], source: shipped.cells[j].source };
  return copy;
}
