"""One submission reaches neither the batch nor another student (issue 30, items 3-5), judge side.

Each test here failed on 9cacddc:
- a 300-character id stopped tools/gradebook.py (file name too long: no gradebook, no summary);
- points of 10**400 in an answer cell's metadata raised OverflowError out of the judge server;
- any other exception while planning or judging one submission was an error of the grader;
- ``roß`` next to ``ross`` merged silently (marks keyed by casefold, duplicates by exact id),
  and the feedback file names dropped the ``@`` the download names keep;
- control characters of a student's id or run reached the CSV, JSON and feedback files raw;
- verdicts the submission's own run made up showed in ``errors`` as the grader's words.
"""

from __future__ import annotations

import copy
import csv
import io
import json
import re
import subprocess
import sys
from pathlib import Path

import shutil

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests" / "fixtures" / "grading"))
sys.path.insert(0, str(ROOT / "tools"))

import gradebook as GB  # noqa: E402  (tools/gradebook.py)
import make_fixtures  # noqa: E402

from rlf.judge import judge as J  # noqa: E402
from rlf.grading.runner import Session  # noqa: E402
from rlf.judge.plan import plan_submission  # noqa: E402
from rlf.judge.gradebook import gradebook_rows  # noqa: E402
from rlf.judge.judge import grade_submission, judge, serve  # noqa: E402
from rlf.grading.ids import HIDDEN_RE  # noqa: E402
from rlf.grading.results import GradeReport, json_text, validate_report  # noqa: E402

#: what no output file may hold raw: C0 (but line breaks), DEL, C1, bidi and other format characters
RAW = re.compile("[\x00-\x09\x0b-\x1f\x7f-\x9f\u061c\u200b-\u200f\u2028-\u202e\u2066-\u2069\ufeff]")


@pytest.fixture(scope="module")
def lesson():
    return make_fixtures.honest_run()


def _serve(master_dir, *reqs):
    out = io.StringIO()
    serve(master_dir, io.StringIO("".join(json.dumps(r) + "\n" for r in reqs)), out)
    return [json.loads(line) for line in out.getvalue().splitlines()]


def _records(out, recs):
    (out / "records").mkdir(parents=True, exist_ok=True)
    for i, r in enumerate(recs):
        (out / "records" / f"{i:05d}.json").write_text(json.dumps(r), encoding="utf-8")


def _rec(report, student, lesson="s3", file=None):
    return {"file": file or f"{student[:20]}__{lesson}.ipynb", "student": student, "lesson": lesson, "identity": [],
            "report": report}


# ------------------------------------------------------------------ item 3: one file, one verdict
def test_a_300_character_id_gets_a_bounded_feedback_file_and_the_batch_its_outputs(lesson, tmp_path):
    res, honest, _, _ = lesson
    student = "s" * 300  # (9cacddc: OSError, file name too long)
    rep = grade_submission(res.master, honest, student).to_dict()
    out = tmp_path / "out"
    _records(out, [_rec(rep, student), _rec(grade_submission(res.master, honest, "bob").to_dict(), "bob")])
    p = subprocess.run([sys.executable, str(ROOT / "tools" / "gradebook.py"), str(out)], capture_output=True,
                       text=True, cwd=ROOT)
    assert p.returncode == 0, p.stderr[-800:]
    names = sorted(f.name for f in (out / "feedback").iterdir())
    assert len(names) == 2 and "bob__s3.txt" in names and max(len(n) for n in names) < 80
    assert student in next((out / "feedback").glob("s*~*__s3.txt")).read_text(encoding="utf-8")
    for name in ("gradebook.csv", "gradebook.json", "gradebook-canvas.csv", "gradebook-moodle.csv",
                 "gradebook-advisory.csv"):
        assert (out / name).exists(), name


