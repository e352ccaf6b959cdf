"""Turn the headless grader's per-submission records into the gradebook (run by tools/grade.mjs).

    python tools/gradebook.py OUT_DIR [--marks FILE ...] [--lms-points authoritative|all]
                              [--canvas-ids FILE] [--canvas-id-column "SIS Login ID"|"SIS User ID"]

Reads OUT_DIR/records/*.json (one per submission: the session's rlf.grade/1 report, or the
reason grading failed, plus what the browser runner itself observed) and writes
  OUT_DIR/gradebook.csv, gradebook.json   one row per item (see rlf.judge.gradebook)
  OUT_DIR/gradebook-canvas.csv, gradebook-moodle.csv   points per student and lesson, for an LMS:
                       the authoritative points only (--lms-points all: the advisory ones too);
                       Canvas titles are lesson ids, `s3 (4417)` where --canvas-ids FILE maps s3
                       to Canvas assignment 4417 (rlf.judge.gradebook.parse_canvas_ids)
  OUT_DIR/gradebook-moodle-items.csv   each Moodle grade item's maximum grade, to set up first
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
A bad marks or Canvas ids file changes nothing (exit 1). Every console line is escaped
(rlf.grading.ids.printable): a student's id or text cannot colour it or start a line of its own.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "py"))
from rlf.judge.gradebook import (CANVAS_ID_COLUMNS, LMS_POINTS, CanvasIdsError, advisory_csv,  # noqa: E402
                                check_canvas_ids, flag_ids, lms_csv, lms_lessons, load_canvas_ids, moodle_items_csv,
                                write_csv, write_json)
from rlf.grading.ids import id_file_stem, printable  # noqa: E402
from rlf.judge.marks import MarksError, apply_marks, load_marks, merge_marks, save_marks, write_manual_exports  # noqa: E402
from rlf.grading.results import GradeReport, Verdict, clean_data  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from class_report import write_class_report  # noqa: E402


def say(text: str, err: bool = False, lines: bool = False) -> None:
    """One ``[grade]`` console line, every control and format character of ``text`` escaped
    (a line break too): student text shows as data and cannot start a line of its own. With
    ``lines``, one line per line break of ``text`` (the grader's own, in a multi-line error
    whose parts quote the student's text with ``repr``)."""
    for line in str(text).split("\n") if lines else [str(text)]:
        print(f"[grade] {printable(line)}", file=sys.stderr if err else sys.stdout, flush=True)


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


def main(out: Path, marks_files=(), lms_points: str = "authoritative", canvas_ids_file=None,
         canvas_id_column: str = "SIS Login ID") -> int:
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
    try:
        canvas_ids = load_canvas_ids(canvas_ids_file) if canvas_ids_file else {}
        check_canvas_ids(canvas_ids, reports)
    except CanvasIdsError as e:
        say(f"Canvas ids not used, nothing changed:\n{e}", err=True, lines=True)
        return 1
    store = out / "marks.json"
    try:
        marks = load_marks(store) if store.exists() else {}
        for f in marks_files:
            new = load_marks(f)
            marks = merge_marks(marks, new)
            say(f"{len(new)} marks from {f}")
    except MarksError as e:
        say(f"marks not merged, nothing changed:\n{e}", err=True, lines=True)
        return 1
    if marks_files:
        save_marks(marks, store)
    for note in apply_marks(reports, marks, {i: r.get("lesson") for i, r in enumerate(records)}):
        say(note)
    waiting = sum(1 for rep in reports for r in rep.results if r.kind == "rubric" and r.status == "manual")
    if waiting:
        say(f"{waiting} rubric answers await a mark: see {out / 'manual'}/")
    write_csv(reports, out / "gradebook.csv")
    write_json(reports, out / "gradebook.json")
    for shape in ("canvas", "moodle"):
        text = lms_csv(reports, shape, lms_points, canvas_ids=canvas_ids, canvas_id_column=canvas_id_column)
        (out / f"gradebook-{shape}.csv").write_text(text, encoding="utf-8", errors="replace")
    (out / "gradebook-moodle-items.csv").write_text(moodle_items_csv(reports, lms_points), encoding="utf-8",
                                                     errors="replace")
    (out / "gradebook-advisory.csv").write_text(advisory_csv(reports), encoding="utf-8", errors="replace")
    exported = lms_lessons(reports, lms_points)
    left_out = sorted({r.lesson for r in reports} - set(exported))
    if left_out:
        say(f"the LMS files leave out {len(left_out)} lesson(s) with no {lms_points} points possible "
            f"({', '.join(left_out[:8])}{', ...' if len(left_out) > 8 else ''}): their points, if any, are advisory"
            + (" (gradebook-advisory.csv; --lms-points all exports them)" if lms_points == "authoritative" else ""))
    unmapped = [x for x in exported if x not in canvas_ids]
    if unmapped:
        say(f"gradebook-canvas.csv: {len(unmapped)} lesson(s) without a Canvas assignment id: Canvas matches "
            "them by title or makes new assignments (--canvas-ids FILE maps them)")
    write_manual_exports(reports, out / "manual")
    failed = write_feedback(records, reports, out / "feedback")
    for f in failed:
        say(f"feedback file not written: {f}", err=True)
    try:
        report = write_class_report(reports, out)
        say(f"class report (item analysis): {report}")
    except Exception as e:  # noqa: BLE001 - the gradebook is written; say what the report lacks
        say(f"class report not written: {type(e).__name__}: {e}", err=True)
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
    ap.add_argument("--canvas-ids", type=Path, metavar="FILE",
                    help="CSV (lesson,canvas_id) or JSON ({\"s3\": 4417}) mapping lesson ids to Canvas assignment ids: "
                    "the Canvas titles become `s3 (4417)`, which Canvas imports into that assignment")
    ap.add_argument("--canvas-id-column", choices=CANVAS_ID_COLUMNS, default="SIS Login ID",
                    help="the Canvas column that holds the course's student id (default: SIS Login ID)")
    args = ap.parse_args()
    sys.exit(main(args.out, args.marks, args.lms_points, args.canvas_ids, args.canvas_id_column))
