"""Manual marks, identity errors, LMS exports and CSV escaping in the gradebook (tools/gradebook.py).

The LMS files follow what the vendors' importers read: Canvas's
(https://community.canvaslms.com/t5/Instructor-Guide/How-do-I-import-grades-in-the-Gradebook/ta-p/807,
canvas-lms app/models/gradebook_importer.rb: the identity columns ``Student, ID, SIS User ID,
SIS Login ID, Section``, a ``Points Possible`` row, ``Title (id)`` parsed as assignment id) and
Moodle's (https://docs.moodle.org/en/Grade_import; grade/import/csv/classes/load_data.php: the
user matched on the field chosen under "Map to", a new grade item named after its column with
the grade_item default maximum of 100).

The records are what tools/grade.mjs writes: a real rlf.grade/1 report from grading the example
lesson's instructor build in CPython, plus what the runner observed (here: identity problems).
"""

import csv
import io
import json
import re
import sys
from pathlib import Path

import jupytext
import pytest

from rlf.judge.assign import assign_all
from rlf.judge.judge import grade_submission

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tools"))
import gradebook as GB  # noqa: E402  (tools/gradebook.py)
from rlf.judge.gradebook import (CanvasIdsError, gradebook_rows, lms_csv, moodle_items_csv,  # noqa: E402
                                   parse_canvas_ids, to_csv)
from rlf.grading.results import CheckResult, GradeReport  # noqa: E402

FIX = ROOT / "tests" / "fixtures" / "grading"


@pytest.fixture(scope="module")
def reports():
    src = json.loads(jupytext.writes(jupytext.reads((FIX / "example_lesson.md").read_text(), fmt="md:myst"),
                                     fmt="ipynb"))
    res = assign_all(src, name="example_lesson.md")
    nb = json.loads(json.dumps(res.instructor))
    answer = next(c for c in nb["cells"] if (c["metadata"].get("nbgrader") or {}).get("grade_id") == "s3-d1")
    out = {}
    for student, text in (("alice", "It bootstraps from the next estimate."), ("=HYPERLINK(\"x\")", "@SUM(A1) cheat")):
        answer["source"] = text
        out[student] = grade_submission(res.master, json.dumps(nb), student).to_dict()
    answer["source"] = "A different answer, resubmitted."
    out["alice-changed"] = grade_submission(res.master, json.dumps(nb), "alice").to_dict()
    return out


def _write_records(out, recs):
    (out / "records").mkdir(parents=True, exist_ok=True)
    for old in (out / "records").glob("*.json"):
        old.unlink()
    for i, r in enumerate(recs):
        (out / "records" / f"{i:05d}.json").write_text(json.dumps(r))


def _rows(out):
    return list(csv.DictReader(io.StringIO((out / "gradebook.csv").read_text())))


def _rubric(out, student):
    return next(r for r in _rows(out) if r["exercise"] == "s3-d1" and r["student"] == student)


def _rec(reports, who, student=None, identity=()):
    return {"file": f"{who}__x.ipynb", "student": student or who, "lesson": "example", "identity": list(identity),
            "report": reports[who]}


