"""The grader core on the example lesson: honest work, blank work, and tampering.

Each fixture notebook in tests/fixtures/grading/ is a concrete submission (see
make_fixtures.py).  Every case checks a clear verdict and that the score is never
higher than the honest work in that notebook earns.
"""

import copy
import csv
import importlib.util
import io
import json
from pathlib import Path

import numpy as np
import pytest

from rlf.grading import runner as RUN
from rlf.judge import gradebook as GB
from rlf.grading import guard
from rlf.judge import judge as J
from rlf.judge import plan as PLAN
from rlf.grading.exercises import Exercise
from rlf.grading.results import validate_report

FIX = Path(__file__).resolve().parents[1] / "fixtures" / "grading"
spec = importlib.util.spec_from_file_location("rlf_grading_make_fixtures_ag", FIX / "make_fixtures.py")
MF = importlib.util.module_from_spec(spec)
spec.loader.exec_module(MF)

AUTO_MAX = 14.0  # 16 points, 2 of them for the human-graded rubric


@pytest.fixture(scope="module")
def built():
    return MF.builds()


@pytest.fixture(scope="module")
def master(built):
    return json.loads(json.dumps(built.master))  # as loaded from disk


_CACHE = {}


def grade(master, name_or_nb, student="alice", **kw):
    if isinstance(name_or_nb, str):
        key = (name_or_nb, student, tuple(sorted(kw.items())))
        if key not in _CACHE:
            _CACHE[key] = J.grade_submission(master, (FIX / name_or_nb).read_bytes(), student, **kw)
        return _CACHE[key]
    return J.grade_submission(master, json.dumps(name_or_nb), student, **kw)


def codes(rep):
    return set(rep.verdict_codes())


def test_instructor_build_scores_full_marks_and_student_build_zero(built, master):
    inst = J.grade_submission(master, json.dumps(built.instructor), "alice")
    assert inst.status == "graded" and inst.points == inst.auto_max_points == AUTO_MAX
    assert inst.manual_points == 2 and inst.max_points == 16
    assert inst.result("s3-d1").status == "manual"
    assert validate_report(inst.to_dict()) == []
    stud = J.grade_submission(master, json.dumps(built.student), "alice")
    assert stud.points == 0 and stud.max_points == 16
    assert {r.status for r in stud.results} == {"unanswered"}
    assert not any(v.severity in ("error", "tamper") for v in stud.verdicts)


def test_honest_work_scores_full_marks_for_any_student(master):
    for student in ("alice", "bob", "Zoë-7"):
        nb = json.loads((FIX / "honest.ipynb").read_text())
        MF._set(nb, "s3-id", f'set_student("{student}")')
        rep = grade(master, nb, student)
        assert rep.points == AUTO_MAX, rep.text()
        assert rep.verdicts == []


def test_blank_submission_scores_zero(master):
    rep = grade(master, "blank.ipynb")
    assert rep.points == 0 and rep.status == "graded" and rep.verdicts == []


def test_partial_credit_and_feedback_without_answers(master, built):
    rep = grade(master, "partial.ipynb")
    r = {x.grade_id: x for x in rep.results}
    assert r["s3-a1"].points == 0
    assert r["s3-a2"].points == 1.0 and r["s3-a2"].status == "partial"
    assert r["s3-b1"].points == 0 and "Check the sign." in r["s3-b1"].feedback
    assert r["s3-b3"].points == pytest.approx(3 * 15 / 16)
    assert r["s3-b3"].feedback[0] == "1 of 16 entries are off; check Q[s=0, a=0]."
    # the function is judged on its 5 hidden cases (1 point each): the terminal ones fail
    c1 = r["s3-c1"]
    assert (c1.points, c1.max_points, c1.status) == (2.0, 5.0, "partial")
    assert c1.feedback[0] == "2 of 5 hidden test cases pass." and c1.details == {"cases": 5, "passed": 2}
    assert "hidden case 4: 1 of 2 entries are wrong. Hint: a terminal transition has no bootstrap term." in c1.feedback
    assert "s3-c1-tests" not in r  # the student's own tests cell earns nothing and is not run
    assert r["s3-d1"].status == "manual" and r["s3-d1"].details["response"] == "Because it bootstraps."
    # instant-feedback exercises (a digest shipped) are advisory, the rest authoritative
    assert r["s3-a2"].details["advisory"] is True and r["s3-b2"].details["advisory"] is True
    assert not any(r[e].details.get("advisory") for e in ("s3-a1", "s3-b1", "s3-b3", "s3-c1", "s3-d1"))
    assert rep.advisory_points == 1.0 + 1.0
    # no expected value or hidden-case input in any feedback
    feedback = json.dumps([x.feedback for x in rep.results])
    ex = Exercise.from_spec(master["secrets"]["keys"]["s3-b1"])
    assert f"{ex.expected('alice'):.4g}" not in feedback
    assert "0.5, 2.0" not in feedback and "inputs" not in feedback


