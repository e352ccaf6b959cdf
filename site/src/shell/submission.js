// The notebook a student hands in: their copy with their id in metadata.rlf.student_id. Pure.

const STUDENT_ID = /^[A-Za-z0-9][A-Za-z0-9._@-]{0,63}$/;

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
// last "__" splits the two; a valid student id (STUDENT_ID) survives the name unchanged.
const safe = (s) => String(s).replace(/[^A-Za-z0-9._@-]+/g, "_");

export function submissionFileName(lessonId, studentId) {
  return `${safe(studentId)}__${safe(lessonId)}.ipynb`;
}

// {student, lesson} from a submission's file name (a path is fine; a browser's " (1)" copy suffix
// is ignored), or null when the name does not follow the convention.
export function parseSubmissionFileName(fileName) {
  const stem = String(fileName).split(/[\\/]/).pop().replace(/\.ipynb$/, "").replace(/\s*\(\d+\)$/, "");
  const cut = stem.lastIndexOf("__");
  if (cut <= 0) return null;
  const student = stem.slice(0, cut);
  const lesson = stem.slice(cut + 2);
  return lesson ? { student, lesson } : null;
}