def test_rubric_answers_await_a_mark_then_marks_merge_and_survive_regrading(tmp_path, reports):
    out = tmp_path / "grades"
    _write_records(out, [_rec(reports, "alice")])
    assert GB.main(out) == 0
    row = _rubric(out, "alice")
    assert (row["status"], row["points"], row["max_points"]) == ("awaiting-mark", "0.0", "2.0")
    assert row["response"] == "It bootstraps from the next estimate."
    fb = next((out / "feedback").glob("alice__s3*.txt")).read_text()
    assert "Awaiting a mark from an instructor." in fb and "Graded by an instructor" not in fb
    # the per-exercise export is the marks file: fill in points and a comment
    export = out / "manual" / "s3__s3-d1.csv"
    rows = list(csv.DictReader(io.StringIO(export.read_text())))
    assert [(r["student"], r["response"], r["points"]) for r in rows] == [
        ("alice", "It bootstraps from the next estimate.", "")]
    rows[0].update(points="1.5", comment="Right idea; say what it bootstraps from.")
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(rows[0]), lineterminator="\n")
    w.writeheader()
    w.writerows(rows)
    marks = tmp_path / "marks.csv"
    marks.write_text(buf.getvalue())
    assert GB.main(out, [marks]) == 0
    row = _rubric(out, "alice")
    assert (row["status"], row["points"]) == ("partial", "1.5")
    assert "Marked by an instructor: 1.5/2." in row["feedback"] and "Right idea" in row["feedback"]
    total = json.loads((out / "gradebook.json").read_text())["totals"][0]
    assert total["manual_points"] == 0.0
    fb = next((out / "feedback").glob("alice__s3*.txt")).read_text()
    assert "1.5/2" in fb and "Awaiting" not in fb
    # re-grading into the same folder (new records) keeps the mark: it lives in grades/marks.json
    _write_records(out, [_rec(reports, "alice")])
    assert GB.main(out) == 0
    assert _rubric(out, "alice")["points"] == "1.5"
    # a resubmission with another answer is not silently given the old mark
    _write_records(out, [_rec(reports, "alice-changed", student="alice")])
    assert GB.main(out) == 0
    row = _rubric(out, "alice")
    assert (row["status"], row["points"]) == ("awaiting-mark", "0.0")
    assert "the answer changed after it was marked" in row["feedback"]


def test_marks_as_json_and_bad_marks_change_nothing(tmp_path, reports, capsys):
    out = tmp_path / "grades"
    _write_records(out, [_rec(reports, "alice")])
    good = tmp_path / "m.json"
    good.write_text(json.dumps([{"student": "Alice", "lesson": "s3", "exercise": "s3-d1", "points": 2}]))
    assert GB.main(out, [good]) == 0
    assert (_rubric(out, "alice")["status"], _rubric(out, "alice")["points"]) == ("correct", "2.0")
    before = (out / "gradebook.csv").read_text()
    bad = tmp_path / "bad.csv"
    bad.write_text("student,lesson,exercise,points\nalice,s3,s3-d1,lots\n")
    assert GB.main(out, [bad]) == 1
    assert "bad.csv: line 2: points must be a number >= 0, got 'lots'" in capsys.readouterr().err
    assert (out / "gradebook.csv").read_text() == before
    assert json.loads((out / "marks.json").read_text())["marks"]  # the good mark is kept
    too_many = tmp_path / "big.csv"
    too_many.write_text("student,lesson,exercise,points\nalice,example,s3-d1,5\n")  # lesson by file id
    assert GB.main(out, [too_many]) == 0
    assert "5 points is more than the 2 the item is worth" in capsys.readouterr().out
    assert _rubric(out, "alice")["status"] == "awaiting-mark"


def test_identity_problems_go_to_the_errors_column(tmp_path, reports):
    out = tmp_path / "grades"
    msg = "the student ids disagree: metadata.rlf.student_id says alice, set_student(...) says stud-042"
    _write_records(out, [_rec(reports, "alice", identity=[msg]),
                         {"file": "y.ipynb", "student": "y", "lesson": None, "identity": ["no student id found"],
                          "report": None, "error": "cannot tell which lesson", "code": "unknown-lesson"}])
    assert GB.main(out) == 0
    rows = _rows(out)
    assert all(msg in r["errors"] for r in rows if r["student"] == "alice")
    assert "no student id found" in next(r for r in rows if r["student"] == "y")["errors"]