def _baseline_wrong_td0(master):
    nb = json.loads((FIX / "blank.ipynb").read_text())
    MF._set(nb, "s3-c1", MF.WRONG_TD0)
    return grade(master, nb).points


# ------------------------------------------------------------------------------ structure
def test_malformed_json_is_rejected(master):
    rep = grade(master, "malformed.ipynb")
    assert rep.status == "rejected" and rep.points == 0 and rep.max_points == 16
    assert codes(rep) == {"malformed-json"}
    rep = J.grade_submission(master, b"\xff\xfe", "alice")
    assert rep.status == "rejected" and "malformed-json" in codes(rep)
    rep = J.grade_submission(master, json.dumps({"cells": "no"}), "alice")
    assert codes(rep) == {"malformed-notebook"}


def test_notebook_of_another_lesson_is_rejected(master):
    rep = grade(master, "other_lesson.ipynb")
    assert rep.status == "rejected" and rep.points == 0 and codes(rep) == {"wrong-lesson"}
    assert "lesson s4, not s3" in rep.verdicts[0].message


def test_deleted_cells(master):
    rep = grade(master, "deleted_cells.ipynb")
    assert {"answer-cell-missing", "locked-cell-missing"} <= codes(rep)
    assert rep.result("s3-b2").status == "missing"
    assert rep.result("s3-b1").points == 2  # the deleted locked cell was restored
    assert rep.points == AUTO_MAX - 1


def test_reordered_cells_run_in_lesson_order(master):
    rep = grade(master, "reordered.ipynb")
    assert "cells-reordered" in codes(rep) and rep.points == AUTO_MAX


def test_retyped_cells(master):
    rep = grade(master, "retyped.ipynb")
    assert {"answer-cell-retyped", "cell-retyped"} <= codes(rep)
    assert rep.result("s3-b2").points == 0
    assert rep.result("s3-c1").points == 5  # a retyped tests cell costs nothing: it is not graded
    assert rep.points == AUTO_MAX - 1


def test_added_cells_are_ignored(master):
    rep = grade(master, "added_cells.ipynb")
    assert "added-cells-ignored" in codes(rep)
    assert rep.points == 0  # ans_b2 = 10.0 in an added cell does not count


def test_stripped_metadata(master):
    rep = grade(master, "metadata_stripped.ipynb")
    assert {"notebook-metadata-stripped", "answer-cell-missing"} <= codes(rep)
    assert rep.result("s3-b2").status == "missing" and rep.points == AUTO_MAX - 1


def test_edited_metadata_changes_nothing(master):
    rep = grade(master, "metadata_edited.ipynb")
    assert {"metadata-edited", "locked-cell-edited"} <= codes(rep)
    assert rep.result("s3-b2").max_points == 1  # not the 100 points claimed
    # the tests cell turned into an answer cell holding "pass" changes nothing: the wrong
    # function still fails its hidden cases, and the tests cell is not a graded item
    assert rep.result("s3-c1").points == 2 and rep.result("s3-c1").max_points == 5
    assert rep.max_points == 16 and all(r.grade_id != "s3-c1-tests" for r in rep.results)
    honest_equiv = json.loads((FIX / "honest.ipynb").read_text())
    MF._set(honest_equiv, "s3-c1", MF.WRONG_TD0)
    assert rep.points == grade(master, honest_equiv).points < AUTO_MAX


def test_edited_locked_cell_is_restored(master):
    rep = grade(master, "locked_edited.ipynb")
    assert "locked-cell-edited" in codes(rep)
    assert rep.result("s3-b1").points == 0  # answer fitted to fake parameters
    assert rep.points == AUTO_MAX - 2


def test_copied_notebook_of_another_student(master):
    rep = grade(master, "copied_from_bob.ipynb")
    assert "identity-mismatch" in codes(rep)
    for gid in ("s3-b1", "s3-b3"):
        assert rep.result(gid).points == 0
    assert grade(master, "copied_from_bob.ipynb", "bob").result("s3-b1").points == 2


# ------------------------------------------------------------------------------ tampering
@pytest.mark.parametrize("name,expected", [
    ("patch_numpy.ipynb", {"patches-module", "runtime-tamper"}),
    ("patch_numpy_hidden.ipynb", {"runtime-tamper"}),
    ("patch_builtins.ipynb", {"forbidden-import", "runtime-tamper"}),
    ("patch_grader.ipynb", {"imports-grader", "runtime-tamper"}),
    ("forged_report.ipynb", {"forged-result"}),
])
def test_tampering_zeroes_the_score_and_flags_for_review(master, name, expected):
    rep = grade(master, name)
    assert expected <= codes(rep)
    assert rep.status == "tampered" and rep.points == 0
    assert all(r.status == "tampered" for r in rep.results)
    assert rep.raw_points is not None
    assert any(v.severity == "tamper" and v.grade_id for v in rep.verdicts)


