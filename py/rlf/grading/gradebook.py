"""Gradebook rows from grade reports, written as CSV or JSON.

One row per graded item (exercise answer or test cell) and student::

    student, lesson, exercise, grade_id, kind, points, max_points, status, advisory,
    report_status, feedback, errors, response

``advisory`` is ``yes`` for an exercise with instant feedback: its key shipped to the student
as a digest (``rlf.grading.keys``), which a student can search, so its points show what the
student submitted but are not proof of the work. Exercises judged on submission (the default)
have an empty ``advisory``.

``feedback`` joins the item's feedback lines; ``errors`` joins the submission's
verdicts of severity error/tamper (the same on every row of that report), so a
spreadsheet filter on ``errors`` finds every submission that needs a human.
``status`` is ``awaiting-mark`` for a rubric answer nobody has marked yet, and ``response``
holds a rubric answer's text (see :mod:`rlf.grading.marks`). Every text cell of a CSV is
escaped against formula injection (:func:`rlf.grading.marks.csv_safe`).

:func:`lms_csv` writes the totals in the shape an LMS imports: ``canvas`` (``Student, ID,
SIS User ID, SIS Login ID, Section``, one column per lesson named ``<lesson> (<points>)``, a
``Points Possible`` row) or ``moodle`` (``ID number``, one column per lesson).

>>> from rlf.grading.results import CheckResult, GradeReport
>>> rep = GradeReport("s3", "alice", [CheckResult("s3-b1", "numeric", 2, 2, "correct")])
>>> rows = gradebook_rows([rep])
>>> rows[0]["exercise"], rows[0]["points"], rows[0]["max_points"]
('s3-b1', 2.0, 2.0)
>>> print(to_csv(rows).splitlines()[0])
student,lesson,exercise,grade_id,kind,points,max_points,status,advisory,report_status,feedback,errors,response
>>> print(lms_csv([rep], "moodle"), end="")
ID number,s3
alice,2
"""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path

from .marks import csv_safe
from .results import GradeReport

COLUMNS = ["student", "lesson", "exercise", "grade_id", "kind", "points", "max_points", "status",
           "advisory", "report_status", "feedback", "errors", "response"]

__all__ = ["COLUMNS", "gradebook_rows", "totals", "to_csv", "write_csv", "write_json", "lms_csv", "LMS_POINTS", "main"]


def _as_report(r) -> GradeReport:
    if isinstance(r, GradeReport):
        return r
    if isinstance(r, str):
        return GradeReport.from_json(r)
    return GradeReport.from_dict(r)


def gradebook_rows(reports) -> list[dict]:
    rows = []
    for rep in map(_as_report, reports):
        errors = " | ".join(v.text() for v in rep.verdicts if v.severity in ("error", "tamper"))
        if not rep.results:
            rows.append({"student": rep.student, "lesson": rep.lesson, "exercise": "", "grade_id": "",
                         "kind": "", "points": 0.0, "max_points": 0.0, "status": rep.status, "advisory": "",
                         "report_status": rep.status, "feedback": "", "errors": errors, "response": ""})
        for r in rep.results:
            rubric = r.kind == "rubric"
            rows.append({
                "student": rep.student, "lesson": rep.lesson, "exercise": r.exercise,
                "grade_id": r.grade_id or r.exercise, "kind": r.kind, "points": r.points,
                "max_points": r.max_points,
                "status": "awaiting-mark" if rubric and r.status == "manual" else r.status,
                "advisory": "yes" if r.details.get("advisory") else "",
                "report_status": rep.status, "feedback": " | ".join(r.feedback), "errors": errors,
                "response": r.details.get("response", "") if rubric else "",
            })
    return rows


def totals(reports) -> list[dict]:
    """One row per (student, lesson): points, max_points, manual_points, advisory_points, status."""
    out = []
    for rep in map(_as_report, reports):
        out.append({"student": rep.student, "lesson": rep.lesson, "points": rep.points,
                    "max_points": rep.max_points, "manual_points": rep.manual_points,
                    "advisory_points": rep.advisory_points, "status": rep.status})
    return out