def test_csv_cells_cannot_be_formulas_and_the_lms_exports_hold_points(tmp_path, reports):
    out = tmp_path / "grades"
    evil = "=HYPERLINK(\"x\")"
    _write_records(out, [_rec(reports, "alice"), _rec(reports, evil)])
    marks = tmp_path / "m.csv"
    marks.write_text("student,lesson,exercise,points\nalice,s3,s3-d1,2\n")
    assert GB.main(out, [marks]) == 0
    for name in ("gradebook.csv", "gradebook-canvas.csv", "gradebook-moodle.csv", "manual/s3__s3-d1.csv"):
        cells = [c for row in csv.reader(io.StringIO((out / name).read_text())) for c in row]
        assert not [c for c in cells if c[:1] in ("=", "+", "-", "@", "\t", "\r")], name
        assert "'" + evil in cells, name
    assert "'@SUM(A1) cheat" in _rubric(out, "'" + evil)["response"]
    canvas = list(csv.reader(io.StringIO((out / "gradebook-canvas.csv").read_text())))
    full = json.loads((out / "gradebook.json").read_text())["totals"]
    alice = next(t for t in full if t["student"] == "alice")
    auth_max, auth = alice["max_points"] - 3.0, alice["points"] - alice["advisory_points"]  # (authoritative only)
    assert canvas[0] == ["Student", "ID", "SIS User ID", "SIS Login ID", "Section", "s3"]
    assert canvas[1] == ["Points Possible", "", "", "", "", f"{auth_max:g}"]
    assert next(r for r in canvas if r[0] == "alice") == ["alice", "", "", "alice", "", f"{auth:g}"]
    assert alice["points"] == next(t for t in full if t["student"] != "alice")["points"] + 2  # the mark counts
    moodle = list(csv.reader(io.StringIO((out / "gradebook-moodle.csv").read_text())))
    assert moodle[0] == ["ID number", "s3"] and ["alice", f"{auth:g}"] in moodle
    # the exercises whose digest shipped (feedback: instant) are marked advisory, and counted apart
    rows = [r for r in _rows(out) if r["student"] == "alice"]
    assert sorted(r["exercise"] for r in rows if r["advisory"] == "yes") == ["s3-a2", "s3-b2"]
    assert alice["advisory_points"] == 3.0


def test_lms_exports_hold_the_authoritative_points_and_the_advisory_ones_apart(tmp_path, reports):
    """By default the instant-feedback exercises (s3-a2, s3-b2: 3 points got, 3 possible in the
    reference; their key shipped to the student) leave both the points and the points possible
    of the LMS exports, and gradebook-advisory.csv lists them apart; --lms-points all puts them
    back. (On 9cacddc the default export carried them.)"""
    out = tmp_path / "grades"
    _write_records(out, [_rec(reports, "alice")])
    assert GB.main(out) == 0
    full = next(t for t in json.loads((out / "gradebook.json").read_text())["totals"] if t["student"] == "alice")
    advisory_max = sum(float(r["max_points"]) for r in _rows(out) if r["advisory"] == "yes")
    assert full["advisory_points"] == 3.0 and advisory_max == 3.0
    canvas = list(csv.reader(io.StringIO((out / "gradebook-canvas.csv").read_text())))
    assert canvas[1][5] == f"{full['max_points'] - advisory_max:g}"
    assert next(r for r in canvas if r[0] == "alice")[5] == f"{full['points'] - 3.0:g}"
    moodle = list(csv.reader(io.StringIO((out / "gradebook-moodle.csv").read_text())))
    assert ["alice", f"{full['points'] - 3.0:g}"] in moodle
    assert list(csv.reader(io.StringIO((out / "gradebook-advisory.csv").read_text()))) == [
        ["student", "lesson", "advisory_points", "advisory_max_points"], ["alice", "s3", "3", "3"]]
    assert GB.main(out, lms_points="all") == 0  # on request: every point
    canvas = list(csv.reader(io.StringIO((out / "gradebook-canvas.csv").read_text())))
    assert next(r for r in canvas if r[0] == "alice")[5] == f"{full['points']:g}"
    assert canvas[1][5] == f"{full['max_points']:g}"


# ---------------------------------------------------------------- LMS files that import as written
#: what canvas-lms reads as "title (assignment id)": Assignment.title_and_id
CANVAS_TITLE_ID = re.compile(r"\A(.*)\s\((\d+)\)\Z", re.S)