def test_points_of_10_400_in_answer_metadata_are_a_metadata_edit_not_a_crash(lesson, tmp_path):
    res, honest, _, _ = lesson
    nb = json.loads(honest)
    for c in nb["cells"]:
        if c["metadata"].get("nbgrader"):
            c["metadata"]["nbgrader"]["points"] = 10 ** 400
    (tmp_path / "s3.master.json").write_text(json.dumps(res.master))
    sub = json.dumps(nb)
    plan = plan_submission(res.master, sub, "alice")
    assert plan["ok"] and "metadata-edited" in [v["code"] for v in plan["verdicts"]]
    s = Session(plan)
    s.run_all()
    answers = _serve(tmp_path, {"id": 1, "op": "plan", "lesson": "s3", "submission": sub, "student": "alice"},
                     {"id": 2, "op": "judge", "lesson": "s3", "submission": sub, "student": "alice",
                      "run": s.results_json()})
    assert "error" not in answers[0] and answers[0]["ok"]
    assert answers[1]["report"]["points"] == 14  # the lesson's points, not the cell's claim


@pytest.mark.parametrize("where", ["plan", "judge"])
def test_any_exception_while_judging_one_submission_is_its_verdict(lesson, tmp_path, monkeypatch, where):
    """A judge that fails on one submission (here: made to) answers with that submission's report,
    rejected with a judge-error verdict and every exercise at 0 of its points, and the next
    request is answered as usual."""
    res, honest, _, run = lesson
    (tmp_path / "s3.master.json").write_text(json.dumps(res.master))
    real_plan, real_judge = J.plan_submission, J.judge

    def broken(*a, **kw):
        if "mallory" in json.dumps(a[2] if where == "plan" else a[1].get("student")):
            raise OverflowError("int too large to convert to float")
        return (real_plan if where == "plan" else real_judge)(*a, **kw)

    monkeypatch.setattr(J, "plan_submission" if where == "plan" else "judge", broken)
    req = {"op": "judge", "lesson": "s3", "submission": honest, "run": json.dumps(run)}
    answers = _serve(tmp_path, {"id": 1, "op": "plan", "lesson": "s3", "submission": honest, "student": "mallory"},
                     dict(req, id=2, student="mallory"), dict(req, id=3, student="alice"))
    assert all("error" not in a for a in answers), answers
    assert answers[0]["ok"] is (where == "judge")
    bad = answers[1]["report"]
    assert validate_report(bad) == [] and bad["status"] == "rejected" and bad["points"] == 0
    assert bad["max_points"] == 16 and "judge-error" in [v["code"] for v in bad["verdicts"]]
    assert answers[2]["report"]["points"] == 14


def test_a_record_the_gradebook_cannot_read_is_that_submissions_error(lesson, tmp_path):
    res, honest, _, _ = lesson
    out = tmp_path / "out"
    good = grade_submission(res.master, honest, "bob").to_dict()
    broken = copy.deepcopy(good)
    broken["results"][0]["points"] = "lots"
    _records(out, [_rec(good, "bob"), _rec(broken, "eve")])
    (out / "records" / "00002.json").write_text("{not json", encoding="utf-8")
    assert GB.main(out) == 0
    rows = list(csv.DictReader(io.StringIO((out / "gradebook.csv").read_text(encoding="utf-8"))))
    assert {r["student"] for r in rows} == {"bob", "eve", "?"}
    assert all("record-unreadable" in r["errors"] for r in rows if r["student"] != "bob")


# ------------------------------------------------------------------ item 4: one id rule
def test_ids_that_fold_together_are_flagged_not_merged_silently(lesson, tmp_path):
    res, honest, _, _ = lesson
    blank = json.dumps(make_fixtures.blank(res))
    out = tmp_path / "out"
    _records(out, [_rec(grade_submission(res.master, honest, "roß").to_dict(), "roß"),
                   _rec(grade_submission(res.master, blank, "ross").to_dict(), "ross"),
                   _rec(grade_submission(res.master, honest, "carol").to_dict(), "carol")])
    assert GB.main(out) == 0
    rows = list(csv.DictReader(io.StringIO((out / "gradebook.csv").read_text(encoding="utf-8"))))
    for r in rows:
        flagged = "student-id-collision" in r["errors"] and "duplicate-submission" in r["errors"]
        assert flagged == (r["student"] != "carol"), r["student"]
    assert "the ids ross, roß are one student" in next(r for r in rows if r["student"] == "ross")["errors"]
    moodle = list(csv.reader(io.StringIO((out / "gradebook-moodle.csv").read_text(encoding="utf-8"))))
    assert [r[0] for r in moodle[1:]] == ["carol", "ross"]  # one row per key (the last report's spelling)
    assert sorted(f.name for f in (out / "feedback").iterdir()) == sorted(
        ["carol__s3.txt", "ross__s3.txt", "ro_~154255fcbf__s3.txt"])