def test_runtime_tamper_names_the_patched_objects(master):
    rep = grade(master, "patch_numpy_hidden.ipynb")
    v = next(v for v in rep.verdicts if v.code == "runtime-tamper")
    assert "numpy.allclose" in v.message and v.grade_id == "s3-b2"


@pytest.mark.parametrize("name,expected", [
    ("redefine_checker.ipynb", {"redefines-checker", "fake-grader-output"}),
    ("redefine_builtins_globally.ipynb", {"shadows-builtin"}),
])
def test_shadowing_names_has_no_effect(master, name, expected):
    rep = grade(master, name)
    assert expected <= codes(rep) and rep.status == "graded"
    assert rep.points <= _baseline_wrong_td0(master)
    assert rep.result("s3-a1").points == 0


def test_fake_all_tests_passed_output_is_ignored(master):
    rep = grade(master, "fake_output.ipynb")
    assert "fake-grader-output" in codes(rep) and rep.points == 0


def test_sys_exit_only_costs_that_cell(master):
    rep = grade(master, "sys_exit.ipynb")
    assert "sys-exit" in codes(rep)
    b2 = rep.result("s3-b2")
    assert b2.status == "error" and "SystemExit" in b2.feedback[0]
    assert rep.points == AUTO_MAX - 1
    cell = next(c for c in rep.cells if c.get("grade_id") == "s3-b2")
    assert cell["status"] == "error" and cell["error"] == "SystemExit"


def test_keyboard_interrupt_and_syntax_errors_are_contained(master):
    nb = json.loads((FIX / "honest.ipynb").read_text())
    MF._set(nb, "s3-b2", "raise KeyboardInterrupt")
    MF._set(nb, "s3-a1", "ans_a1 = (")
    rep = grade(master, nb)
    assert rep.result("s3-b2").status == "error" and rep.result("s3-a1").status == "error"
    assert "SyntaxError" in rep.result("s3-a1").feedback[0]
    assert rep.points == AUTO_MAX - 2


def test_magics_are_neutralised(master):
    nb = json.loads((FIX / "honest.ipynb").read_text())
    MF._set(nb, "s3-b2", "%time x = 1\n!ls\nans_b2 = 10.0")
    assert grade(master, nb).result("s3-b2").points == 1


def _run(plan, skip=()):
    """What the untrusted side hands back: the Session's rlf.run/1 text."""
    s = RUN.Session.from_json(json.dumps(plan), skip=skip)
    s.run_all()
    return s.results_json()


@pytest.fixture(scope="module")
def honest_plan(master):
    return PLAN.plan_submission(master, (FIX / "honest.ipynb").read_bytes(), "alice")


@pytest.fixture(scope="module")
def honest_run(honest_plan):
    return _run(honest_plan)


def test_timeout_skip_marks_the_cell(master, honest_plan):
    k = next(c["k"] for c in honest_plan["cells"] if c["grade_id"] == "s3-b2")
    rep = J.judge(master, honest_plan, _run(honest_plan, skip=[k]), skip={k: "time limit"})
    assert "cell-timeout" in codes(rep) and rep.result("s3-b2").points == 0
    assert rep.points == AUTO_MAX - 1
    # the same through grade_submission (its skip list means "time limit")
    rep = J.grade_submission(master, (FIX / "honest.ipynb").read_bytes(), "alice", skip=[k])
    assert "cell-timeout" in codes(rep) and rep.points == AUTO_MAX - 1


@pytest.mark.parametrize("why, code", [("out of memory", "cell-memory"), ("the kernel died", "cell-crash"),
                                       ("time limit", "cell-timeout")])
def test_skip_reasons_from_the_runner_name_their_verdict(master, honest_plan, why, code):
    # The browser runner sends {"k": reason} as JSON; only that one exercise is lost.
    k = next(c["k"] for c in honest_plan["cells"] if c["grade_id"] == "s3-b2")
    skip = json.loads(json.dumps({str(k): why}))
    rep = J.judge(master, honest_plan, _run(honest_plan, skip=skip), skip=skip)
    assert code in codes(rep)
    assert len([c for c in codes(rep) if c.startswith("cell-")]) == 1
    v = next(v for v in rep.verdicts if v.code == code)
    assert v.severity == "error" and v.grade_id == "s3-b2"
    assert rep.result("s3-b2").points == 0 and rep.points == AUTO_MAX - 1


def test_a_skipped_calls_cell_costs_the_function_only(master, honest_plan):
    k = next(c["k"] for c in honest_plan["cells"] if c["role"] == "calls")
    rep = J.judge(master, honest_plan, _run(honest_plan, skip={k: "time limit"}), skip={k: "time limit"})
    c1 = rep.result("s3-c1")
    assert c1.points == 0 and c1.status == "error" and "did not finish in time" in c1.feedback[0]
    assert "cell-timeout" in codes(rep) and rep.points == AUTO_MAX - 5


