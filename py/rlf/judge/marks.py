"""Manual marks for rubric items: export the answers, read the marks back, merge them.

The headless grader records each rubric answer's text (``details.response``) and gives it 0
points with status ``manual`` ("awaiting a mark"). The instructor's loop::

    npm run grade -- submissions/ --out grades/      # writes grades/manual/<lesson>__<exercise>.csv
    # fill in the `points` (and `comment`) column of those files, in any spreadsheet
    npm run grade -- --out grades/ --marks grades/manual/s12__s12-d1.csv   # merge, no re-grading

Marks are kept in ``OUT/marks.json`` (merged, the newest mark of an item wins) and applied
every time the gradebook is written, so they survive re-grading into the same folder. A mark
carries the sha256 of the answer it was given for; if the student's answer changed since (a
resubmission), the mark is not applied and the item is awaiting a mark again, with a note.

A marks file is CSV (columns ``student, lesson, exercise, points`` and optionally ``comment``,
``response_sha256``; other columns are ignored, rows with a blank ``points`` are skipped) or
JSON (a list of such objects, or ``{"marks": [...]}``).

>>> from rlf.grading.results import CheckResult, GradeReport
>>> rep = GradeReport("s3", "alice", [CheckResult("s3-d1", "rubric", 0, 2, "manual",
...     ["Awaiting a mark from an instructor."], details={"response": "It bootstraps."})])
>>> marks = parse_marks("student,lesson,exercise,points,comment\\nAlice,s3,s3-d1,1.5,good\\n", "m.csv")
>>> apply_marks([rep], marks)
[]
>>> rep.results[0].points, rep.results[0].status, rep.results[0].feedback
(1.5, 'partial', ['Marked by an instructor: 1.5/2.', 'good'])
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import math
from pathlib import Path

from rlf.grading.ids import id_file_stem, normalise_student_id, printable
from rlf.grading.results import GradeReport, json_text, status_for

MARKS_SCHEMA = "rlf.marks/1"
EXPORT_COLUMNS = ["student", "lesson", "exercise", "max_points", "points", "comment", "response_sha256", "response"]
AWAITING = "Awaiting a mark from an instructor."

__all__ = ["MarksError", "MARKS_SCHEMA", "EXPORT_COLUMNS", "AWAITING", "response_sha256", "parse_marks",
           "load_marks", "merge_marks", "apply_marks", "manual_rows", "write_manual_exports", "csv_safe", "csv_cell"]


class MarksError(ValueError):
    pass


def csv_safe(value):
    """A spreadsheet cell that cannot run as a formula (OWASP CSV injection): text starting with
    ``=``, ``+``, ``-``, ``@``, a tab or a carriage return gets a leading ``'``. Numbers pass.

    >>> [csv_safe(x) for x in ["=HYPERLINK(1)", "+1", "-2", "@x", "\\tA", "\\rB", "bob", 1.5, -1.0]]
    ["'=HYPERLINK(1)", "'+1", "'-2", "'@x", "'\\tA", "'\\rB", 'bob', 1.5, -1.0]
    """
    if isinstance(value, str) and value[:1] in ("=", "+", "-", "@", "\t", "\r"):
        return "'" + value
    return value


def csv_cell(value, keep: str = ""):
    """A CSV cell made safe to open: control characters written as visible escapes (but those in
    ``keep``: a rubric answer's line breaks, inside its quoted cell), then :func:`csv_safe`.

    >>> csv_cell("\\x1b]8;;http://x\\x07=1"), csv_cell("-1"), csv_cell("two\\nlines", keep="\\n"), csv_cell(2.5)
    ('\\\\x1b]8;;http://x\\\\x07=1', "'-1", 'two\\nlines', 2.5)
    """
    return csv_safe(printable(value, keep) if isinstance(value, str) else value)


def _unsafe(value: str) -> str:
    """Undo :func:`csv_safe` on text read back from an exported CSV."""
    return value[1:] if len(value) > 1 and value[0] == "'" and value[1] in "=+-@\t\r" else value


def response_sha256(text: str) -> str:
    return hashlib.sha256((text or "").encode("utf-8")).hexdigest()


def _key(student, lesson, exercise):
    return f"{normalise_student_id(student)}\x1f{lesson}\x1f{exercise}"


def parse_marks(text: str, name: str = "<marks>") -> dict:
    """``{key: {student, lesson, exercise, points, comment, response_sha256}}`` from CSV or JSON."""
    rows, where = [], []
    stripped = text.lstrip("\ufeff").lstrip()
    if stripped.startswith(("[", "{")):
        try:
            data = json.loads(stripped)
        except json.JSONDecodeError as e:
            raise MarksError(f"{name}: not valid JSON (line {e.lineno}: {e.msg})") from None
        items = data.get("marks") if isinstance(data, dict) else data
        if not isinstance(items, list):
            raise MarksError(f"{name}: JSON marks are a list of objects or {{\"marks\": [...]}}")
        for i, item in enumerate(items):
            if not isinstance(item, dict):
                raise MarksError(f"{name}: mark {i + 1} is not an object")
            rows.append(item)
            where.append(f"mark {i + 1}")
    else:
        reader = csv.DictReader(io.StringIO(stripped))
        missing = {"student", "lesson", "exercise", "points"} - set(reader.fieldnames or [])
        if missing:
            raise MarksError(f"{name}: the header needs the columns student, lesson, exercise, points "
                             f"(missing: {', '.join(sorted(missing))})")
        for i, row in enumerate(reader):
            rows.append({k: _unsafe(v) if isinstance(v, str) else v for k, v in row.items()})
            where.append(f"line {i + 2}")
    out, problems = {}, []
    for row, at in zip(rows, where):
        pts = row.get("points")
        if pts is None or (isinstance(pts, str) and not pts.strip()):
            continue  # not marked yet
        try:
            points = float(pts)
            if isinstance(pts, bool) or not math.isfinite(points) or points < 0:
                raise ValueError
        except (TypeError, ValueError):
            problems.append(f"{name}: {at}: points must be a number >= 0, got {pts!r}")
            continue
        ids = [str(row.get(k) or "").strip() for k in ("student", "lesson", "exercise")]
        if not all(ids):
            problems.append(f"{name}: {at}: student, lesson and exercise are all needed")
            continue
        out[_key(*ids)] = {"student": ids[0], "lesson": ids[1], "exercise": ids[2], "points": points,
                           "comment": str(row.get("comment") or "").strip(),
                           "response_sha256": str(row.get("response_sha256") or "").strip() or None,
                           "source": f"{Path(name).name}: {at}"}
    if problems:
        raise MarksError("\n".join(problems))
    return out


def load_marks(path) -> dict:
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as e:
        raise MarksError(f"{path}: cannot read it ({e.strerror})") from None
    if path.suffix == ".json":
        try:
            data = json.loads(text)
        except json.JSONDecodeError as e:
            raise MarksError(f"{path}: not valid JSON (line {e.lineno}: {e.msg})") from None
        if isinstance(data, dict) and data.get("schema") == MARKS_SCHEMA:  # a stored OUT/marks.json
            return dict(data["marks"])
    return parse_marks(text, str(path))


def merge_marks(old: dict, new: dict) -> dict:
    """Old marks updated by new ones; ``seq`` orders them, so that of two marks for one item
    (one naming the lesson as ``s12``, one as ``12-exercises``) the newer one wins."""
    seq = max((m.get("seq", 0) for m in old.values()), default=0) + 1
    return {**old, **{k: dict(m, seq=seq) for k, m in new.items()}}


def save_marks(marks: dict, path) -> None:
    Path(path).write_text(json_text({"schema": MARKS_SCHEMA, "marks": marks}, indent=1, sort_keys=True) + "\n",
                          encoding="utf-8")


def _lesson_names(rep: GradeReport, lesson_file: str | None) -> set[str]:
    return {x for x in (rep.lesson, lesson_file) if x}


def apply_marks(reports, marks: dict, lesson_files: dict | None = None) -> list[str]:
    """Put the marks into the reports' rubric results (in place); every rubric result without
    one says it is awaiting a mark. Returns notes about marks that could not be applied.
    ``lesson_files`` maps a report's index to its lesson file id (``12-exercises``), so a marks
    file may name a lesson either way."""
    used, notes = set(), []
    for n, rep in enumerate(reports):
        names = _lesson_names(rep, (lesson_files or {}).get(n))
        for r in rep.results:
            if r.kind != "rubric" or r.status not in ("manual", "unanswered"):
                continue
            found = [(marks[k].get("seq", 0), k) for k in (_key(rep.student, x, r.exercise) for x in names)
                     if k in marks]
            key = max(found)[1] if found else None
            mark = marks[key] if key else None
            used.update(k for _, k in found)
            if mark is None:
                if r.status == "manual":
                    r.feedback = [AWAITING]
                continue
            used.add(key)
            response = r.details.get("response", "")
            if mark.get("response_sha256") and mark["response_sha256"] != response_sha256(response):
                r.status = "manual"
                r.feedback = [AWAITING + " (the answer changed after it was marked)"]
                notes.append(f"{mark.get('source')}: {rep.student} {r.exercise}: the answer changed since it was "
                             "marked; mark it again")
                continue
            if mark["points"] > r.max_points + 1e-9:
                notes.append(f"{mark.get('source')}: {rep.student} {r.exercise}: {mark['points']:g} points is more "
                             f"than the {r.max_points:g} the item is worth; not applied")
                r.status, r.feedback = "manual", [AWAITING]
                continue
            if rep.status == "tampered":
                notes.append(f"{mark.get('source')}: {rep.student} {r.exercise}: the submission is flagged for "
                             "review; its points stay 0 until that is resolved")
                continue
            r.points = mark["points"]
            r.status = status_for(r.points, r.max_points)
            r.feedback = [f"Marked by an instructor: {r.points:g}/{r.max_points:g}."] + (
                [mark["comment"]] if mark.get("comment") else [])
            r.details["marked"] = {"points": r.points, "comment": mark.get("comment", "")}
    for key, mark in marks.items():
        if key not in used:
            notes.append(f"{mark.get('source')}: no rubric answer of {mark['student']} for {mark['lesson']} "
                         f"{mark['exercise']} in this gradebook; kept for later")
    return notes


def manual_rows(reports) -> list[dict]:
    """One row per rubric answer: what an instructor marks (and what a marks file holds)."""
    rows = []
    for rep in reports:
        for r in rep.results:
            if r.kind != "rubric":
                continue
            response = r.details.get("response", "")
            marked = r.details.get("marked") or {}
            rows.append({"student": rep.student, "lesson": rep.lesson, "exercise": r.exercise,
                         "max_points": r.max_points, "points": marked.get("points", ""),
                         "comment": marked.get("comment", ""), "response_sha256": response_sha256(response),
                         "response": response})
    return rows


def write_manual_exports(reports, folder) -> list[Path]:
    """``folder/<lesson>__<exercise>.csv``: every student's answer to one rubric item, with the
    columns a marks file needs (fill in ``points``, give the file to ``--marks``)."""
    folder = Path(folder)
    groups: dict[tuple, list] = {}
    for row in manual_rows(reports):
        groups.setdefault((row["lesson"], row["exercise"]), []).append(row)
    paths = []
    if groups:
        folder.mkdir(parents=True, exist_ok=True)
    for (lesson, exercise), rows in sorted(groups.items()):
        buf = io.StringIO()
        w = csv.DictWriter(buf, fieldnames=EXPORT_COLUMNS, lineterminator="\n")
        w.writeheader()
        for row in sorted(rows, key=lambda r: r["student"]):
            w.writerow({k: csv_cell(row[k], "\n" if k == "response" else "") for k in EXPORT_COLUMNS})
        path = folder / f"{id_file_stem(lesson)}__{id_file_stem(exercise)}.csv"
        path.write_text(buf.getvalue(), encoding="utf-8", errors="replace")
        paths.append(path)
    return paths
