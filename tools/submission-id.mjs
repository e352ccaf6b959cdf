// Who handed a notebook in. Three places can name the student: metadata.rlf.student_id (the
// lesson page's Download submission), the file name (<student>__<lesson>.ipynb, the same
// convention as the download: site/src/shell/submission.js) and the notebook's identity cell
// (set_student("...")). The grader takes one (--student-from) and reports every missing or
// disagreeing one as a problem, which goes into the gradebook's `errors` column: a wrong id
// means another student's parameters and option order, so it must never pass silently.
import { basename } from "node:path";
import { idInSource, parseSubmissionFileName } from "../site/src/shell/submission.js";
import { studentKey } from "../site/src/shell/student-id.js";

const norm = studentKey; // the one id rule (py/rlf/grading/ids.py is its twin)
const text = (s) => (typeof s === "string" && s.trim() ? s.trim() : null);

// The id in the identity cell's set_student("..."), or null (none, empty, or not a plain string).
export function identityCellId(nb) {
  const cells = (nb && Array.isArray(nb.cells) ? nb.cells : []).filter((c) => c && c.cell_type === "code");
  const ident = cells.filter((c) => ((c.metadata || {}).rlf || {}).kind === "identity");
  for (const c of ident.length ? ident : cells) {
    const id = idInSource(typeof c.source === "string" ? c.source
      : Array.isArray(c.source) ? c.source.filter((x) => typeof x === "string").join("") : "");
    if (id) return text(id);
  }
  return null;
}

export function whoSubmitted(file, nb, studentFrom = "metadata") {
  const meta = (nb && nb.metadata && nb.metadata.rlf) || {};
  const fromMeta = text(meta.student_id);
  const fromName = text(parseSubmissionFileName(file)?.student);
  const fromCell = identityCellId(nb);
  const problems = [];
  const convention = "<student id>__<lesson id>.ipynb, as the lesson page downloads it";
  let student;
  if (studentFrom === "filename") {
    student = fromName ?? fromMeta;
    if (!fromName) problems.push(`the file name ${basename(file)} does not follow ${convention}`
      + (fromMeta ? `; graded as ${fromMeta} from metadata.rlf.student_id` : ""));
  } else {
    student = fromMeta ?? fromName;
    if (!fromMeta) problems.push("no student id in metadata.rlf.student_id (not downloaded with the lesson page's "
      + `Download submission?)${fromName ? `; graded as ${fromName} from the file name` : ""}`);
  }
  if (!student) {
    student = fromCell ?? basename(file, ".ipynb");
    problems.push(`no student id found; graded as ${student} (${fromCell ? "from set_student" : "the file name"}): check by hand`);
  }
  const named = [["metadata.rlf.student_id", fromMeta], ["the file name", fromName], ["set_student(...)", fromCell]]
    .filter(([, v]) => v);
  if (new Set(named.map(([, v]) => norm(v))).size > 1) {
    problems.push(`the student ids disagree: ${named.map(([w, v]) => `${w} says ${v}`).join(", ")}; graded as ${student}, `
      + "whose parameters and option order may differ from what the student saw");
  }
  return { student, problems };
}