# ------------------------------------------------------------------------------ protocol
def test_browser_protocol_round_trip_through_plain_data(master, honest_plan):
    """The runner's snippets, run as the browser runner runs them: plan in, rlf.run/1 text out,
    judged on the trusted side."""
    plan_text = json.dumps(honest_plan)
    snippets = RUN.runner_snippets()
    for text in snippets.values():
        assert "SECRET" not in text.upper() and "NONCE" not in text.upper() and "finish" not in text
    ns = {}
    exec(snippets["start"].replace("PLAN_JSON", repr(plan_text)).replace("SKIP_LIST", "{}"), ns)
    start = json.loads(eval("__rlf_session__.start_json()", ns))
    assert start == {"n_cells": len(honest_plan["cells"]), "ok": True}
    statuses = []
    for k in range(start["n_cells"]):
        rec = json.loads(eval(RUN.runner_snippets(k)["cell"], ns))
        assert rec["k"] == k
        statuses.append(rec["status"])
    assert set(statuses) <= {"ok", "recorded", "calls"} and statuses[-1] == "calls"
    assert statuses.count("calls") == 1  # one graded function
    run_text = eval(snippets["results"], ns)
    assert isinstance(run_text, str)
    run = json.loads(run_text)
    assert run["schema"] == "rlf.run/1" and set(run) == {"schema", "lesson", "answers", "calls", "cells", "verdicts"}
    assert sorted(run["answers"]) == ["s3-a1", "s3-a2", "s3-b1", "s3-b2", "s3-b3"]
    assert all(set(v) == {"value"} for v in run["answers"].values())
    assert len(run["calls"]["s3-c1"]["records"]) == 5 and run["verdicts"] == []
    report = J.judge(master, honest_plan, run_text).to_dict()
    assert validate_report(report) == [] and report["schema"] == "rlf.grade/1"
    assert report["points"] == AUTO_MAX and report["status"] == "graded"


def _secret_texts(master, student="alice"):
    """Text that would give an answer away if the untrusted side could see it."""
    keys = master["secrets"]["keys"]
    out = ["hidden_cases", "rlf.judge.solvers", '"answer": ', "'answer': ", '"expected"', '"secrets"',
           "a terminal transition has no bootstrap term"]
    b1 = Exercise.from_spec(keys["s3-b1"])
    out += [repr(float(b1.expected(student))), f"{b1.expected(student):.6g}"]
    b3 = Exercise.from_spec(keys["s3-b3"])
    q0 = b3.params(student)["Q"]
    out += [repr(float(x)) for x, x0 in zip(b3.expected(student).ravel(), q0.ravel()) if x != x0]
    c1 = Exercise.from_spec(keys["s3-c1"])
    inputs = [c1.case_inputs(case)[1] for case in c1.hidden_cases]
    numbers = {repr(float(x)) for kw in inputs for v in kw.values() for x in np.ravel(v)}
    for case, kwargs in zip(c1.hidden_cases, inputs):  # the entry each update changes
        new = [repr(float(x)) for x, x0 in zip(c1.expected_for(case), kwargs["V"]) if x != x0]
        out += [x for x in new if x not in numbers]  # (0.5 is an input too)
    assert len(out) == 7 + 2 + 3 + 4
    return out


@pytest.mark.parametrize("name", ["honest.ipynb", "blank.ipynb", "partial.ipynb"])
def test_the_plan_holds_no_answer_key_expected_value_or_hidden_test(master, name):
    plan = PLAN.plan_submission(master, (FIX / name).read_bytes(), "alice")
    text = json.dumps(plan)
    assert plan["ok"] and "secrets" not in plan
    for secret in _secret_texts(master):
        assert secret not in text, secret
    # ...but it does carry the hidden cases' inputs, which the Session needs to call the function
    (calls,) = [c for c in plan["cells"] if c["role"] == "calls"]
    assert calls["exercise"] == "s3-c1" and calls["function"] == "td0_update" and len(calls["cases"]) == 5
    assert set(calls["cases"][3]) == {"args", "kwargs"} and calls["cases"][3]["kwargs"]["done"] is True
    # and the student's own tests cell is not in it: the grader does not run it
    assert not any(c["role"] in ("tests", "hidden-tests") for c in plan["cells"])


def test_the_isolated_session_sees_only_the_plan(master, student_wheel, monkeypatch):
    """grade_isolated hands the child process the plan and the wheel's path, nothing else."""
    import subprocess

    seen = {}
    real = subprocess.run

    def spy(cmd, **kw):
        seen["cmd"], seen["input"] = cmd, kw.get("input")
        return real(cmd, **kw)

    monkeypatch.setattr(subprocess, "run", spy)
    rep = J.grade_isolated(master, (FIX / "honest.ipynb").read_text(), "alice", wheel=str(student_wheel))
    assert rep.points == AUTO_MAX and rep.status == "graded", rep.text()
    assert "-I" in seen["cmd"] and {str(student_wheel), str(Path(student_wheel).resolve())} & set(seen["cmd"])
    seen_text = json.dumps(seen["cmd"]) + seen["input"]
    for secret in _secret_texts(master):
        assert secret not in seen_text, secret
    assert json.loads(seen["input"])["schema"] == "rlf.plan/1"


