"""Gradebook rows from grade reports, written as CSV or JSON.

One row per graded item (exercise answer or test cell) and student::

    student, lesson, exercise, grade_id, kind, points, max_points, status, advisory, open_book,
    report_status, feedback, errors, response

``advisory`` is ``yes`` for an exercise with instant feedback: its key shipped to the student
as a digest (``rlf.judge.keys``), which a student can search, so its points show what the
student submitted but are not proof of the work. Exercises judged on submission (the default)
have an empty ``advisory``. ``open_book`` holds the exercise's ``open_book`` sentence (the
shipped library can answer it: AUTHORING.md), empty for a closed-book exercise.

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

:func:`lms_csv` writes the totals in the shape an LMS imports, with only the authoritative points
by default (:func:`advisory_csv` lists the advisory ones apart):

* ``canvas``: ``Student, ID, SIS User ID, SIS Login ID, Section``, then one column per lesson,
  titled by its lesson id, and a ``Points Possible`` row; the student id goes into ``Student``
  and ``SIS Login ID`` (or ``SIS User ID``). Canvas reads a title ``Name (123)`` as assignment
  id 123 (canvas-lms ``Assignment.title_and_id``), so a title carries a bracketed number only
  when ``canvas_ids`` maps its lesson to a Canvas assignment (:func:`parse_canvas_ids`).
* ``moodle``: ``ID number``, one column per lesson. Moodle's CSV import cannot carry an item's
  maximum (a new grade item gets 100): :func:`moodle_items_csv` lists each lesson's maximum,
  for the grade items to be made before the import.

A lesson with no points possible in the export (only instant-feedback exercises, under the
default points) has no column: :func:`lms_lessons` names those that do.

>>> from rlf.grading.results import CheckResult, GradeReport
>>> rep = GradeReport("s3", "alice", [CheckResult("s3-b1", "numeric", 2, 2, "correct")])
>>> rows = gradebook_rows([rep])
>>> rows[0]["exercise"], rows[0]["points"], rows[0]["max_points"]
('s3-b1', 2.0, 2.0)
>>> print(to_csv(rows).splitlines()[0])
student,lesson,exercise,grade_id,kind,points,max_points,status,advisory,open_book,report_status,feedback,errors,response
>>> print(lms_csv([rep], "moodle"), end="")
ID number,s3
alice,2
>>> to_csv([{"student": "=cmd|'/c calc'!A1", "feedback": "ok\x1b[2J"}]).splitlines()[1]
"'=cmd|'/c calc'!A1,,,,,,,,,,,ok\\\\x1b[2J,,"
"""

from __future__ import annotations

import csv
import io
import json
import re
from pathlib import Path

from rlf.grading.ids import is_lesson_id, printable, student_id_problem, student_key
from .marks import csv_cell
from rlf.grading.results import GradeReport, Verdict, json_text

COLUMNS = ["student", "lesson", "exercise", "grade_id", "kind", "points", "max_points", "status",
           "advisory", "open_book", "report_status", "feedback", "errors", "response"]