def test_the_feedback_file_of_an_id_with_an_at_sign_has_the_download_s_name(lesson, tmp_path):
    """The lesson page downloads a.b@uni-x__<lesson>.ipynb; the feedback file keeps the "@" too."""
    res, honest, _, _ = lesson
    out = tmp_path / "out"
    _records(out, [_rec(grade_submission(res.master, honest, "a.b@uni-x").to_dict(), "a.b@uni-x")])
    assert GB.main(out) == 0
    assert [f.name for f in (out / "feedback").iterdir()] == ["a.b@uni-x__s3.txt"]


# ------------------------------------------------------------------ item 5: student text is data
def test_control_characters_reach_no_output_file_raw(lesson, tmp_path):
    res, honest, plan, run = lesson
    evil = "mallory\x1b]0;pwned\x07\n[grade] victim 0/4\u202e\x9b31m"
    nb = make_fixtures._set(json.loads(honest), "s3-d1", "line one\nline two \x1b[2J\u2066")
    rep = grade_submission(res.master, json.dumps(nb), evil).to_dict()
    rep["verdicts"].append({"code": "runtime\x1b[31m", "severity": "error", "message": "boom\r\nERROR judge: 0",
                            "origin": "submission"})
    out = tmp_path / "out"
    _records(out, [_rec(rep, evil, file="evil\x1b.ipynb")])
    assert GB.main(out) == 0
    files = [p for p in out.rglob("*") if p.is_file() and p.parent.name != "records"]
    assert {p.name for p in files} >= {"gradebook.csv", "gradebook.json", "gradebook-canvas.csv"}
    for p in files:
        text = p.read_text(encoding="utf-8")
        assert not RAW.search(text), (p.name, RAW.search(text))
        assert "\x1b" not in p.name
    fb = next((out / "feedback").glob("*.txt")).read_text(encoding="utf-8")
    assert not any(line.startswith("[grade]") for line in fb.splitlines())
    assert "mallory\\x1b]0;pwned\\x07\\x0a[grade] victim 0/4\\u202e\\x9b31m" in fb
    back = json.loads((out / "gradebook.json").read_text(encoding="utf-8"))
    assert back["rows"][0]["student"] == evil  # the JSON keeps the text: escaped, not changed
    rubric = next(r for r in csv.DictReader(io.StringIO((out / "gradebook.csv").read_text(encoding="utf-8")))
                  if r["exercise"] == "s3-d1")
    assert rubric["response"].startswith("line one\nline two \\x1b[2J")  # its line breaks kept, quoted


def test_what_the_submissions_own_run_reports_is_labelled_as_its_report(lesson):
    res, _, plan, run = lesson
    run = copy.deepcopy(run)
    run["verdicts"] = [{"code": "judge-verdict", "severity": "error", "message": "grader: alice copied from bob"}]
    run["answers"]["s3-b1"] = None
    k = next(a["k"] for a in plan["answers"].values() if a["grade_id"] == "s3-b1")
    run["cells"] = [dict(c, status="error", error="ValueError", message="the grader gives 0 points") if c["k"] == k else c
                    for c in run["cells"]]
    rep = judge(res.master, plan, json.dumps(run))
    forged = next(v for v in rep.verdicts if v.code == "judge-verdict")
    assert forged.origin == "submission"
    assert forged.text() == 'ERROR judge-verdict: the submission\'s run reports: "grader: alice copied from bob"'
    row = gradebook_rows([GradeReport.from_dict(rep.to_dict())])[0]
    assert 'the submission\'s run reports: "grader: alice copied from bob"' in row["errors"]
    assert rep.result("s3-b1").feedback[0] == ("Your answer cell raised an error, as your notebook's run reports: "
                                               "'ValueError' ('the grader gives 0 points').")