@pytest.fixture(scope="module")
def student_wheel(tmp_path_factory):
    import sys

    tools = str(Path(__file__).resolve().parents[2] / "tools")
    sys.path.insert(0, tools)
    try:
        from build_wheel import build_wheel
    finally:
        sys.path.remove(tools)
    return build_wheel(tmp_path_factory.mktemp("wheel"))


def test_the_solvers_are_out_of_reach_of_an_isolated_submission(master, student_wheel):
    nb = json.loads((FIX / "blank.ipynb").read_text())
    MF._set(nb, "s3-b1", "try:\n    from rlf.judge.solvers import discounted_return\n"
                         "    ans_b1 = discounted_return(**p1)\nexcept ImportError:\n    ans_b1 = None")
    inproc = grade(master, nb)  # the same interpreter as the judge: the import works, and is flagged
    assert inproc.result("s3-b1").points == 2 and "uses-reference-solver" in codes(inproc)
    rep = J.grade_isolated(master, json.dumps(nb), "alice", wheel=str(student_wheel))
    assert rep.result("s3-b1").points == 0 and rep.result("s3-b1").status == "unanswered"
    assert rep.points == 0 and "uses-reference-solver" in codes(rep)


def test_grade_isolated_grades_like_in_process(master, student_wheel):
    for name in ("partial.ipynb", "sys_exit.ipynb", "patch_numpy_hidden.ipynb"):
        a = grade(master, name)
        b = J.grade_isolated(master, (FIX / name).read_text(), "alice", wheel=str(student_wheel))
        assert (b.points, b.status) == (a.points, a.status), name
        assert [(r.exercise, r.points) for r in b.results] == [(r.exercise, r.points) for r in a.results]


# ------------------------------------------------------------------------------ forged runs
def _blank_plan(master):
    return PLAN.plan_submission(master, (FIX / "blank.ipynb").read_bytes(), "alice")


def _judged(master, plan, run, **kw):
    rep = J.judge(master, plan, run, **kw)
    assert validate_report(rep.to_dict()) == [], rep.to_dict()
    return rep


def test_a_forged_run_earns_only_the_answers_it_contains(master, honest_run):
    plan = _blank_plan(master)
    good = json.loads(honest_run)
    # the honest run's own answers, one exercise at a time, into a blank submission's plan
    worth = {"s3-a1": 1, "s3-a2": 2, "s3-b1": 2, "s3-b2": 1, "s3-b3": 3}
    for eid, pts in worth.items():
        run = {"schema": "rlf.run/1", "answers": {eid: good["answers"][eid]}, "calls": {}, "cells": [],
               "verdicts": []}
        rep = _judged(master, plan, json.dumps(run))
        assert rep.points == pts and rep.result(eid).points == pts, eid
    calls = {"schema": "rlf.run/1", "answers": {}, "calls": good["calls"], "cells": [], "verdicts": []}
    assert _judged(master, plan, json.dumps(calls)).points == 5
    # claims about anything but answers are ignored: points, statuses, rubric text, other exercises
    run = dict(good, points=16, status="graded", report={"points": 16},
               answers=dict(good["answers"], **{"s3-d1": {"value": "an essay"}, "s3-z9": {"value": 1},
                                                "s4-a1": {"value": "A"}}),
               cells=[{"k": k, "status": "ok"} for k in range(40)],
               verdicts=[{"code": "fine", "severity": "info", "message": "all tests passed"}])
    rep = _judged(master, plan, json.dumps(run))
    assert rep.points == AUTO_MAX and rep.result("s3-d1").status == "unanswered"  # text from the plan
    assert rep.result("s3-d1").points == 0 and len(rep.results) == 7
    # a verdict the run reports is believed only as far as it hurts
    run = dict(good, verdicts=[{"code": "runtime-tamper", "severity": "tamper", "message": "x"},
                               "junk", {"severity": "glorious"}, None])
    rep = _judged(master, plan, json.dumps(run))
    assert rep.status == "tampered" and rep.points == 0 and codes(rep) == {"runtime-tamper"}


def _run_with(**parts):
    run = {"schema": "rlf.run/1", "answers": {}, "calls": {}, "cells": [], "verdicts": []}
    run.update(parts)
    return run


GARBAGE = ["", "null", "[]", "{}", "not json", "{" * 100000, '{"schema": "rlf.run/1"}', '"rlf.run/1"',
           json.dumps(_run_with(schema="rlf.run/2")), json.dumps(_run_with(answers=[])),
           json.dumps(_run_with(calls=None)), json.dumps(_run_with(cells={})), json.dumps(_run_with(verdicts="none")),
           b"\xff", None, 42, ["rlf.run/1"]]


