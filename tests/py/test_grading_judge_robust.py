"""The judge against data no honest run produces (found in review, 2026-12-18).

Every case must end in a valid report for that submission, and never stop the judge for the
batch: before these fixes each one raised, killed ``judge --serve``, or stopped the gradebook.
"""

from __future__ import annotations

import copy
import io
import json
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests" / "fixtures" / "grading"))

import make_fixtures  # noqa: E402

from rlf.grading.runner import Session  # noqa: E402
from rlf.judge.plan import plan_submission  # noqa: E402
from rlf.judge.judge import judge, serve  # noqa: E402
from rlf.grading.results import validate_report  # noqa: E402


@pytest.fixture(scope="module")
def lesson():
    return make_fixtures.honest_run()


def _valid(rep):
    d = rep.to_dict()
    json.dumps(d, allow_nan=False)  # what serve writes
    assert validate_report(d) == []
    return d


def test_non_finite_numbers_in_the_cell_log_do_not_stop_serve(lesson, tmp_path):
    res, honest, _, run = lesson
    (tmp_path / "s3.master.json").write_text(json.dumps(res.master))
    run = copy.deepcopy(run)
    run["cells"][0]["duration"] = float("inf")
    run["cells"][1]["line"] = float("nan")
    reqs = [{"id": 1, "op": "judge", "lesson": "s3", "submission": honest, "student": "alice", "run": json.dumps(run)},
            {"id": 2, "op": "plan", "lesson": "s3", "submission": honest, "student": "bob"}]
    out = io.StringIO()
    serve(tmp_path, io.StringIO("".join(json.dumps(r) + "\n" for r in reqs)), out)
    answers = [json.loads(line) for line in out.getvalue().splitlines()]
    assert [a["id"] for a in answers] == [1, 2] and answers[0]["report"]["points"] == 14
    assert "plan" in answers[1] and "error" not in answers[1]


@pytest.mark.parametrize("case", ["bigint", "zero_d", "deep_snapshot", "huge_int_text", "many_labels"])
def test_odd_run_data_is_graded_not_raised(lesson, case):
    res, _, plan, run = lesson
    run = copy.deepcopy(run)
    kw = {}
    if case == "bigint":  # a code result no float holds
        run["calls"]["s3-c1"]["records"][0]["out"] = [10 ** 400, 0, 0, 0]
    elif case == "zero_d":  # a 0-d array where a list of parts is expected
        run["calls"]["s3-c1"]["records"][0]["out"] = {"__nd__": "f8", "shape": [], "data": [0.0]}
    elif case == "deep_snapshot":  # the runner's after-snapshot is made in the student's kernel
        kw["snapshots"] = [json.dumps({"builtins.abs": 1}), "[" * 100000 + "]" * 100000]
    elif case == "huge_int_text":
        run = json.dumps(run).replace('"schema"', '"x":' + "9" * 5000 + ',"schema"', 1)
    elif case == "many_labels":
        run["answers"]["s3-a1"] = {"value": ["Z"] * 300_000}
    rep = judge(res.master, plan, run if isinstance(run, str) else json.dumps(run), **kw)
    d = _valid(rep)
    assert rep.points <= 14
    if case == "many_labels":
        assert len(rep.result("s3-a1").feedback) <= 3 and rep.result("s3-a1").points == 0
    if case in ("bigint", "zero_d"):
        assert rep.result("s3-c1").points < 5 and d["status"] == "graded"


@pytest.mark.parametrize("change", ["grade_id_list", "cell_id_list", "points_text", "source_int", "nested_json"])
def test_a_notebook_with_wrongly_typed_fields_is_rejected_with_a_verdict(lesson, change):
    res, honest, _, _ = lesson
    nb = json.loads(honest)
    answer = next(c for c in nb["cells"] if (c["metadata"].get("nbgrader") or {}).get("grade_id") == "s3-b2")
    if change == "grade_id_list":
        answer["metadata"]["nbgrader"]["grade_id"] = ["s3-b2"]
    elif change == "cell_id_list":
        answer["id"] = ["x"]
    elif change == "points_text":
        answer["metadata"]["nbgrader"]["points"] = "two"
    elif change == "source_int":
        answer["source"] = ["x = 1\n", 5]
    text = json.dumps(nb) if change != "nested_json" else "[" * 100000 + "]" * 100000
    plan = plan_submission(res.master, text, "alice")
    rep = judge(res.master, plan, "{}")
    _valid(rep)
    codes = rep.verdict_codes()
    assert rep.points <= 14
    if change in ("source_int", "nested_json", "grade_id_list"):
        assert not plan["ok"] and ("malformed-notebook" in codes or "malformed-json" in codes), codes


def test_a_lone_surrogate_reaches_no_writer(lesson, tmp_path):
    """A \\ud800 escape in a rubric answer once stopped tools/gradebook.py for the whole batch."""
    import subprocess

    res, honest, _, _ = lesson
    nb = make_fixtures._set(json.loads(honest), "s3-d1", "my answer \ud800 here")
    (tmp_path / "s3.master.json").write_text(json.dumps(res.master))
    sub = json.dumps(nb)
    assert "\\ud800" in sub
    plan_req = {"id": 1, "op": "plan", "lesson": "s3", "submission": sub, "student": "mallory\udfff"}
    out = io.StringIO()
    serve(tmp_path, io.StringIO(json.dumps(plan_req) + "\n"), out)
    plan = json.loads(out.getvalue())["plan"]
    s = Session(plan)
    s.run_all()
    out = io.StringIO()
    serve(tmp_path, io.StringIO(json.dumps(dict(plan_req, op="judge", run=s.results_json())) + "\n"), out)
    report = json.loads(out.getvalue())["report"]
    json.dumps(report, ensure_ascii=False).encode("utf-8")  # valid UTF-8 throughout
    # and the gradebook writes every file for a batch that holds it
    (tmp_path / "out" / "records").mkdir(parents=True)
    rec = {"file": "mallory__s3.ipynb", "student": "mallory\ud800", "lesson": "s3", "identity": [], "report": report}
    (tmp_path / "out" / "records" / "m.json").write_text(json.dumps(rec))
    p = subprocess.run([sys.executable, str(ROOT / "tools" / "gradebook.py"), str(tmp_path / "out")],
                       capture_output=True, text=True, cwd=ROOT)
    assert p.returncode == 0, p.stderr[-500:]
    assert "my answer" in (tmp_path / "out" / "gradebook.csv").read_text(encoding="utf-8")


def test_two_files_for_one_student_and_lesson_are_flagged(lesson, tmp_path):
    import subprocess

    from rlf.judge.judge import grade_submission

    res, honest, _, _ = lesson
    out = tmp_path / "out"
    (out / "records").mkdir(parents=True)
    for name, text in (("bob__s3", honest), ("mallory/bob__s3", json.dumps(make_fixtures.blank(res)))):
        rep = grade_submission(res.master, text, "bob").to_dict()
        (out / "records" / f"{name.replace('/', '_')}.json").write_text(
            json.dumps({"file": f"{name}.ipynb", "student": "bob", "lesson": "s3", "identity": [], "report": rep}))
    p = subprocess.run([sys.executable, str(ROOT / "tools" / "gradebook.py"), str(out)], capture_output=True, text=True,
                       cwd=ROOT)
    assert p.returncode == 0, p.stderr[-500:]
    import csv

    rows = list(csv.DictReader(io.StringIO((out / "gradebook.csv").read_text())))
    assert len(rows) == 14 and all("duplicate-submission" in r["errors"] for r in rows)