__all__ = ["COLUMNS", "gradebook_rows", "totals", "to_csv", "write_csv", "write_json", "lms_csv", "advisory_csv",
           "moodle_items_csv", "lms_lessons", "CANVAS_COLUMNS", "CANVAS_ID_COLUMNS", "CanvasIdsError", "parse_canvas_ids",
           "load_canvas_ids", "check_canvas_ids", "canvas_title", "LMS_POINTS", "flag_ids", "csv_cell", "main"]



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
                         "open_book": "", "report_status": rep.status, "feedback": "", "errors": errors,
                         "response": ""})
        for r in rep.results:
            rubric = r.kind == "rubric"
            rows.append({
                "student": rep.student, "lesson": rep.lesson, "exercise": r.exercise,
                "grade_id": r.grade_id or r.exercise, "kind": r.kind, "points": r.points,
                "max_points": r.max_points,
                "status": "awaiting-mark" if rubric and r.status == "manual" else r.status,
                "advisory": "yes" if r.details.get("advisory") else "",
                "open_book": str(r.details.get("open_book") or ""),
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
    # a lesson with no points possible here (only instant-feedback exercises, or no report that
    # could be read) is no LMS item: Canvas would make a 0-point assignment, Moodle an item out of 0
    return [x for x in lessons if worth[x] > 0], worth, table, shown


def lms_lessons(reports, points: str = "authoritative") -> list[str]:
    """The lessons the LMS files have a column for: those with points possible under ``points``.

    >>> from rlf.grading.results import CheckResult, GradeReport
    >>> reps = [GradeReport("s3", "ada", [CheckResult("s3-a1", "mcq", 2, 2, "correct", details={"advisory": True})]),
    ...         GradeReport("s4", "ada", [CheckResult("s4-b1", "numeric", 1, 2, "partial")])]
    >>> lms_lessons(reps), lms_lessons(reps, "all")
    (['s4'], ['s3', 's4'])
    """
    return _lms_table(reports, points)[0]


CANVAS_COLUMNS = ["Student", "ID", "SIS User ID", "SIS Login ID", "Section"]
"""The identity columns of a Canvas gradebook CSV, in the order Canvas reads them (canvas-lms
``GradebookImporter#update_column_count``: ``Student``, ``ID``, then ``SIS User ID`` and
``SIS Login ID``, ``Section`` last); every later column is an assignment."""

CANVAS_ID_COLUMNS = ("SIS Login ID", "SIS User ID")
"""Where the course's student id may go in the Canvas CSV: Canvas matches a row by its ``ID``
(Canvas's own user number, which the grader does not know), then by ``SIS User ID``, then by
``SIS Login ID`` (a login: every user has one), then by the name in ``Student``. The default is
``SIS Login ID``."""

#: what Canvas reads as "title (assignment id)" (canvas-lms Assignment.title_and_id)
_CANVAS_TITLE_ID_RE = re.compile(r"\A(.*)\s\((\d+)\)\Z", re.S)


class CanvasIdsError(ValueError):
    """A ``--canvas-ids`` file that cannot be used: every problem, one a line."""


def canvas_title(lesson: str, canvas_id: int | None = None) -> str:
    """The Canvas column title of a lesson: its escaped id, and `` (<canvas_id>)`` when mapped.
    Unmapped, a title Canvas would read as ``title (id)`` gets a ``#`` in the brackets.

    >>> canvas_title("s3"), canvas_title("s3", 4417), canvas_title("lab (11)"), canvas_title("=s3")
    ('s3', 's3 (4417)', 'lab (#11)', "'=s3")
    """
    title = csv_cell(str(lesson))
    if canvas_id is not None:
        return f"{title} ({int(canvas_id)})"
    m = _CANVAS_TITLE_ID_RE.match(title)
    return f"{m[1]} (#{m[2]})" if m else title


def parse_canvas_ids(text: str, name: str = "<canvas ids>") -> dict[str, int]:
    """``{lesson id: Canvas assignment id}`` from a ``--canvas-ids`` file: CSV with the columns
    ``lesson`` and ``canvas_id`` (other columns ignored), or a JSON object ``{"s3": 4417}``. A lesson
    is a lesson id (``s3``, the gradebook's ``lesson`` column); an id is a positive whole number
    (the ``/assignments/<id>`` of the assignment's Canvas address). Raises :class:`CanvasIdsError`
    naming every bad line.

    >>> parse_canvas_ids("lesson,canvas_id\\ns3,4417\\ns12, 4418\\n")
    {'s3': 4417, 's12': 4418}
    >>> parse_canvas_ids('{"s3": 4417}')
    {'s3': 4417}
    >>> parse_canvas_ids("lesson,canvas_id\\n03-mdp,12.5\\n", "ids.csv")
    Traceback (most recent call last):
    ...
    rlf.judge.gradebook.CanvasIdsError: ids.csv: line 2: '03-mdp' is not a lesson id (s3, s12: the gradebook's lesson column)
    ids.csv: line 2: the Canvas assignment id must be a whole number > 0, got '12.5'
    """
    stripped = text.lstrip("\ufeff").strip()
    pairs, problems = [], []
    if stripped.startswith("{"):
        try:
            data = json.loads(stripped)
        except json.JSONDecodeError as e:
            raise CanvasIdsError(f"{name}: not valid JSON (line {e.lineno}: {e.msg})") from None
        pairs = [(f"entry {k!r}", k, v) for k, v in data.items()]
    else:
        reader = csv.DictReader(io.StringIO(stripped))
        missing = {"lesson", "canvas_id"} - {str(f).strip() for f in reader.fieldnames or []}
        if missing:
            raise CanvasIdsError(f"{name}: the header needs the columns lesson, canvas_id "
                                 f"(missing: {', '.join(sorted(missing))})")
        for i, row in enumerate(reader):
            row = {str(k).strip(): v for k, v in row.items() if k is not None}
            if not any((v or "").strip() for v in row.values() if isinstance(v, str)):
                continue  # a blank line
            pairs.append((f"line {i + 2}", (row.get("lesson") or "").strip(), (row.get("canvas_id") or "").strip()))
    out: dict[str, int] = {}
    seen: dict[int, str] = {}
    for at, lesson, cid in pairs:
        if not is_lesson_id(lesson):
            problems.append(f"{name}: {at}: {printable(repr(lesson))} is not a lesson id (s3, s12: the gradebook's "
                            "lesson column)")
        if isinstance(cid, bool) or not (isinstance(cid, int) or (isinstance(cid, str) and cid.isascii()
                                                                 and cid.isdigit())) or int(cid) <= 0:
            problems.append(f"{name}: {at}: the Canvas assignment id must be a whole number > 0, got "
                            f"{printable(repr(cid))}")
            continue
        if not is_lesson_id(lesson):
            continue
        cid = int(cid)
        if lesson in out and out[lesson] != cid:
            problems.append(f"{name}: {at}: {lesson} is mapped twice ({out[lesson]} and {cid})")
        elif cid in seen and seen[cid] != lesson:
            problems.append(f"{name}: {at}: Canvas assignment {cid} is mapped to both {seen[cid]} and {lesson}")
        out[lesson], seen[cid] = cid, lesson
    if problems:
        raise CanvasIdsError("\n".join(problems))
    return out


def load_canvas_ids(path) -> dict[str, int]:
    """:func:`parse_canvas_ids` of a file."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as e:
        raise CanvasIdsError(f"{path}: cannot read it ({getattr(e, 'strerror', None) or e})") from None
    return parse_canvas_ids(text, str(path))


def check_canvas_ids(canvas_ids: dict[str, int], reports) -> None:
    """Raise :class:`CanvasIdsError` if the mapping names a lesson this gradebook does not hold
    (a typo would otherwise leave the lesson unmapped without a word)."""
    lessons = sorted({r.lesson for r in map(_as_report, reports)})
    unknown = sorted(set(canvas_ids) - set(lessons))
    if unknown:
        raise CanvasIdsError(f"the Canvas ids name lessons this gradebook does not hold: {', '.join(unknown)} "
                             f"(it holds {', '.join(printable(x) for x in lessons) or 'none'})")


def lms_csv(reports, shape: str = "canvas", points: str = "authoritative", *, canvas_ids: dict | None = None,
            canvas_id_column: str = "SIS Login ID") -> str:
    """Points per student and lesson, in the columns Canvas or Moodle import (one row per student
    under :func:`rlf.grading.ids.student_key`; the last report of a student and lesson wins, as a
    resubmission would).

    ``points="authoritative"`` (the default) leaves out the exercises with instant feedback (their
    key shipped to the student, so their points are advisory): both the points and the points
    possible drop by those exercises, which :func:`advisory_csv` lists apart. ``points="all"``
    exports every point the grader gave.

    Canvas: the student id goes into ``Student`` and ``canvas_id_column`` (one of
    :data:`CANVAS_ID_COLUMNS`); a lesson's title is :func:`canvas_title` with its id from
    ``canvas_ids`` (checked by :func:`check_canvas_ids`).

    Example:
        >>> from rlf.grading.results import CheckResult, GradeReport
        >>> rep = GradeReport(lesson="s3", student="ada", results=[
        ...     CheckResult("s3-a1", "mcq", 2, 2, "correct", details={"advisory": True}),
        ...     CheckResult("s3-b1", "numeric", 1, 3, "partial")])
        >>> print(lms_csv([rep], "moodle"), end="")
        ID number,s3
        ada,1
        >>> print(lms_csv([rep], "canvas", points="all"), end="")
        Student,ID,SIS User ID,SIS Login ID,Section,s3
        Points Possible,,,,,5
        ada,,,ada,,3
        >>> print(lms_csv([rep], "canvas", canvas_ids={"s3": 4417}).splitlines()[0])
        Student,ID,SIS User ID,SIS Login ID,Section,s3 (4417)
    """
    lessons, worth, table, shown = _lms_table(reports, points)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    num = lambda x: f"{x:g}"  # noqa: E731
    if shape == "canvas":
        if canvas_id_column not in CANVAS_ID_COLUMNS:
            raise ValueError(f"unknown Canvas id column {canvas_id_column!r} (one of {', '.join(CANVAS_ID_COLUMNS)})")
        canvas_ids = dict(canvas_ids or {})
        check_canvas_ids(canvas_ids, reports)
        at = CANVAS_COLUMNS.index(canvas_id_column)
        w.writerow(CANVAS_COLUMNS + [canvas_title(lesson, canvas_ids.get(lesson)) for lesson in lessons])
        w.writerow(["Points Possible", "", "", "", ""] + [num(worth[lesson]) for lesson in lessons])
        for key in sorted(table):
            who = ["", "", "", "", ""]
            who[0] = who[at] = csv_cell(shown[key])
            w.writerow(who + [num(table[key][x]) if x in table[key] else "" for x in lessons])
    elif shape == "moodle":
        w.writerow(["ID number"] + [csv_cell(x) for x in lessons])
        for key in sorted(table):
            w.writerow([csv_cell(shown[key])] + [num(table[key][x]) if x in table[key] else "" for x in lessons])
    else:
        raise ValueError(f"unknown LMS shape {shape!r} (canvas or moodle)")
    return buf.getvalue()


def moodle_items_csv(reports, points: str = "authoritative") -> str:
    """The grade items ``gradebook-moodle.csv`` needs, with their maxima (``Item name, Maximum
    grade``): Moodle's CSV import names a new grade item after its column and gives it the
    maximum 100 (its ``grade_item`` default), so make these items first (Gradebook setup, Add
    grade item) and map each column to its item.

    >>> from rlf.grading.results import CheckResult, GradeReport
    >>> rep = GradeReport(lesson="s3", student="ada", results=[CheckResult("s3-b1", "numeric", 1, 3, "partial")])
    >>> print(moodle_items_csv([rep]), end="")
    Item name,Maximum grade
    s3,3
    """
    lessons, worth, _, _ = _lms_table(reports, points)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["Item name", "Maximum grade"])
    for lesson in lessons:
        w.writerow([csv_cell(lesson), f"{worth[lesson]:g}"])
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