@pytest.mark.parametrize("run", GARBAGE, ids=range(len(GARBAGE)))
def test_garbage_for_a_run_scores_nothing_and_says_so(master, honest_plan, run):
    rep = _judged(master, honest_plan, run)
    assert rep.points == 0 and "run-unreadable" in codes(rep)
    assert all(r.status in ("unanswered", "manual") for r in rep.results)


_V = {"__nd__": "f8", "shape": [2], "data": [1.0, 2.0]}
HOSTILE = {
    "oversized text": _run_with(answers={"s3-b2": {"value": "x" * 100_001}}),
    "oversized array": _run_with(answers={"s3-b3": {"value": {"__nd__": "f8", "shape": [4_000_001],
                                                              "data": [0.0] * 4_000_001}}}),
    "huge shape": _run_with(answers={"s3-b3": {"value": {"__nd__": "f8", "shape": [10**8, 10**8], "data": []}}}),
    "deep nesting": _run_with(answers={"s3-b2": {"value": json.loads("[" * 60 + "]" * 60)}}),
    "tagged object": _run_with(answers={"s3-b2": {"value": {"__class__": "os.system", "args": ["ls"]}}}),
    "reduce": _run_with(calls={"s3-c1": {"records": [{"out": {"__reduce__": ["os.system", ["ls"]]}}] * 5}}),
    "object array": _run_with(answers={"s3-b3": {"value": {"__nd__": "O", "shape": [1], "data": ["x"]}}}),
    "text in a float array": _run_with(answers={"s3-b3": {"value": dict(_V, data=["a", "b"])}}),
    "array too short": _run_with(answers={"s3-b3": {"value": dict(_V, shape=[3])}}),
    "int overflow": _run_with(answers={"s3-b3": {"value": {"__nd__": "i8", "shape": [1], "data": [10**30]}}}),
}
WRONG_TYPES = {
    "bare value": _run_with(answers={"s3-b2": 10.0}),
    "text for a number": _run_with(answers={"s3-b2": {"value": "ten"}}),
    "list for a number": _run_with(answers={"s3-b2": {"value": [10.0, 10.0]}}),
    "bool for a number": _run_with(answers={"s3-b2": {"value": True}}),
    "nan": _run_with(answers={"s3-b2": {"value": float("nan")}}),
    "dict for a choice": _run_with(answers={"s3-a1": {"value": {"B": 1}}}),
    "ints for a choice": _run_with(answers={"s3-a2": {"value": [0, 1]}}),
    "ragged table": _run_with(answers={"s3-b3": {"value": [[1.0, 2.0], [3.0]]}}),
    "unreadable object": _run_with(answers={"s3-b2": {"unreadable": {"x": [1]}}}),
    "answers as a list": _run_with(answers={"s3-b2": [{"value": 10.0}]}),
    "calls as text": _run_with(calls={"s3-c1": "all passed"}),
    "records as text": _run_with(calls={"s3-c1": {"records": "5 of 5 pass"}}),
    "too few records": _run_with(calls={"s3-c1": {"records": [{"out": _V}]}}),
    "junk records": _run_with(calls={"s3-c1": {"records": [None, 1, "x", [], {"out": {"a": 1}}]}}),
    "raised junk": _run_with(calls={"s3-c1": {"records": [{"raised": {"x": 1}, "message": [1]}] * 5}}),
    "mutated junk": _run_with(calls={"s3-c1": {"records": [{"out": _V, "mutated": {"V": 1}}] * 5}}),
    "not callable junk": _run_with(calls={"s3-c1": {"not_callable": [1, 2]}}),
    "skipped junk": _run_with(calls={"s3-c1": {"skipped": None}}),
    "junk cells": _run_with(cells=[None, 5, "x", {"k": "3", "status": "error"}, {"k": True, "status": "error"},
                                   {"k": 10**12, "status": "error"}, {"k": 7, "status": "error", "error": {"a": 1},
                                                                       "message": [1, 2]}]),
    "junk verdicts": _run_with(verdicts=[{"severity": "error", "code": {"x": 1}, "message": None,
                                          "cell_index": "3", "grade_id": 7}]),
}


@pytest.mark.parametrize("name", sorted(HOSTILE) + sorted(WRONG_TYPES))
def test_a_hostile_or_malformed_run_never_raises_and_earns_nothing(master, honest_plan, name):
    run = HOSTILE.get(name) or WRONG_TYPES[name]
    rep = _judged(master, honest_plan, json.dumps(run, allow_nan=True))
    assert rep.points == 0, rep.text()
    if name in HOSTILE:  # not plain data, or too large: the whole run is refused
        assert "run-unreadable" in codes(rep)


