"""Turn the headless grader's per-submission records into the gradebook (run by tools/grade.mjs).

    python tools/gradebook.py OUT_DIR [--marks FILE ...]

Reads OUT_DIR/records/*.json (one per submission: the session's rlf.grade/1 report, or the
reason grading failed, plus what the browser runner itself observed) and writes
  OUT_DIR/gradebook.csv, gradebook.json   one row per item (see rlf.grading.gradebook)
  OUT_DIR/gradebook-canvas.csv, gradebook-moodle.csv   points per student and lesson, for an LMS
                       (--lms-points authoritative: without the advisory instant-feedback points)
  OUT_DIR/feedback/<student>__<lesson>.txt   what the student is told
  OUT_DIR/manual/<lesson>__<exercise>.csv    every rubric answer, to mark (rlf.grading.marks)
  OUT_DIR/report.html, report.json   the class report: item analysis (tools/class_report.py)
  OUT_DIR/marks.json   the instructor's marks merged so far (--marks FILE adds to it); applied
                       on every run, so marks survive re-grading into the same OUT_DIR
A missing or disagreeing student id (the runner's `identity` problems) is an error verdict, so
it shows in the gradebook's `errors` column.
"""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "py"))
from rlf.grading.gradebook import LMS_POINTS, lms_csv, write_csv, write_json  # noqa: E402
from rlf.grading.marks import MarksError, apply_marks, load_marks, merge_marks, save_marks, write_manual_exports  # noqa: E402
from rlf.grading.results import GradeReport, Verdict, clean_data  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from class_report import write_class_report  # noqa: E402


def identity_verdicts(rec: dict) -> list[Verdict]:
    return [Verdict("student-id", "error", msg) for msg in rec.get("identity") or []]


def report_of(rec: dict) -> GradeReport:
    if rec.get("report") is None:
        # the runner caught the submission forging its own results: flagged, not just rejected
        forged = rec.get("code") == "fake-grader-output"
        return GradeReport(lesson=rec.get("lesson") or "?", student=rec.get("student") or "?",
                           status="tampered" if forged else "rejected",
                           verdicts=[Verdict(rec.get("code", "grader-error"), "tamper" if forged else "error", rec["error"])]
                           + identity_verdicts(rec))
    rep = GradeReport.from_dict(rec["report"])
    # Tamper zeroing, skip reasons and the runner's snapshots are the judge's (rlf.grading.judge);
    # the record only adds what is about the file itself.
    rep.verdicts.extend(identity_verdicts(rec))
    if rec.get("truncated"):
        rep.verdicts.append(Verdict("output-truncated", "warning", "output beyond the limit was dropped"))
    return rep


def main(out: Path, marks_files=(), lms_points: str = "all") -> int:
    batch = out / "batch.json"  # this batch's records (an earlier batch may have left others)
    if batch.exists():
        paths = [out / "records" / n for n in json.loads(batch.read_text())["records"]]
    else:
        paths = sorted((out / "records").glob("*.json"))
    records = [clean_data(json.loads(p.read_text())) for p in paths]
    reports = [report_of(r) for r in records]
    # Two files for one student and lesson: the LMS exports keep only one, so neither is silently
    # the grade; both are flagged for a person (a student id is what the file says it is).
    seen: dict[tuple, list[int]] = {}
    for i, rep in enumerate(reports):
        seen.setdefault((rep.student, rep.lesson), []).append(i)
    for (student, lesson), idx in seen.items():
        if len(idx) > 1:
            files = ", ".join(str(records[i].get("file")) for i in idx)
            for i in idx:
                reports[i].verdicts.append(Verdict("duplicate-submission", "error",
                                                   f"{len(idx)} submissions of {lesson} for {student} in this batch ({files}); "
                                                   "the exports keep the last one: check which one counts"))
    store = out / "marks.json"
    try:
        marks = load_marks(store) if store.exists() else {}
        for f in marks_files:
            new = load_marks(f)
            marks = merge_marks(marks, new)
            print(f"[grade] {len(new)} marks from {f}", flush=True)
    except MarksError as e:
        print(f"[grade] marks not merged, nothing changed:\n{e}", file=sys.stderr, flush=True)
        return 1
    if marks_files:
        save_marks(marks, store)
    for note in apply_marks(reports, marks, {i: r.get("lesson") for i, r in enumerate(records)}):
        print(f"[grade] {note}", flush=True)
    waiting = sum(1 for rep in reports for r in rep.results if r.kind == "rubric" and r.status == "manual")
    if waiting:
        print(f"[grade] {waiting} rubric answers await a mark: see {out / 'manual'}/", flush=True)
    write_csv(reports, out / "gradebook.csv")
    write_json(reports, out / "gradebook.json")
    for shape in ("canvas", "moodle"):
        (out / f"gradebook-{shape}.csv").write_text(lms_csv(reports, shape, lms_points), encoding="utf-8", errors="replace")
    write_manual_exports(reports, out / "manual")
    fb = out / "feedback"
    if fb.exists():  # written afresh: marks change what students are told
        for old in fb.glob("*.txt"):
            old.unlink()
    fb.mkdir(exist_ok=True)
    used: set[Path] = set()  # (not what is on disk: a rerun writes the same files again)
    for rec, rep in zip(records, reports):
        name = re.sub(r"[^A-Za-z0-9._-]+", "_", f"{rep.student}__{rep.lesson}")
        path, n = fb / f"{name}.txt", 1
        while path in used:  # the same student and lesson twice in one batch: keep both
            n += 1
            path = fb / f"{name}-{n}.txt"
        used.add(path)
        path.write_text(rep.text() + f"\n(file: {rec.get('file')})\n", encoding="utf-8", errors="replace")
    report = write_class_report(reports, out)
    print(f"[grade] class report (item analysis): {report}", flush=True)
    return 0


if __name__ == "__main__":
    import argparse

    ap = argparse.ArgumentParser(prog="python tools/gradebook.py")
    ap.add_argument("out", type=Path)
    ap.add_argument("--marks", action="append", default=[], help="a CSV or JSON file of rubric marks")
    ap.add_argument("--lms-points", choices=LMS_POINTS, default="all",
                    help="points in the LMS exports: all, or without the advisory (instant-feedback) exercises")
    args = ap.parse_args()
    sys.exit(main(args.out, args.marks, args.lms_points))