def to_csv(rows: list[dict]) -> str:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=COLUMNS, lineterminator="\n")
    w.writeheader()
    for row in rows:
        w.writerow({k: csv_safe(row.get(k, "")) for k in COLUMNS})
    return buf.getvalue()


LMS_POINTS = ("all", "authoritative")
"""What the LMS exports may hold: every point, or only the authoritative ones."""


def lms_csv(reports, shape: str = "canvas", points: str = "all") -> str:
    """Points per student and lesson, in the columns Canvas or Moodle import (the last report of
    a student and lesson wins, as a resubmission would).

    ``points="all"`` exports every point the grader gave; ``points="authoritative"`` leaves out
    the exercises with instant feedback (their key shipped to the student, so their points are
    advisory): both the points and the points possible drop by those exercises.

    Example:
        >>> from rlf.grading.results import CheckResult, GradeReport
        >>> rep = GradeReport(lesson="s3", student="ada", results=[
        ...     CheckResult("s3-a1", "mcq", 2, 2, "correct", details={"advisory": True}),
        ...     CheckResult("s3-b1", "numeric", 1, 3, "partial")])
        >>> print(lms_csv([rep], "moodle"), end="")
        ID number,s3
        ada,3
        >>> print(lms_csv([rep], "canvas", points="authoritative").splitlines()[1])
        Points Possible,,,,,3
    """
    if points not in LMS_POINTS:
        raise ValueError(f"unknown points {points!r} (one of {', '.join(LMS_POINTS)})")
    reports = list(map(_as_report, reports))
    lessons = sorted({r.lesson for r in reports})
    worth, table = {}, {}
    for rep in reports:
        got, possible = rep.points, rep.max_points
        if points == "authoritative":
            got -= rep.advisory_points
            possible -= sum(r.max_points for r in rep.results if r.details.get("advisory"))
        worth[rep.lesson] = max(worth.get(rep.lesson, 0.0), possible)
        table.setdefault(rep.student, {})[rep.lesson] = got
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    num = lambda x: f"{x:g}"  # noqa: E731
    if shape == "canvas":
        w.writerow(["Student", "ID", "SIS User ID", "SIS Login ID", "Section"]
                   + [f"{lesson} ({num(worth[lesson])})" for lesson in lessons])
        w.writerow(["Points Possible", "", "", "", ""] + [num(worth[lesson]) for lesson in lessons])
        for student in sorted(table):
            w.writerow([csv_safe(student), "", csv_safe(student), "", ""]
                       + [num(table[student][x]) if x in table[student] else "" for x in lessons])
    elif shape == "moodle":
        w.writerow(["ID number"] + lessons)
        for student in sorted(table):
            w.writerow([csv_safe(student)] + [num(table[student][x]) if x in table[student] else "" for x in lessons])
    else:
        raise ValueError(f"unknown LMS shape {shape!r} (canvas or moodle)")
    return buf.getvalue()


def write_csv(reports, path) -> Path:
    path = Path(path)
    path.write_text(to_csv(gradebook_rows(reports)), encoding="utf-8", errors="replace")
    return path


def write_json(reports, path) -> Path:
    path = Path(path)
    reports = list(map(_as_report, reports))
    data = {"schema": "rlf.gradebook/1", "rows": gradebook_rows(reports), "totals": totals(reports)}
    path.write_text(json.dumps(data, indent=1, ensure_ascii=False) + "\n", encoding="utf-8", errors="replace")
    return path


def main(argv=None) -> int:
    """``python -m rlf.grading.gradebook REPORT.json... [--csv OUT.csv] [--json OUT.json]``"""
    import argparse

    ap = argparse.ArgumentParser(prog="python -m rlf.grading.gradebook")
    ap.add_argument("reports", nargs="+")
    ap.add_argument("--csv")
    ap.add_argument("--json")
    args = ap.parse_args(argv)
    reps = [GradeReport.from_json(Path(p).read_text(encoding="utf-8")) for p in args.reports]
    if args.csv:
        write_csv(reps, args.csv)
    if args.json:
        write_json(reps, args.json)
    if not (args.csv or args.json):
        print(to_csv(gradebook_rows(reps)), end="")
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