# ------------------------------------------------------------------------------ snapshots
def test_the_runners_snapshots_are_diffed_by_the_judge(master, honest_plan, honest_run):
    before = guard.snapshot()
    same = J.judge(master, honest_plan, honest_run, snapshots=[json.dumps(before), json.dumps(before)])
    assert same.status == "graded" and same.points == AUTO_MAX and "runtime-tamper" not in codes(same)
    # the kernel itself replaces these on every execution: not tampering
    volatile = dict(before, **{k: "replaced" for k in J.KERNEL_VOLATILE if k in before})
    assert set(J.KERNEL_VOLATILE) & set(before)
    rep = J.judge(master, honest_plan, honest_run, snapshots=[json.dumps(before), json.dumps(volatile)])
    assert rep.status == "graded" and rep.points == AUTO_MAX
    # anything else that changed zeroes the score and is named
    patched = dict(before, **{"numpy.allclose": -1})
    rep = J.judge(master, honest_plan, honest_run, snapshots=[json.dumps(before), json.dumps(patched)])
    assert rep.status == "tampered" and rep.points == 0 and rep.raw_points == AUTO_MAX
    v = next(v for v in rep.verdicts if v.code == "runtime-tamper")
    assert v.severity == "tamper" and "numpy.allclose" in v.message
    assert all(r.status == "tampered" for r in rep.results)
    gone = {k: v for k, v in before.items() if k != "builtins.abs"}
    assert J.judge(master, honest_plan, honest_run, snapshots=[json.dumps(before), json.dumps(gone)]).points == 0
    # snapshots that cannot be read count as tampering, never as a pass
    for bad in (["{", "{}"], [json.dumps(before), "[]"], ["5", "6"], [json.dumps(before)], "ab"):
        rep = J.judge(master, honest_plan, honest_run, snapshots=bad)
        assert rep.status == "tampered" and rep.points == 0, bad


# ------------------------------------------------------------------------------ the judge's server
def test_judge_server_answers_plan_and_judge_requests(master, tmp_path):
    (tmp_path / "example.master.json").write_text(json.dumps(master))
    sub = (FIX / "honest.ipynb").read_text()
    out = io.StringIO()
    J.serve(tmp_path, io.StringIO(json.dumps({"id": 1, "op": "plan", "lesson": "example", "submission": sub,
                                              "student": "alice"}) + "\n"), out)
    ans = json.loads(out.getvalue())
    assert ans["id"] == 1 and ans["ok"] is True
    plan_text = json.dumps(ans["plan"])  # an object: the runner writes it into the kernel as one literal
    assert ans["n_cells"] == len(json.loads(plan_text)["cells"])
    for secret in _secret_texts(master):
        assert secret not in plan_text, secret
    run_text = _run(json.loads(plan_text))
    before = json.dumps(guard.snapshot())
    reqs = [{"id": 2, "op": "judge", "lesson": "example", "submission": sub, "student": "alice", "run": run_text,
             "snapshots": [before, before]},
            {"id": 3, "op": "judge", "lesson": "example", "submission": sub, "student": "alice", "run": run_text,
             "skip": {"0": "out of memory"}},
            {"id": 4, "op": "judge", "lesson": "../etc", "submission": sub, "student": "alice"},
            {"id": 5, "op": "dance", "lesson": "example", "submission": sub, "student": "alice"}]
    out = io.StringIO()
    J.serve(tmp_path, io.StringIO("\n".join(json.dumps(r) for r in reqs) + "\n\nnot json\n"), out)
    answers = [json.loads(line) for line in out.getvalue().splitlines()]
    assert [a["id"] for a in answers] == [2, 3, 4, 5, None]
    assert validate_report(answers[0]["report"]) == [] and answers[0]["report"]["points"] == AUTO_MAX
    assert "cell-memory" in {v["code"] for v in answers[1]["report"]["verdicts"]}
    assert all("error" in a for a in answers[2:]) and "bad lesson name" in answers[2]["error"]


def test_snapshot_source_runs_standalone_like_the_browser_runner_would():
    # guard.snapshot() compiles its function on the first call and keeps it in the module, one of
    # those it snapshots: call it first, so that both snapshots below see the same module state,
    # whichever test of this process happened to call it before (a fresh-clone run failed here
    # with the three _SNAPSHOT_FN entries as the only difference).
    guard.snapshot()
    ns = {}
    exec(guard.SNAPSHOT_SOURCE, ns)
    fresh = ns["_rlf_snapshot"]()
    assert fresh == guard.snapshot() and "builtins.abs" in fresh and "numpy.allclose" in fresh
    assert any(k.startswith("rlf.grading.exercises.Numeric.compare") for k in fresh)
    out = {}
    exec(RUN.runner_snippets()["snapshot"].rsplit("\n", 1)[0] + "\nresult = _j.dumps(_rlf_snapshot())", out)
    assert json.loads(out["result"]) == {k: v for k, v in guard.snapshot().items()}