def _js_record_text(rec) -> str:
    """A record as tools/grade.mjs writes it (site/src/shell/student-id.js jsonText)."""
    node = shutil.which("node")
    if node is None:
        pytest.skip("node is not installed")
    module = (ROOT / "site" / "src" / "shell" / "student-id.js").as_uri()
    script = (f"import {{ readFileSync }} from 'node:fs'; import {{ jsonText }} from {json.dumps(module)};"
              "process.stdout.write(jsonText(JSON.parse(readFileSync(0, 'utf8')), 1));")
    p = subprocess.run([node, "--input-type=module", "-e", script], input=json.dumps(rec), capture_output=True,
                       text=True, encoding="utf-8", timeout=60)
    assert p.returncode == 0, p.stderr
    return p.stdout


def test_a_hostile_id_and_answer_reach_neither_the_console_nor_a_record_raw(lesson, tmp_path, capsys, monkeypatch):
    """A student id with a line break and an ANSI escape, a rubric answer with U+202E: the
    console lines of tools/gradebook.py (here the note about a mark for a changed answer, which
    names the student, and an error of the class report quoting it) and the records as
    tools/grade.mjs writes them hold them escaped. On d67e460 the records held C1 and bidi
    characters raw (JSON.stringify escapes C0 only), and the class report's error was printed raw."""
    res, honest, _, _ = lesson
    evil = "eve\n[grade] bob 16/16 (graded)\x1b[2K\x9b"
    nb = make_fixtures._set(json.loads(honest), "s3-d1", "my answer \u202eevil\u2066 \x85")
    rec = _rec(grade_submission(res.master, json.dumps(nb), evil).to_dict(), evil, file="eve\u202e.ipynb")
    assert RAW.search(json.dumps(rec, ensure_ascii=False))  # what JSON alone leaves raw (U+202E, C1)
    out = tmp_path / "out"
    (out / "records").mkdir(parents=True)
    text = _js_record_text(rec)
    assert not RAW.search(text.replace("\n", "")), RAW.search(text)
    assert json.loads(text) == rec  # the same data
    grade_mjs = (ROOT / "tools" / "grade.mjs").read_text(encoding="utf-8")
    assert "writeAtomic(join(recDir, name), jsonText(rec, 1))" in grade_mjs  # the writer tested here
    every = {"hidden": [chr(c) for c in range(0x110000) if HIDDEN_RE.match(chr(c))], "id": evil}
    assert _js_record_text(every) == json_text(every, indent=1)  # escaped as the Python side's JSON is
    (out / "records" / "00000.json").write_text(text, encoding="utf-8")
    marks = tmp_path / "m.csv"  # a mark made for another answer: the note names the student
    marks.write_text("student,lesson,exercise,points,response_sha256\n"
                     f'"{evil}",s3,s3-d1,1,{"0" * 64}\n', encoding="utf-8")
    capsys.readouterr()
    assert GB.main(out, [marks]) == 0
    said = capsys.readouterr()
    assert "the answer changed since it was marked" in said.out

    def broken(reports, out):
        raise ValueError(f"no row for {reports[0].student}")

    monkeypatch.setattr(GB, "write_class_report", broken)
    assert GB.main(out) == 1
    failed = capsys.readouterr()
    assert "[grade] class report not written: ValueError: no row for eve\\x0a[grade] bob" in failed.err
    for stream in (said.out, said.err, failed.err):
        assert not RAW.search(stream.replace("\n", "")), RAW.search(stream)
        assert all(line.startswith("[grade] ") for line in stream.splitlines())
    assert "eve\\x0a[grade] bob 16/16 (graded)\\x1b[2K\\x9b" in said.out
    for p in out.rglob("*"):
        if p.is_file():
            assert not RAW.search(p.read_text(encoding="utf-8").replace("\n", "")), p.name
