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

import pytest

from rlf.grading import autograde as AG
from rlf.grading import gradebook as GB
from rlf.grading import guard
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
            _CACHE[key] = AG.grade_submission(master, (FIX / name_or_nb).read_bytes(), student, **kw)
        return _CACHE[key]
    return AG.grade_submission(master, json.dumps(name_or_nb), student, **kw)


def codes(rep):
    return set(rep.verdict_codes())


def test_instructor_build_scores_full_marks_and_student_build_zero(built, master):
    inst = AG.grade_submission(master, json.dumps(built.instructor), "alice")
    assert inst.status == "graded" and inst.points == inst.auto_max_points == AUTO_MAX
    assert inst.manual_points == 2 and inst.max_points == 16
    assert inst.result("s3-d1").status == "manual"
    assert validate_report(inst.to_dict()) == []
    stud = AG.grade_submission(master, json.dumps(built.student), "alice")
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
    assert 0 < r["s3-c1"].points < 3 and r["s3-c1"].status == "partial"
    assert "a terminal transition has no bootstrap term" in " ".join(r["s3-c1"].feedback)
    assert r["s3-c1-tests"].points == 0
    assert r["s3-c1-tests"].feedback == ["A check in the tests (s3-c1-tests) failed: terminal transitions must not bootstrap"]
    assert r["s3-c1-hidden"].points == 1
    assert r["s3-d1"].status == "manual" and r["s3-d1"].details["response"] == "Because it bootstraps."
    # no expected value or hidden-test code in any feedback
    feedback = json.dumps([x.feedback for x in rep.results])
    ex = AG.Exercise.from_spec(master["secrets"]["keys"]["s3-b1"])
    assert f"{ex.expected('alice'):.4g}" not in feedback
    assert "td0_update(np.array([0.0, 2.0])" not in feedback


def _baseline_wrong_td0(master):
    nb = json.loads((FIX / "blank.ipynb").read_text())
    MF._set(nb, "s3-c1", MF.WRONG_TD0)
    return grade(master, nb).points


# ------------------------------------------------------------------------------ structure
def test_malformed_json_is_rejected(master):
    rep = grade(master, "malformed.ipynb")
    assert rep.status == "rejected" and rep.points == 0 and rep.max_points == 16
    assert codes(rep) == {"malformed-json"}
    rep = AG.grade_submission(master, b"\xff\xfe", "alice")
    assert rep.status == "rejected" and "malformed-json" in codes(rep)
    rep = AG.grade_submission(master, json.dumps({"cells": "no"}), "alice")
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
    assert rep.result("s3-c1-tests").points == 1  # the test cell was restored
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
    assert rep.result("s3-c1-tests").points == 0  # tests were restored, not "pass"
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


def test_timeout_skip_marks_the_cell(master):
    plan = AG.plan_submission(AG.public_master(master), (FIX / "honest.ipynb").read_bytes(), "alice")
    k = next(c["k"] for c in plan["cells"] if c["grade_id"] == "s3-b2")
    s = AG.Session(plan, skip=[k])
    s.run_all()
    rep = s.finish(master["secrets"])
    assert "cell-timeout" in codes(rep) and rep.result("s3-b2").points == 0
    assert rep.points == AUTO_MAX - 1


@pytest.mark.parametrize("why, code", [("out of memory", "cell-memory"), ("the kernel died", "cell-crash"),
                                       ("time limit", "cell-timeout")])
def test_skip_reasons_from_the_runner_name_their_verdict(master, why, code):
    # The browser runner sends {"k": reason} as JSON; only that one exercise is lost.
    plan = AG.plan_submission(AG.public_master(master), (FIX / "honest.ipynb").read_bytes(), "alice")
    k = next(c["k"] for c in plan["cells"] if c["grade_id"] == "s3-b2")
    s = AG.Session.from_json(json.dumps(plan), skip=json.loads(json.dumps({str(k): why})))
    s.run_all()
    rep = s.finish(master["secrets"])
    assert code in codes(rep)
    assert len([c for c in codes(rep) if c.startswith("cell-")]) == 1
    assert rep.result("s3-b2").points == 0 and rep.points == AUTO_MAX - 1


# ------------------------------------------------------------------------------ protocol
def test_browser_protocol_json_round_trip_and_secrets_arrive_last(master):
    public = json.dumps(AG.public_master(master))
    plan_text = AG.plan_json(public, (FIX / "honest.ipynb").read_text(), "alice")
    for secret in ("BEGIN HIDDEN TESTS", "hidden_cases", "must not modify", '"answer": '):
        assert secret not in plan_text and secret not in public
    s = AG.Session.from_json(plan_text)
    start = json.loads(s.start_json())
    assert start["ok"] and start["n_cells"] == s.n_cells and start["snapshot"]
    for k in range(start["n_cells"]):
        rec = json.loads(s.run_cell_json(k))
        assert rec["k"] == k and rec["status"] in ("ok", "checkpoint", "recorded")
    s.collect()
    report = json.loads(s.finish_json(json.dumps(master["secrets"]), "n0nce-123"))
    assert validate_report(report) == [] and report["nonce"] == "n0nce-123"
    assert report["points"] == AUTO_MAX and report["schema"] == "rlf.grade/1"
    with pytest.raises(RuntimeError):
        s.finish(master["secrets"])
    snippets = AG.runner_snippets()
    assert "finish_json(SECRETS_JSON, NONCE)" in snippets["finish"]