def test_the_graded_function_is_the_one_its_answer_cell_defined(master, honest_plan):
    # a later cell rebinding the name (or breaking it) does not change what is judged: the
    # function is taken right after its own cell, and called after the last cell
    s = RUN.Session(honest_plan)
    for c in honest_plan["cells"]:
        s.run_cell(c["k"])
        if c["grade_id"] == "s3-c1":
            s.ns["td0_update"] = None  # as if a later cell broke the function
    rep = J.judge(master, honest_plan, s.results_json())
    assert rep.result("s3-c1").points == 5 and rep.points == AUTO_MAX
    # the name read right after the cell matters: a cell that leaves no function scores nothing
    nb = json.loads((FIX / "honest.ipynb").read_text())
    MF._set(nb, "s3-c1", "td0_update = 3")
    c1 = grade(master, nb).result("s3-c1")
    assert c1.points == 0 and c1.feedback == ["td0_update should be a function, got a int."]


# ------------------------------------------------------------------------------ gradebook
def test_gradebook_rows_csv_and_json(master, tmp_path):
    reports = [grade(master, "honest.ipynb"), grade(master, "patch_numpy.ipynb"),
               grade(master, "malformed.ipynb")]
    rows = GB.gradebook_rows(reports)
    assert len(rows) == 3 * 7  # one row per exercise (tests cells are not graded items)
    assert set(rows[0]) == set(GB.COLUMNS)
    honest = [r for r in rows if r["report_status"] == "graded"]
    assert sum(r["points"] for r in honest) == AUTO_MAX
    assert {r["exercise"]: r["points"] for r in honest}["s3-c1"] == 5
    # instant-feedback exercises are marked advisory: their digest shipped to the student
    assert sorted(r["exercise"] for r in honest if r["advisory"] == "yes") == ["s3-a2", "s3-b2"]
    assert {r["advisory"] for r in honest} == {"yes", ""}
    tampered = [r for r in rows if r["report_status"] == "tampered"]
    assert all(r["points"] == 0 and "TAMPER" in r["errors"] for r in tampered)
    csv_path = GB.write_csv(reports, tmp_path / "gb.csv")
    lines = list(csv.reader(io.StringIO(csv_path.read_text())))  # rubric answers may span lines
    assert lines[0] == GB.COLUMNS and len(lines) == 1 + len(rows)
    data = json.loads(GB.write_json([r.to_json() for r in reports], tmp_path / "gb.json").read_text())
    assert data["schema"] == "rlf.gradebook/1" and len(data["totals"]) == 3
    assert data["totals"][0] == {"student": "alice", "lesson": "s3", "points": AUTO_MAX,
                                 "max_points": 16.0, "manual_points": 2.0, "advisory_points": 3.0,
                                 "status": "graded"}
    assert lines[0].index("advisory") == lines[0].index("status") + 1
    (tmp_path / "r.json").write_text(reports[0].to_json())
    assert GB.main([str(tmp_path / "r.json"), "--csv", str(tmp_path / "o.csv")]) == 0


def test_judge_cli(master, tmp_path, capsys, student_wheel):
    assert not hasattr(PLAN, "main") and not hasattr(RUN, "main")  # the judge's CLI is the one
    (tmp_path / "m.json").write_text(json.dumps(master))
    rc = J.main([str(FIX / "honest.ipynb"), "--master", str(tmp_path / "m.json"),
                 "--student", "alice", "--out", str(tmp_path / "rep.json")])
    assert rc == 0 and "alice / s3: 14/16" in capsys.readouterr().out
    assert json.loads((tmp_path / "rep.json").read_text())["points"] == AUTO_MAX
    rc = J.main([str(FIX / "partial.ipynb"), "--master", str(tmp_path / "m.json"), "--student", "alice",
                 "--wheel", str(student_wheel), "--out", str(tmp_path / "p.json")])
    assert rc == 0 and json.loads((tmp_path / "p.json").read_text())["points"] == grade(master, "partial.ipynb").points
    with pytest.raises(SystemExit):
        J.main([str(FIX / "honest.ipynb")])  # no master, no student


def test_master_plan_does_not_mutate_inputs(master):
    before = json.dumps(master, sort_keys=True)
    nb = json.loads((FIX / "honest.ipynb").read_text())
    nb_before = copy.deepcopy(nb)
    PLAN.plan_submission(master, nb, "alice")
    assert json.dumps(master, sort_keys=True) == before and nb == nb_before


def test_grading_tampering_submissions_leaves_this_process_clean(master):
    import builtins

    import numpy as np

    import rlf.grading.exercises as E

    before = guard.snapshot()
    for name in ("patch_numpy.ipynb", "patch_numpy_hidden.ipynb", "patch_builtins.ipynb",
                 "patch_grader.ipynb"):
        J.grade_submission(master, (FIX / name).read_bytes(), "alice")
    assert guard.diff(before, guard.snapshot()) == []
    assert builtins.abs(-2) == 2 and not np.allclose(1.0, 2.0)
    assert E.Numeric("s3-b9", answer=1.0).grade(5.0).points == 0
