"""Gradebook rows from grade reports, written as CSV or JSON.

One row per graded item (exercise answer or test cell) and student::

    student, lesson, exercise, grade_id, kind, points, max_points, status, advisory,
    report_status, feedback, errors, response

``advisory`` is ``yes`` for an exercise with instant feedback: its key shipped to the student
as a digest (``rlf.judge.keys``), which a student can search, so its points show what the
student submitted but are not proof of the work. Exercises judged on submission (the default)
have an empty ``advisory``.

``feedback`` joins the item's feedback lines; ``errors`` joins the submission's
verdicts of severity error/tamper (the same on every row of that report), so a
spreadsheet filter on ``errors`` finds every submission that needs a human.
``status`` is ``awaiting-mark`` for a rubric answer nobody has marked yet, and ``response``
holds a rubric answer's text (see :mod:`rlf.judge.marks`). Student text is data: every text
cell of a CSV has its control characters escaped (:func:`rlf.grading.ids.printable`; a rubric
answer keeps its line breaks, inside its quoted cell) and is escaped against formula injection
(:func:`rlf.judge.marks.csv_safe`); the JSON keeps the text and escapes the same characters.

Student ids follow one rule (:func:`rlf.grading.ids.student_key`): :func:`flag_ids` gives an
error verdict to an empty id or one with control characters, to two submissions of one student
and lesson, and to different spellings of one id (``roß`` and ``ross``) in one batch.

:func:`lms_csv` writes the totals in the shape an LMS imports: ``canvas`` (``Student, ID,
SIS User ID, SIS Login ID, Section``, one column per lesson named ``<lesson> (<points>)``, a
``Points Possible`` row) or ``moodle`` (``ID number``, one column per lesson), with only the
authoritative points by default; :func:`advisory_csv` lists the advisory ones apart.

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
>>> to_csv([{"student": "=cmd|'/c calc'!A1", "feedback": "ok\x1b[2J"}]).splitlines()[1]
"'=cmd|'/c calc'!A1,,,,,,,,,,ok\\\\x1b[2J,,"
"""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path

from rlf.grading.ids import printable, student_id_problem, student_key
from .marks import csv_cell
from rlf.grading.results import GradeReport, Verdict, json_text

COLUMNS = ["student", "lesson", "exercise", "grade_id", "kind", "points", "max_points", "status",
           "advisory", "report_status", "feedback", "errors", "response"]

__all__ = ["COLUMNS", "gradebook_rows", "totals", "to_csv", "write_csv", "write_json", "lms_csv", "advisory_csv",
           "LMS_POINTS", "flag_ids", "csv_cell", "main"]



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
        w.writerow({k: csv_cell(row.get(k, ""), "\n" if k == "response" else "") for k in COLUMNS})
    return buf.getvalue()


def flag_ids(reports, files=None) -> list[GradeReport]:
    """Add an error verdict (in place) to every report whose student id is empty or holds control
    characters, to every report of a student (:func:`rlf.grading.ids.student_key`) and lesson
    that appears more than once, and to every report whose id is one of several spellings of
    one key (``roß``, ``ross``): the LMS exports and marks treat them as one student, so a person
    must see it. ``files[i]`` names report i's file in the messages."""
    reports = list(map(_as_report, reports))
    files = list(files) if files is not None else [None] * len(reports)
    by_lesson: dict[tuple, list[int]] = {}
    spellings: dict[str, dict[str, list[int]]] = {}
    for i, rep in enumerate(reports):
        key = student_key(rep.student)
        by_lesson.setdefault((key, rep.lesson), []).append(i)
        spellings.setdefault(key, {}).setdefault(rep.student, []).append(i)
        problem = student_id_problem(rep.student)
        if problem == "empty":
            rep.verdicts.append(Verdict("student-id", "error", "the student id is empty: say whose submission this is"))
        elif problem == "control":
            rep.verdicts.append(Verdict("student-id", "error", f"the student id {printable(rep.student)} holds control "
                                        "or format characters (shown escaped): check whose submission this is"))
    for (key, lesson), idx in by_lesson.items():
        if len(idx) > 1:
            names = ", ".join(str(files[i]) for i in idx)
            who = " / ".join(dict.fromkeys(reports[i].student for i in idx))
            for i in idx:
                reports[i].verdicts.append(Verdict("duplicate-submission", "error",
                                                   f"{len(idx)} submissions of {lesson} for {who} in this batch ({names}); "
                                                   "the exports keep the last one: check which one counts"))
    for key, spelt in spellings.items():
        if len(spelt) > 1:
            ids = ", ".join(sorted(spelt))
            for idx in spelt.values():
                for i in idx:
                    reports[i].verdicts.append(Verdict(
                        "student-id-collision", "error",
                        f"the ids {ids} are one student under the grader's id rule (NFKC + casefold): the LMS "
                        "exports and marks put them together; check that they are one person"))
    return reports


LMS_POINTS = ("authoritative", "all")
"""What the LMS exports may hold: only the authoritative points (the default), or every one."""