def _csv(path):
    return list(csv.reader(io.StringIO(path.read_text(encoding="utf-8"))))


def test_the_canvas_file_has_canvas_s_columns_a_points_possible_row_and_no_assignment_id(tmp_path, reports):
    """On d67e460 the title was `s3 (13)`: Canvas read it as assignment 13 (the points possible
    taken for an id), so the import went into whatever assignment 13 is, or failed."""
    assert CANVAS_TITLE_ID.match("s3 (13)")[2] == "13"  # the old title, as Canvas reads it
    out = tmp_path / "grades"
    bob = {**_rec(reports, "alice"), "student": "bob", "report": {**reports["alice"], "student": "bob"}}
    _write_records(out, [_rec(reports, "alice"), bob])
    assert GB.main(out) == 0
    canvas = _csv(out / "gradebook-canvas.csv")
    auth_max = next(t for t in json.loads((out / "gradebook.json").read_text())["totals"])["max_points"] - 3.0
    assert canvas[0] == ["Student", "ID", "SIS User ID", "SIS Login ID", "Section", "s3"]
    assert canvas[1] == ["Points Possible", "", "", "", "", f"{auth_max:g}"]
    assert [r[:5] for r in canvas[2:]] == [["alice", "", "", "alice", ""], ["bob", "", "", "bob", ""]]
    assert not [t for t in canvas[0][5:] if CANVAS_TITLE_ID.match(t)]
    # the course's student id may go to SIS User ID instead (an institution that sets it)
    assert GB.main(out, canvas_id_column="SIS User ID") == 0
    assert [r[:5] for r in _csv(out / "gradebook-canvas.csv")[2:]] == [["alice", "", "alice", "", ""],
                                                                       ["bob", "", "bob", "", ""]]


@pytest.mark.parametrize("fmt", ["csv", "json"])
def test_canvas_ids_map_a_lesson_to_its_assignment_as_title_and_id(tmp_path, reports, fmt):
    out = tmp_path / "grades"
    _write_records(out, [_rec(reports, "alice")])
    ids = tmp_path / f"ids.{fmt}"
    ids.write_text("lesson,canvas_id\ns3,4417\n" if fmt == "csv" else '{"s3": 4417}')
    assert GB.main(out, canvas_ids_file=ids) == 0
    title = _csv(out / "gradebook-canvas.csv")[0][5]
    assert title == "s3 (4417)" and CANVAS_TITLE_ID.match(title).groups() == ("s3", "4417")
    assert _csv(out / "gradebook-moodle.csv")[0] == ["ID number", "s3"]  # Moodle: no Canvas id


def test_a_lesson_title_that_looks_like_title_and_id_is_not_read_as_one():
    rep = GradeReport("lab (11)", "ada", [CheckResult("s3-b1", "numeric", 1, 2, "partial")])
    title = list(csv.reader(io.StringIO(lms_csv([rep], "canvas"))))[0][5]
    assert title == "lab (#11)" and not CANVAS_TITLE_ID.match(title)


@pytest.mark.parametrize("text, says", [
    ("lesson,canvas_id\ns7,4417\n", "lessons this gradebook does not hold: s7 (it holds s3)"),
    ("lesson,canvas_id\ns3,12.5\n", "line 2: the Canvas assignment id must be a whole number > 0, got '12.5'"),
    ("lesson,canvas_id\ns3,abc\n", "got 'abc'"),
    ("lesson,canvas_id\ns3,0\n", "got '0'"),
    ('{"s3": "4417x"}', "entry 's3': the Canvas assignment id must be a whole number > 0, got '4417x'"),
    ('{"s3": true}', "got True"),
    ("lesson,canvas_id\n03-mdp,4417\n", "line 2: '03-mdp' is not a lesson id"),
    ("lesson,id\ns3,4417\n", "the header needs the columns lesson, canvas_id (missing: canvas_id)"),
    ("lesson,canvas_id\ns3,4417\ns3,4418\n", "line 3: s3 is mapped twice (4417 and 4418)"),
    ("lesson,canvas_id\ns3,4417\ns12,4417\n", "Canvas assignment 4417 is mapped to both s3 and s12"),
])
def test_a_bad_canvas_ids_file_says_what_is_wrong_and_changes_nothing(tmp_path, reports, capsys, text, says):
    out = tmp_path / "grades"
    _write_records(out, [_rec(reports, "alice")])
    assert GB.main(out) == 0
    before = {p.name: p.read_text() for p in out.glob("gradebook*")}
    capsys.readouterr()
    ids = tmp_path / ("ids.json" if text.startswith("{") else "ids.csv")
    ids.write_text(text)
    assert GB.main(out, canvas_ids_file=ids) == 1
    err = capsys.readouterr().err
    assert "[grade] Canvas ids not used, nothing changed:" in err and says in err, err
    assert {p.name: p.read_text() for p in out.glob("gradebook*")} == before


