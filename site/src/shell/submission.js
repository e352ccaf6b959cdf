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

export function submissionFileName(lessonId, studentId) {
  const safe = (s) => String(s).replace(/[^A-Za-z0-9._-]+/g, "_");
  return `${safe(lessonId)}-${safe(studentId)}.ipynb`;
}
