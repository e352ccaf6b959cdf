"""Metadata validation and the assign pipeline (instructor build, student build, master)."""

import copy
import importlib.util
import json
from pathlib import Path

import jupytext
import pytest

from rlf.grading import assign as A
from rlf.grading.metadata import MetadataError, find_secrets, validate_notebook

FIX = Path(__file__).resolve().parents[1] / "fixtures" / "grading"


def _load_fixtures_module():
    spec = importlib.util.spec_from_file_location("rlf_grading_make_fixtures", FIX / "make_fixtures.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


MF = _load_fixtures_module()


@pytest.fixture(scope="module")
def source():
    text = (FIX / "example_lesson.md").read_text(encoding="utf-8")
    return json.loads(jupytext.writes(jupytext.reads(text, fmt="md:myst"), fmt="ipynb"))


@pytest.fixture(scope="module")
def built(source):
    return A.assign_all(source, name="example_lesson.md")


def _cell(nb, gid):
    return next(c for c in nb["cells"] if (c["metadata"].get("nbgrader") or {}).get("grade_id") == gid)


# ------------------------------------------------------------------------------ validation
def test_example_lesson_is_valid(source):
    assert validate_notebook(source, "example_lesson.md", resolve_refs=True) == []


def _broken(source, gid, **changes):
    nb = copy.deepcopy(source)
    c = _cell(nb, gid)
    for path, value in changes.items():
        block, key = path.split("__")
        if value is None:
            c["metadata"][block].pop(key, None)
        else:
            c["metadata"][block][key] = value
    return nb


@pytest.mark.parametrize("gid,changes,message", [
    ("s3-b1", {"nbgrader__points": -1}, "cell 14 (s3-b1): nbgrader.points must be a non-negative number"),
    ("s3-b1", {"nbgrader__grade_id": "s3-B1"}, "cell 14 (s3-B1): grade_id 's3-B1' does not match"),
    ("s3-b1", {"nbgrader__grade_id": "s4-b1"}, "does not belong to lesson 's3'"),
    ("s3-b1", {"nbgrader__grade_id": "s3-b2"}, "cell 16 (s3-b2): duplicate grade_id (also cell 14)"),
    ("s3-b1", {"nbgrader__schema_version": 2}, "nbgrader.schema_version must be 3"),
    ("s3-b1", {"nbgrader__locked": True}, "cannot be both solution and locked"),
    ("s3-b1", {"rlf__kind": "essay"}, "rlf.kind must be one of"),
    ("s3-b1", {"rlf__rtoll": 0.1}, "unknown key rlf.rtoll for kind numeric"),
    ("s3-b1", {"rlf__solver": None}, "needs both generator and solver"),
    ("s3-b1", {"rlf__solver": "rlf.grading.generators:nope"}, "cannot be imported"),
    ("s3-b2", {"rlf__answer": None}, "numeric exercise needs 'answer' or 'generator' + 'solver'"),
    ("s3-b2", {"rlf__comparison": "fuzzy"}, "invalid numeric spec"),
    ("s3-a1", {"rlf__answer": None}, "mcq exercise needs 'answer'"),
    ("s3-a1", {"rlf__answer": [0, 1]}, "exactly one correct option"),
    ("s3-c1", {"rlf__hidden_cases": None}, "needs 'hidden_cases'"),
    ("s3-c1-tests", {"nbgrader__grade": False}, "kind tests needs nbgrader.grade: true"),
    ("s3-c1-tests", {"nbgrader__cell_type": "markdown"}, "nbgrader.cell_type is 'markdown' but the cell is a code"),
])
def test_validation_errors_name_notebook_cell_and_grade_id(source, gid, changes, message):
    nb = _broken(source, gid, **changes)
    problems = [str(p) for p in validate_notebook(nb, "example_lesson.md", resolve_refs=True)]
    assert any(message in p for p in problems), problems
    assert all(p.startswith("example_lesson.md") for p in problems)
    with pytest.raises(MetadataError) as e:
        A.assign_notebook(nb, "student", name="example_lesson.md")
    assert message in str(e.value)


def test_notebook_level_metadata_is_required(source):
    nb = copy.deepcopy(source)
    del nb["metadata"]["rlf"]
    assert "metadata.rlf is missing" in str(validate_notebook(nb, "x.ipynb")[0])
    assert "nbformat must be 4" in str(validate_notebook({"nbformat": 3, "cells": []})[0])


def test_unbalanced_markers_are_rejected(source):
    nb = copy.deepcopy(source)
    c = _cell(nb, "s3-b2")
    c["source"] = "".join(c["source"]).replace("# END SOLUTION", "")
    with pytest.raises(A.AssignError, match=r"cell 16 \(s3-b2\), line 1: BEGIN without END"):
        A.assign_notebook(nb, "student", name="x.md")
    nb = copy.deepcopy(source)
    _cell(nb, "s3-setup")["source"] = "# BEGIN SOLUTION\nx = 1\n# END SOLUTION"
    with pytest.raises(A.AssignError, match="not a solution cell"):
        A.assign_notebook(nb, "student", name="x.md")


# ------------------------------------------------------------------------------ pipeline
def test_pipeline_is_pure_and_deterministic(source):
    before = json.dumps(source, sort_keys=True)
    a = A.assign_all(source, name="example_lesson.md")
    b = A.assign_all(copy.deepcopy(source), name="example_lesson.md")
    assert json.dumps(source, sort_keys=True) == before
    assert a.student == b.student and a.master == b.master and a.instructor == b.instructor
    assert [name for name, _, _ in A.PIPELINE][0] == "validate_metadata"
    assert [name for name, _, _ in A.PIPELINE][-1] == "stamp"


def test_plaintext_key_leak_check_fails_on_a_leak(built, source):
    """The instructor build's key cell (plaintext answers), put into a student notebook, is found;
    so is a hashed key with an answer field slipped in. The build's own student key passes."""
    from rlf.grading.metadata import cell_info, key_leaks

    def key_cell(nb):
        return next(c for c in nb["cells"] if cell_info(c)["kind"] == "key")

    student_src = "".join(key_cell(built.student)["source"])
    plain_src = "".join(key_cell(built.instructor)["source"])
    assert key_leaks(student_src) == []
    assert '"mode": "plain"' not in plain_src  # why the old text search never fired
    assert "plaintext key (mode 'plain')" in key_leaks(plain_src)
    assert any(leak.startswith("plaintext answer for") for leak in key_leaks(plain_src))
    leaked = copy.deepcopy(built.student)
    key_cell(leaked)["source"] = plain_src
    assert any("plaintext key" in leak for leak in find_secrets(leaked))
    # a hashed key with one plaintext answer added by hand, in double quotes this time
    sneaky = student_src.replace("'exercises': {", "'exercises': {\"s3-x\": {\"answer\": 3.0}, ", 1)
    assert sneaky != student_src
    assert key_leaks(sneaky) == ["plaintext answer for s3-x"]
    # a key that cannot be read as a literal cannot be vouched for
    assert key_leaks("_rlf_install_key(make_key())") != []
    # the build itself stops when its student key is plaintext (a pipeline bug)
    A.assign_notebook(copy.deepcopy(source), "student", name="example_lesson.md")
    orig = A.key_source
    try:
        A.key_source = lambda key: orig({**key, "mode": "plain"})
        with pytest.raises(AssertionError, match="secrets left in the student build.*plaintext key"):
            A.assign_notebook(copy.deepcopy(source), "student", name="example_lesson.md")
    finally:
        A.key_source = orig


def test_student_build_strips_solutions_hidden_tests_and_keys(built):
    st = built.student
    assert find_secrets(st) == []
    text = json.dumps(st)
    for secret in ("BEGIN SOLUTION", "HIDDEN TESTS", "terminal transitions must not bootstrap",
                   "hidden_cases", '"answer"', "It bootstraps", "demo-student"):
        assert secret not in text, secret
    assert "s3-c1-hidden" not in [c["id"] for c in st["cells"]]
    assert "".join(_cell(st, "s3-b2")["source"]) == 'ans_b2 = ...  # YOUR ANSWER HERE\ncheck("s3-b2", ans_b2)'
    c1 = _cell(st, "s3-c1")["source"]
    assert "    # YOUR CODE HERE\n    raise NotImplementedError()" in c1
    assert c1.startswith("def td0_update(V, s, r, s_next, alpha, gamma, done=False):")
    assert _cell(st, "s3-d1")["source"].endswith("YOUR ANSWER HERE")
    assert _cell(st, "s3-id")["source"].startswith('set_student("")')
    tests = _cell(st, "s3-c1-tests")["source"]
    assert "assert out.shape == (3,)" in tests and "done=True" not in tests
    assert "hashed" in "".join(_cell(st, "s3-key")["source"]) or "salt" in _cell(st, "s3-key")["source"]
    assert validate_notebook(st, "student.ipynb", source=False) == []


def test_locking_outputs_checksums_and_stamp(built):
    st = built.student
    for gid in ("s3-setup", "s3-key", "s3-c1-tests", "s3-b1-params"):
        md = _cell(st, gid)["metadata"]
        assert md["editable"] is False and md["deletable"] is False
        assert len(md["nbgrader"]["checksum"]) == 64
    for gid in ("s3-b1", "s3-c1", "s3-id"):
        md = _cell(st, gid)["metadata"]
        assert "editable" not in md and md["deletable"] is False
    demo = next(c for c in st["cells"] if c["id"] == "s3-c025")
    assert "editable" not in demo["metadata"]  # ungraded playground stays editable
    assert all(c.get("outputs") == [] and c.get("execution_count") is None
               for c in st["cells"] if c["cell_type"] == "code")
    rlf = st["metadata"]["rlf"]
    assert rlf["lesson"] == "s3" and rlf["mode"] == "student" and len(rlf["release"]) == 16
    assert built.instructor["metadata"]["rlf"]["release"] == rlf["release"]
    assert all(c["metadata"]["nbgrader"]["schema_version"] == 3
               for c in st["cells"] if "nbgrader" in c["metadata"])


def test_instructor_build_keeps_everything(built):
    inst = built.instructor
    text = json.dumps(inst)
    assert "BEGIN SOLUTION" in text and "BEGIN HIDDEN TESTS" in text
    assert "s3-c1-hidden" in [c["id"] for c in inst["cells"]]
    assert "'mode': 'plain'" in _cell(inst, "s3-key")["source"]
    assert _cell(inst, "s3-b2")["metadata"]["rlf"]["answer"] == 10.0


def test_master_file_holds_structure_and_secrets(built):
    m = built.master
    assert m["schema"] == "rlf.master/1" and m["lesson"] == "s3"
    assert m["release"] == built.student["metadata"]["rlf"]["release"]
    assert m["total_points"] == 16
    roles = {c["grade_id"]: c["role"] for c in m["cells"] if c["grade_id"]}
    assert roles["s3-c1-hidden"] == "hidden-tests" and roles["s3-c1-tests"] == "tests"
    assert roles["s3-key"] == "key" and roles["s3-id"] == "identity" and roles["s3-b1"] == "answer"
    assert "BEGIN HIDDEN TESTS" in m["secrets"]["tests"]["s3-c1-tests"]
    assert "must not modify" in m["secrets"]["tests"]["s3-c1-hidden"]
    assert m["secrets"]["keys"]["s3-b2"]["answer"] == 10.0
    assert len(m["secrets"]["keys"]["s3-c1"]["hidden_cases"]) == 5
    public = json.dumps({k: v for k, v in m.items() if k != "secrets"})
    assert "BEGIN HIDDEN TESTS" not in public and "hidden_cases" not in public
    assert m["exercises"]["s3-b1"] == {"kind": "numeric", "points": 2.0, "variable": "ans_b1"}


def test_cli_writes_release_and_grader_dirs(tmp_path, capsys):
    out, grader = tmp_path / "site", tmp_path / "grader"
    rc = A.main([str(FIX / "example_lesson.md"), "--mode", "student", "--out", str(out),
                 "--grader-dir", str(grader)])
    assert rc == 0 and "lesson s3" in capsys.readouterr().out
    nb = json.loads((out / "example_lesson.ipynb").read_text())
    assert find_secrets(nb) == []
    master = json.loads((grader / "s3.master.json").read_text())
    assert master["release"] == nb["metadata"]["rlf"]["release"]
    assert list(out.iterdir()) == [out / "example_lesson.ipynb"]
    rc = A.main([str(FIX / "example_lesson.md"), "--mode", "instructor", "--out", str(tmp_path / "i")])
    assert rc == 0 and "BEGIN SOLUTION" in (tmp_path / "i" / "example_lesson.ipynb").read_text()
    with pytest.raises(SystemExit):
        A.main([str(FIX / "example_lesson.md"), "--out", str(out), "--grader-dir", str(out)])
    bad = tmp_path / "bad.ipynb"
    bad.write_text("{not json")
    assert A.main([str(bad), "--out", str(out)]) == 1
    assert "bad.ipynb" in capsys.readouterr().err


def test_fixture_notebooks_are_up_to_date():
    expected = MF.fixtures()
    for name, text in expected.items():
        assert (FIX / name).read_text(encoding="utf-8") == text, (
            f"{name} is stale: run .venv/bin/python tests/fixtures/grading/make_fixtures.py")


# ---------------------------------------------------------------- public tests in the student build
def test_public_tests_report_unwritten_code_and_the_grader_keeps_the_plain_tests(built, capsys):
    """Issue 16: a fresh notebook's Run all must not stop at a public tests cell that calls a
    function the student has not written. The student build wraps the cell; the master keeps
    the instructor's plain tests, so the same blank work still scores nothing (test_grading_autograde
    checks blank -> "unanswered" on every result)."""
    import numpy as np

    student = _cell(built.student, "s3-c1-tests")["source"]
    assert student.startswith(A.PUBLIC_TESTS_GUARD.format(gid="s3-c1-tests"))
    assert "public_tests" not in _cell(built.instructor, "s3-c1-tests")["source"]
    assert "public_tests" not in built.master["secrets"]["tests"]["s3-c1-tests"]
    assert "BEGIN HIDDEN" not in student and "terminal transitions" not in student

    def run(fn):
        exec(compile(student, "<tests>", "exec"), {"np": np, "td0_update": fn})

    def unwritten(*a, **k):
        raise NotImplementedError()

    run(unwritten)  # reported, not raised
    out = capsys.readouterr().out
    assert "s3-c1-tests: not run yet" in out and "NotImplementedError" in out

    def wrong(V, s, r, s_next, alpha, gamma, done=False):
        return np.zeros(3)

    with pytest.raises(AssertionError, match="TD target"):  # a wrong answer still fails loudly
        run(wrong)

    def right(V, s, r, s_next, alpha, gamma, done=False):
        V = np.array(V, dtype=float)
        V[s] += alpha * (r + (0.0 if done else gamma * V[s_next]) - V[s])
        return V

    run(right)
    assert capsys.readouterr().out == ""


def test_a_public_tests_cell_that_indenting_would_change_stops_the_build(source):
    nb = copy.deepcopy(source)
    cell = _cell(nb, "s3-c1-tests")
    cell["source"] = 'msg = """two\nlines"""\nassert td0_update is not None, msg'
    with pytest.raises(A.AssignError, match="changes meaning when indented"):
        A.assign_notebook(nb, "student", name="example_lesson.md")
    cell["source"] = "%time assert True"  # not plain Python: left as written
    out = A.assign_notebook(nb, "student", name="example_lesson.md")
    assert _cell(out, "s3-c1-tests")["source"] == "%time assert True"