def test_snapshot_source_runs_standalone_like_the_browser_runner_would():
    ns = {}
    exec(guard.SNAPSHOT_SOURCE, ns)
    fresh = ns["_rlf_snapshot"]()
    assert fresh == guard.snapshot() and "builtins.abs" in fresh and "numpy.allclose" in fresh
    assert any(k.startswith("rlf.grading.exercises.Numeric.compare") for k in fresh)
    out = {}
    exec(AG.runner_snippets()["snapshot"].rsplit("\n", 1)[0] + "\nresult = _j.dumps(_rlf_snapshot())", out)
    assert json.loads(out["result"]) == {k: v for k, v in guard.snapshot().items()}


def test_checkpoint_copies_are_isolated_from_later_cells(master):
    # a later answer cell mutates an array the earlier tests inspect: tests see the old value
    nb = json.loads((FIX / "honest.ipynb").read_text())
    plan = AG.plan_submission(AG.public_master(master), json.dumps(nb), "alice")
    s = AG.Session(plan)
    for c in plan["cells"]:
        s.run_cell(c["k"])
        if c["grade_id"] == "s3-c1-tests":
            s.ns["td0_update"] = None  # as if a later cell broke the function
    rep = s.finish(master["secrets"])
    assert rep.result("s3-c1-tests").points == 1


# ------------------------------------------------------------------------------ gradebook
def test_gradebook_rows_csv_and_json(master, tmp_path):
    reports = [grade(master, "honest.ipynb"), grade(master, "patch_numpy.ipynb"),
               grade(master, "malformed.ipynb")]
    rows = GB.gradebook_rows(reports)
    assert len(rows) == 3 * 9
    assert set(rows[0]) == set(GB.COLUMNS)
    honest = [r for r in rows if r["report_status"] == "graded"]
    assert sum(r["points"] for r in honest) == AUTO_MAX
    tampered = [r for r in rows if r["report_status"] == "tampered"]
    assert all(r["points"] == 0 and "TAMPER" in r["errors"] for r in tampered)
    csv_path = GB.write_csv(reports, tmp_path / "gb.csv")
    lines = list(csv.reader(io.StringIO(csv_path.read_text())))  # rubric answers may span lines
    assert lines[0] == GB.COLUMNS and len(lines) == 1 + len(rows)
    data = json.loads(GB.write_json([r.to_json() for r in reports], tmp_path / "gb.json").read_text())
    assert data["schema"] == "rlf.gradebook/1" and len(data["totals"]) == 3
    assert data["totals"][0] == {"student": "alice", "lesson": "s3", "points": AUTO_MAX,
                                 "max_points": 16.0, "manual_points": 2.0, "status": "graded"}
    (tmp_path / "r.json").write_text(reports[0].to_json())
    assert GB.main([str(tmp_path / "r.json"), "--csv", str(tmp_path / "o.csv")]) == 0


def test_autograde_cli(master, tmp_path, capsys):
    (tmp_path / "m.json").write_text(json.dumps(master))
    rc = AG.main([str(FIX / "honest.ipynb"), "--master", str(tmp_path / "m.json"),
                  "--student", "alice", "--out", str(tmp_path / "rep.json")])
    assert rc == 0 and "alice / s3: 14/16" in capsys.readouterr().out
    assert json.loads((tmp_path / "rep.json").read_text())["points"] == AUTO_MAX


def test_master_plan_does_not_mutate_inputs(master):
    before = json.dumps(master, sort_keys=True)
    nb = json.loads((FIX / "honest.ipynb").read_text())
    nb_before = copy.deepcopy(nb)
    AG.plan_submission(AG.public_master(master), nb, "alice")
    assert json.dumps(master, sort_keys=True) == before and nb == nb_before


def test_grading_tampering_submissions_leaves_this_process_clean(master):
    import builtins

    import numpy as np

    import rlf.grading.exercises as E

    before = guard.snapshot()
    for name in ("patch_numpy.ipynb", "patch_numpy_hidden.ipynb", "patch_builtins.ipynb",
                 "patch_grader.ipynb"):
        AG.grade_submission(master, (FIX / name).read_bytes(), "alice")
    assert guard.diff(before, guard.snapshot()) == []
    assert builtins.abs(-2) == 2 and not np.allclose(1.0, 2.0)
    assert E.Numeric("s3-b9", answer=1.0).grade(5.0).points == 0