def test_parse_canvas_ids_skips_blank_lines_and_ignores_other_columns():
    text = "\ufefflesson,title,canvas_id\ns3,Lesson 3,4417\n,,\n s12 ,Lesson 12, 4418 \n"
    assert parse_canvas_ids(text) == {"s3": 4417, "s12": 4418}
    with pytest.raises(CanvasIdsError, match="not valid JSON"):
        parse_canvas_ids('{"s3": 44', "x.json")


def test_moodle_items_carry_each_lessons_maximum(tmp_path, reports):
    """Moodle's CSV import cannot set a maximum: a column mapped to "New grade item" becomes an
    item of maximum 100. gradebook-moodle-items.csv says what to make first."""
    out = tmp_path / "grades"
    _write_records(out, [_rec(reports, "alice")])
    assert GB.main(out) == 0
    total = json.loads((out / "gradebook.json").read_text())["totals"][0]
    moodle = _csv(out / "gradebook-moodle.csv")
    assert moodle[0] == ["ID number", "s3"] and len(moodle) == 2  # no row could carry a maximum
    items = _csv(out / "gradebook-moodle-items.csv")
    assert items == [["Item name", "Maximum grade"], ["s3", f"{total['max_points'] - 3.0:g}"]]
    assert total["max_points"] - 3.0 != 100
    assert GB.main(out, lms_points="all") == 0  # the advisory points back in: their maximum too
    assert _csv(out / "gradebook-moodle-items.csv")[1] == ["s3", f"{total['max_points']:g}"]


def test_an_open_book_exercise_is_marked_in_the_gradebook_s_open_book_column():
    sentence = "rlf.bandits.UCB1, given these counts and values, selects the same arm"
    rep = GradeReport("s10", "ada", [CheckResult("s10-c1", "code", 2, 2, "correct", details={"open_book": sentence}),
                                     CheckResult("s10-b1", "numeric", 1, 1, "correct")])
    rows = list(csv.DictReader(io.StringIO(to_csv(gradebook_rows([rep])))))
    assert [(r["exercise"], r["open_book"]) for r in rows] == [("s10-c1", sentence), ("s10-b1", "")]


def test_a_lesson_with_no_points_possible_is_no_lms_item():
    """A lesson of instant-feedback exercises only has no authoritative points: on d67e460 it was
    a Canvas column of 0 points possible and would have been a Moodle item out of 0."""
    reps = [GradeReport("s3", "ada", [CheckResult("s3-a1", "mcq", 2, 2, "correct", details={"advisory": True})]),
            GradeReport("s4", "ada", [CheckResult("s4-b1", "numeric", 1, 2, "partial")])]
    canvas = list(csv.reader(io.StringIO(lms_csv(reps, "canvas"))))
    assert canvas[0][5:] == ["s4"] and canvas[1][5:] == ["2"] and canvas[2] == ["ada", "", "", "ada", "", "1"]
    assert moodle_items_csv(reps) == "Item name,Maximum grade\ns4,2\n"
    assert list(csv.reader(io.StringIO(lms_csv(reps, "canvas", "all"))))[0][5:] == ["s3", "s4"]
