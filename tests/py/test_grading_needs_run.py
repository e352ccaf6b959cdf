"""Submissions with nothing to run for points are judged without a kernel (judge.needs_run).

A lesson of rubrics only (11-lab-lander: 160 points, all marked by a person) used to replay two
DQN trainings in the grader's browser for no point. The judge decides from the master whether
a run is needed; a runner that sends no run for a lesson that needs one gets nothing.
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

from rlf.judge.plan import plan_submission  # noqa: E402
from rlf.judge.judge import needs_run, serve  # noqa: E402


@pytest.fixture(scope="module")
def built():
    res = make_fixtures.builds()
    return res, json.dumps(make_fixtures.honest(res))


def rubric_only(master):
    m = copy.deepcopy(master)
    m["secrets"]["keys"] = {k: v for k, v in m["secrets"]["keys"].items() if v["kind"] == "rubric"}
    assert m["secrets"]["keys"], "the example lesson has a rubric exercise"
    return m


def ask(tmp_path, master, reqs):
    (tmp_path / "s3.master.json").write_text(json.dumps(master))
    out = io.StringIO()
    serve(tmp_path, io.StringIO("".join(json.dumps(r) + "\n" for r in reqs)), out)
    return [json.loads(line) for line in out.getvalue().splitlines()]


def test_the_master_decides_whether_a_run_is_needed(built):
    res, honest = built
    plan = plan_submission(res.master, honest, "alice")
    assert needs_run(res.master, plan) is True
    assert needs_run(rubric_only(res.master), plan) is False
    rejected = plan_submission(res.master, "{not json", "alice")
    assert rejected["ok"] is False and needs_run(res.master, rejected) is False


def test_a_rubric_only_lesson_is_judged_on_its_text_without_a_run(built, tmp_path):
    res, honest = built
    base = {"lesson": "s3", "submission": honest, "student": "alice"}
    plan, judged = ask(tmp_path, rubric_only(res.master), [{"id": 1, "op": "plan", **base},
                                                          {"id": 2, "op": "judge", **base, "run": None}])
    assert plan["needs_run"] is False
    rep = judged["report"]
    assert rep["status"] == "graded"
    assert [v["code"] for v in rep["verdicts"]] == []
    assert {r["status"] for r in rep["results"]} == {"manual"}  # the honest answers, for a person to mark
    assert rep["points"] == 0 and rep["max_points"] == sum(
        v["points"] for v in rubric_only(res.master)["secrets"]["keys"].values())


def test_a_runner_cannot_skip_a_run_that_counts(built, tmp_path):
    res, honest = built
    base = {"lesson": "s3", "submission": honest, "student": "alice"}
    plan, judged = ask(tmp_path, res.master, [{"id": 1, "op": "plan", **base}, {"id": 2, "op": "judge", **base, "run": None}])
    assert plan["needs_run"] is True
    rep = judged["report"]
    assert "run-unreadable" in [v["code"] for v in rep["verdicts"]]
    assert rep["points"] == 0
