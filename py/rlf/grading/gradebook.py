"""Gradebook rows from grade reports, written as CSV or JSON.

One row per graded item (exercise answer or test cell) and student::

    student, lesson, exercise, grade_id, kind, points, max_points, status,
    report_status, feedback, errors

``feedback`` joins the item's feedback lines; ``errors`` joins the submission's
verdicts of severity error/tamper (the same on every row of that report), so a
spreadsheet filter on ``errors`` finds every submission that needs a human.

>>> from rlf.grading.results import CheckResult, GradeReport
>>> rep = GradeReport("s3", "alice", [CheckResult("s3-b1", "numeric", 2, 2, "correct")])
>>> rows = gradebook_rows([rep])
>>> rows[0]["exercise"], rows[0]["points"], rows[0]["max_points"]
('s3-b1', 2.0, 2.0)
>>> print(to_csv(rows).splitlines()[0])
student,lesson,exercise,grade_id,kind,points,max_points,status,report_status,feedback,errors
"""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path

from .results import GradeReport

COLUMNS = ["student", "lesson", "exercise", "grade_id", "kind", "points", "max_points", "status",
           "report_status", "feedback", "errors"]

__all__ = ["COLUMNS", "gradebook_rows", "totals", "to_csv", "write_csv", "write_json", "main"]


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
                         "kind": "", "points": 0.0, "max_points": 0.0, "status": rep.status,
                         "report_status": rep.status, "feedback": "", "errors": errors})
        for r in rep.results:
            rows.append({
                "student": rep.student, "lesson": rep.lesson, "exercise": r.exercise,
                "grade_id": r.grade_id or r.exercise, "kind": r.kind, "points": r.points,
                "max_points": r.max_points, "status": r.status, "report_status": rep.status,
                "feedback": " | ".join(r.feedback), "errors": errors,
            })
    return rows


def totals(reports) -> list[dict]:
    """One row per (student, lesson): points, max_points, manual_points, status."""
    out = []
    for rep in map(_as_report, reports):
        out.append({"student": rep.student, "lesson": rep.lesson, "points": rep.points,
                    "max_points": rep.max_points, "manual_points": rep.manual_points,
                    "status": rep.status})
    return out


def to_csv(rows: list[dict]) -> str:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=COLUMNS, lineterminator="\n")
    w.writeheader()
    for row in rows:
        w.writerow({k: row.get(k, "") for k in COLUMNS})
    return buf.getvalue()


def write_csv(reports, path) -> Path:
    path = Path(path)
    path.write_text(to_csv(gradebook_rows(reports)), encoding="utf-8")
    return path


def write_json(reports, path) -> Path:
    path = Path(path)
    reports = list(map(_as_report, reports))
    data = {"schema": "rlf.gradebook/1", "rows": gradebook_rows(reports), "totals": totals(reports)}
    path.write_text(json.dumps(data, indent=1, ensure_ascii=False) + "\n", encoding="utf-8")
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
