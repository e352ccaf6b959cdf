"""Turn the headless grader's per-submission records into the gradebook (run by tools/grade.mjs).

    python tools/gradebook.py OUT_DIR [--marks FILE ...]

Reads OUT_DIR/records/*.json (one per submission: the session's rlf.grade/1 report, or the
reason grading failed, plus what the browser runner itself observed) and writes
  OUT_DIR/gradebook.csv, gradebook.json   one row per item (see rlf.judge.gradebook)
  OUT_DIR/gradebook-canvas.csv, gradebook-moodle.csv   points per student and lesson, for an LMS:
                       the authoritative points only (--lms-points all: the advisory ones too)
  OUT_DIR/gradebook-advisory.csv   the advisory (instant-feedback) points, apart
  OUT_DIR/feedback/<student>__<lesson>.txt   what the student is told (a plain id is its own
                       name; any other a bounded slug and hash: rlf.grading.ids.id_file_stem)
  OUT_DIR/manual/<lesson>__<exercise>.csv    every rubric answer, to mark (rlf.judge.marks)
  OUT_DIR/report.html, report.json   the class report: item analysis (tools/class_report.py)
  OUT_DIR/marks.json   the instructor's marks merged so far (--marks FILE adds to it); applied
                       on every run, so marks survive re-grading into the same OUT_DIR
A missing or disagreeing student id (the runner's `identity` problems), an empty one or one with
control characters, two files of one student and lesson, and two spellings of one id (one rule:
rlf.grading.ids.student_key) are error verdicts, so they show in the gradebook's `errors` column.
One record this cannot read is that submission's error verdict: every output is still written.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "py"))
from rlf.judge.gradebook import LMS_POINTS, advisory_csv, flag_ids, lms_csv, write_csv, write_json  # noqa: E402
from rlf.grading.ids import id_file_stem, printable  # noqa: E402
from rlf.judge.marks import MarksError, apply_marks, load_marks, merge_marks, save_marks, write_manual_exports  # noqa: E402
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
    # Tamper zeroing, skip reasons and the runner's snapshots are the judge's (rlf.judge.judge);
    # the record only adds what is about the file itself.
    rep.verdicts.extend(identity_verdicts(rec))
    if rec.get("truncated"):
        rep.verdicts.append(Verdict("output-truncated", "warning", "output beyond the limit was dropped"))
    return rep


def read_record(path: Path) -> tuple[dict, GradeReport]:
    """A record and its report; a record this cannot read (or whose report is not valid) is that
    submission's error verdict, never the end of the batch."""
    try:
        rec = clean_data(json.loads(path.read_text(encoding="utf-8")))
        if not isinstance(rec, dict):
            raise ValueError("not a JSON object")
    except (OSError, ValueError, RecursionError) as e:
        rec = {"file": path.name, "student": "?", "lesson": "?", "identity": [], "report": None,
               "error": f"its record {path.name} could not be read ({type(e).__name__}: {str(e)[:200]})",
               "code": "record-unreadable"}
    try:
        return rec, report_of(rec)
    except Exception as e:  # noqa: BLE001 - one record's fault is that record's verdict
        student, lesson = rec.get("student"), rec.get("lesson")
        rep = GradeReport(lesson=lesson if isinstance(lesson, str) and lesson else "?",
                          student=student if isinstance(student, str) else "?", status="rejected",
                          verdicts=[Verdict("record-unreadable", "error", f"the record of {printable(str(rec.get('file')))} "
                                            f"could not be read ({type(e).__name__}: {str(e)[:200]})")])
        return rec, rep


def write_feedback(records, reports, folder: Path) -> list[str]:
    """``folder/<student>__<lesson>.txt`` for every report, under bounded names that no two ids
    share (two files of one student and lesson, or names a case-insensitive disk would merge,
    get ``-2``, ``-3``...). Returns what could not be written."""
    if folder.exists():  # written afresh: marks change what students are told
        for old in folder.glob("*.txt"):
            old.unlink()
    folder.mkdir(exist_ok=True)
    used: set[str] = set()  # (not what is on disk: a rerun writes the same files again)
    failed = []
    for rec, rep in zip(records, reports):
        name = f"{id_file_stem(rep.student)}__{id_file_stem(rep.lesson)}"
        path, n = folder / f"{name}.txt", 1
        while path.name.casefold() in used:  # the same student and lesson twice in one batch: keep both
            n += 1
            path = folder / f"{name}-{n}.txt"
        used.add(path.name.casefold())
        try:
            path.write_text(rep.text() + f"\n(file: {printable(str(rec.get('file')))})\n", encoding="utf-8",
                            errors="replace")
        except OSError as e:
            failed.append(f"{path.name}: {e.strerror or e}")
    return failed


def main(out: Path, marks_files=(), lms_points: str = "authoritative") -> int:
    batch = out / "batch.json"  # this batch's records (an earlier batch may have left others)
    if batch.exists():
        paths = [out / "records" / n for n in json.loads(batch.read_text())["records"]]
    else:
        paths = sorted((out / "records").glob("*.json"))
    records, reports = [list(x) for x in zip(*map(read_record, paths))] or ([], [])
    # Ids by one rule (rlf.grading.ids.student_key): an empty or control-character id, two files
    # of one student and lesson (the LMS exports keep only one, so neither is silently the grade),
    # two spellings of one id: each flagged for a person.
    flag_ids(reports, [r.get("file") for r in records])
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
        print(f"[grade] {printable(note)}", flush=True)
    waiting = sum(1 for rep in reports for r in rep.results if r.kind == "rubric" and r.status == "manual")
    if waiting:
        print(f"[grade] {waiting} rubric answers await a mark: see {out / 'manual'}/", flush=True)
    write_csv(reports, out / "gradebook.csv")
    write_json(reports, out / "gradebook.json")
    for shape in ("canvas", "moodle"):
        (out / f"gradebook-{shape}.csv").write_text(lms_csv(reports, shape, lms_points), encoding="utf-8", errors="replace")
    (out / "gradebook-advisory.csv").write_text(advisory_csv(reports), encoding="utf-8", errors="replace")
    write_manual_exports(reports, out / "manual")
    failed = write_feedback(records, reports, out / "feedback")
    for f in failed:
        print(f"[grade] feedback file not written: {f}", file=sys.stderr, flush=True)
    try:
        report = write_class_report(reports, out)
        print(f"[grade] class report (item analysis): {report}", flush=True)
    except Exception as e:  # noqa: BLE001 - the gradebook is written; say what the report lacks
        print(f"[grade] class report not written: {type(e).__name__}: {e}", file=sys.stderr, flush=True)
        failed.append("report.html")
    return 1 if failed else 0


if __name__ == "__main__":
    import argparse

    ap = argparse.ArgumentParser(prog="python tools/gradebook.py")
    ap.add_argument("out", type=Path)
    ap.add_argument("--marks", action="append", default=[], help="a CSV or JSON file of rubric marks")
    ap.add_argument("--lms-points", choices=LMS_POINTS, default="authoritative",
                    help="points in the LMS exports: the authoritative ones (default; the advisory instant-feedback "
                    "points go to gradebook-advisory.csv), or all")
    args = ap.parse_args()
    sys.exit(main(args.out, args.marks, args.lms_points))