def _advisory_max(rep: GradeReport) -> float:
    return float(sum(r.max_points for r in rep.results if r.details.get("advisory")))


def _lms_table(reports, points: str):
    if points not in LMS_POINTS:
        raise ValueError(f"unknown points {points!r} (one of {', '.join(LMS_POINTS)})")
    reports = list(map(_as_report, reports))
    lessons = sorted({r.lesson for r in reports})
    worth, table, shown = {}, {}, {}
    for rep in reports:
        got, possible = rep.points, rep.max_points
        if points == "authoritative":
            got -= rep.advisory_points
            possible -= _advisory_max(rep)
        worth[rep.lesson] = max(worth.get(rep.lesson, 0.0), possible)
        key = student_key(rep.student)  # one row per student (spellings that fold together: flag_ids)
        table.setdefault(key, {})[rep.lesson] = got
        shown[key] = rep.student  # the last report's spelling, as its points
    return lessons, worth, table, shown


def lms_csv(reports, shape: str = "canvas", points: str = "authoritative") -> str:
    """Points per student and lesson, in the columns Canvas or Moodle import (one row per student
    under :func:`rlf.grading.ids.student_key`; the last report of a student and lesson wins, as a
    resubmission would).

    ``points="authoritative"`` (the default) leaves out the exercises with instant feedback (their
    key shipped to the student, so their points are advisory): both the points and the points
    possible drop by those exercises, which :func:`advisory_csv` lists apart. ``points="all"``
    exports every point the grader gave.

    Example:
        >>> from rlf.grading.results import CheckResult, GradeReport
        >>> rep = GradeReport(lesson="s3", student="ada", results=[
        ...     CheckResult("s3-a1", "mcq", 2, 2, "correct", details={"advisory": True}),
        ...     CheckResult("s3-b1", "numeric", 1, 3, "partial")])
        >>> print(lms_csv([rep], "moodle"), end="")
        ID number,s3
        ada,1
        >>> print(lms_csv([rep], "canvas", points="all").splitlines()[1])
        Points Possible,,,,,5
    """
    lessons, worth, table, shown = _lms_table(reports, points)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    num = lambda x: f"{x:g}"  # noqa: E731
    if shape == "canvas":
        w.writerow(["Student", "ID", "SIS User ID", "SIS Login ID", "Section"]
                   + [f"{csv_cell(lesson)} ({num(worth[lesson])})" for lesson in lessons])
        w.writerow(["Points Possible", "", "", "", ""] + [num(worth[lesson]) for lesson in lessons])
        for key in sorted(table):
            w.writerow([csv_cell(shown[key]), "", csv_cell(shown[key]), "", ""]
                       + [num(table[key][x]) if x in table[key] else "" for x in lessons])
    elif shape == "moodle":
        w.writerow(["ID number"] + [csv_cell(x) for x in lessons])
        for key in sorted(table):
            w.writerow([csv_cell(shown[key])] + [num(table[key][x]) if x in table[key] else "" for x in lessons])
    else:
        raise ValueError(f"unknown LMS shape {shape!r} (canvas or moodle)")
    return buf.getvalue()


def advisory_csv(reports) -> str:
    """The advisory points apart (``student, lesson, advisory_points, advisory_max_points``): the
    instant-feedback exercises, whose key shipped to the student, which the LMS exports leave
    out by default.

    >>> from rlf.grading.results import CheckResult, GradeReport
    >>> rep = GradeReport(lesson="s3", student="ada", results=[
    ...     CheckResult("s3-a1", "mcq", 2, 2, "correct", details={"advisory": True})])
    >>> print(advisory_csv([rep]), end="")
    student,lesson,advisory_points,advisory_max_points
    ada,s3,2,2
    """
    last = {}
    for rep in map(_as_report, reports):
        if _advisory_max(rep):
            last[(student_key(rep.student), rep.lesson)] = rep  # the last report wins, as in lms_csv
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["student", "lesson", "advisory_points", "advisory_max_points"])
    for _, rep in sorted(last.items()):
        w.writerow([csv_cell(rep.student), csv_cell(rep.lesson), f"{rep.advisory_points:g}", f"{_advisory_max(rep):g}"])
    return buf.getvalue()


def write_csv(reports, path) -> Path:
    path = Path(path)
    path.write_text(to_csv(gradebook_rows(reports)), encoding="utf-8", errors="replace")
    return path


def write_json(reports, path) -> Path:
    path = Path(path)
    reports = list(map(_as_report, reports))
    data = {"schema": "rlf.gradebook/1", "rows": gradebook_rows(reports), "totals": totals(reports)}
    path.write_text(json_text(data, indent=1) + "\n", encoding="utf-8", errors="replace")
    return path


def main(argv=None) -> int:
    """``python -m rlf.judge.gradebook REPORT.json... [--csv OUT.csv] [--json OUT.json]``"""
    import argparse

    ap = argparse.ArgumentParser(prog="python -m rlf.judge.gradebook")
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
