"""Metadata validation and the assign pipeline (instructor build, student build, master)."""

import copy
import importlib.util
import json
from pathlib import Path

import jupytext
import pytest

from rlf.judge import assign as A
from rlf.judge.metadata import MetadataError, find_secrets, validate_notebook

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
        block, _, key = path.partition("__")
        if not key:  # a whole block: "rlf": None removes metadata.rlf
            c["metadata"].pop(block, None)
        elif value is None:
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
    # a randomised exercise in a source needs its solver (the judge computes each student's answer)
    ("s3-b1", {"rlf__solver": None}, "cell 14 (s3-b1): a randomised numeric exercise needs a 'solver'"),
    ("s3-b3", {"rlf__solver": None}, "a randomised array exercise needs a 'solver'"),
    # a randomised exercise cannot ship a digest (its check would need the solver)
    ("s3-b1", {"rlf__feedback": "instant"}, "a randomised exercise cannot have feedback: instant"),
    ("s3-b2", {"rlf__feedback": "sometimes"}, "feedback must be one of on-submit, instant"),
    ("s3-b1", {"rlf__solver": "rlf.grading.generators:nope"}, "cannot be imported"),
    ("s3-b2", {"rlf__answer": None}, "numeric exercise needs 'answer' or 'generator' + 'solver'"),
    ("s3-b2", {"rlf__comparison": "fuzzy"}, "invalid numeric spec"),
    ("s3-a1", {"rlf__answer": None}, "mcq exercise needs 'answer'"),
    ("s3-a1", {"rlf__answer": [0, 1]}, "exactly one correct option"),
    ("s3-c1", {"rlf__hidden_cases": None, "rlf__cases": None}, "needs 'hidden_cases' (or public 'cases')"),
    ("s3-c1", {"rlf__driver": "rlf.judge.solvers:td0_update"}, "rlf.driver runs in the student's interpreter"),
    # test code runs in the student's interpreter: it can hold no points and no hidden tests
    ("s3-c1-tests", {"nbgrader__grade": True, "nbgrader__points": 1},
     "cell 23 (s3-c1-tests): a tests cell cannot carry points"),
    ("s3-c1-tests", {"rlf__kind": "hidden-tests"}, "kind hidden-tests is no longer supported"),
    ("s3-c1-tests", {"rlf": None, "nbgrader__grade": True, "nbgrader__points": 1},
     "cell 23 (s3-c1-tests): an nbgrader test cell (grade without solution) cannot carry points"),
    ("s3-c1-tests", {"nbgrader__solution": True}, "kind tests needs nbgrader.solution: false"),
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
    from rlf.judge.metadata import cell_info, key_leaks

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
    for secret in ("BEGIN SOLUTION", "HIDDEN TESTS", "a terminal transition has no bootstrap term",
                   "hidden_cases", '"answer"', "'answer'", "solver", "It bootstraps", "demo-student"):
        assert secret not in text, secret
    assert "seed" not in json.dumps(_cell(st, "s3-c1")["metadata"]["rlf"])  # no hidden case at all
    assert "".join(_cell(st, "s3-b2")["source"]) == 'ans_b2 = ...  # YOUR ANSWER HERE\ncheck("s3-b2", ans_b2)'
    c1 = _cell(st, "s3-c1")["source"]
    assert "    # YOUR CODE HERE\n    raise NotImplementedError()" in c1
    assert c1.startswith("def td0_update(V, s, r, s_next, alpha, gamma, done=False):")
    assert _cell(st, "s3-d1")["source"].endswith("YOUR ANSWER HERE")
    assert _cell(st, "s3-id")["source"].startswith('set_student("")')
    tests = _cell(st, "s3-c1-tests")["source"]
    assert "assert out.shape == (3,)" in tests and "done=True" not in tests
    assert "hashed" in "".join(_cell(st, "s3-key")["source"]) or "salt" in _cell(st, "s3-key")["source"]
    # digests ship only for the instant-feedback exercises; the code exercise's public case
    # carries its expected result (worked out at build time, no solver in the student runtime)
    import ast

    call = ast.parse("".join(_cell(st, "s3-key")["source"])).body[1].value
    key = ast.literal_eval(call.args[0])["exercises"]
    assert sorted(e for e, entry in key.items() if "key" in entry) == ["s3-a2", "s3-b2"]
    assert all(key[e]["feedback"] == "instant" for e in ("s3-a2", "s3-b2"))
    assert key["s3-c1"]["cases"][0]["expected"] == [0.95, 1.0, 0.0] and "hidden_cases" not in key["s3-c1"]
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
    assert "BEGIN SOLUTION" in text
    c1 = _cell(inst, "s3-c1")["metadata"]["rlf"]
    assert len(c1["hidden_cases"]) == 5 and c1["solver"] == "rlf.judge.solvers:td0_update"
    assert _cell(inst, "s3-b1")["metadata"]["rlf"]["solver"] == "rlf.judge.solvers:discounted_return"
    key = "".join(_cell(inst, "s3-key")["source"])
    assert "'mode': 'plain'" in key and "'hidden_cases'" in key
    assert _cell(inst, "s3-b2")["metadata"]["rlf"]["answer"] == 10.0
    assert validate_notebook(inst, "instructor.ipynb", resolve_refs=True) == []


def test_master_file_holds_structure_and_secrets(built):
    m = built.master
    assert m["schema"] == "rlf.master/1" and m["lesson"] == "s3"
    assert m["release"] == built.student["metadata"]["rlf"]["release"]
    assert m["total_points"] == 16
    roles = {c["grade_id"]: c["role"] for c in m["cells"] if c["grade_id"]}
    assert roles["s3-c1-tests"] == "tests" and "hidden-tests" not in roles.values()
    assert roles["s3-key"] == "key" and roles["s3-id"] == "identity" and roles["s3-b1"] == "answer"
    tests = next(c for c in m["cells"] if c["grade_id"] == "s3-c1-tests")
    assert tests["points"] == 0 and tests["grade"] is False  # the student's own checks earn nothing
    # the secrets are the keys only: no test code rides along any more
    assert set(m["secrets"]) == {"keys"}
    keys = m["secrets"]["keys"]
    assert sum(k["points"] for k in keys.values()) == 16
    assert keys["s3-b2"]["answer"] == 10.0 and keys["s3-a1"]["answer"] == [1]
    assert len(keys["s3-c1"]["hidden_cases"]) == 5 and keys["s3-c1"]["points"] == 5
    assert keys["s3-b1"]["solver"] == "rlf.judge.solvers:discounted_return"
    assert keys["s3-a2"]["feedback"] == "instant" and "feedback" not in keys["s3-a1"]
    public = json.dumps({k: v for k, v in m.items() if k != "secrets"})
    for secret in ("hidden_cases", "rlf.judge.solvers", '"answer": ', "bootstrap term", "BEGIN SOLUTION"):
        assert secret not in public, secret
    assert m["exercises"]["s3-b1"] == {"kind": "numeric", "points": 2.0, "variable": "ans_b1"}
    assert m["exercises"]["s3-c1"] == {"kind": "code", "points": 5.0, "function": "td0_update"}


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
def test_public_tests_report_unwritten_code_and_the_grader_does_not_run_them(built, capsys):
    """Issue 16: a fresh notebook's Run all must not stop at a public tests cell that calls a
    function the student has not written. The student build wraps the cell. The grader does
    not run tests cells at all (the function is judged on its hidden cases), so the wrapper
    cannot turn blank work into points (test_grading_autograde checks blank -> "unanswered"
    on every result)."""
    import numpy as np

    student = _cell(built.student, "s3-c1-tests")["source"]
    assert student.startswith(A.PUBLIC_TESTS_GUARD.format(gid="s3-c1-tests"))
    assert "public_tests" not in _cell(built.instructor, "s3-c1-tests")["source"]
    assert "tests" not in built.master["secrets"]
    assert not any(c.get("kind") == "tests" and c["points"] for c in built.master["cells"])
    assert "BEGIN HIDDEN" not in student and "bootstrap term" not in student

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


def test_one_table_says_what_each_kind_of_cell_is_and_how_it_is_treated():
    """metadata.CELL_KINDS (a row per rlf.kind) and CELL_ROLES (a row per role) are the only
    place cell kinds and roles are defined: the validator, the student build's locking, the
    planner and the build's reference check read them. hidden-tests is a refused row, with no
    role, and nothing downstream handles it."""
    from rlf.judge import metadata as M

    assert M.KINDS == tuple(k for k, x in M.CELL_KINDS.items() if x.role is not None)
    assert {x.role for x in M.CELL_KINDS.values() if x.role} <= set(M.CELL_ROLES)
    assert M.CELL_KINDS["hidden-tests"].role is None and "hidden-tests" not in M.KINDS
    assert M.LOCKED_ROLES == {"tests", "key", "locked"}
    judge = Path(M.__file__).parent
    for name in ("assign.py", "plan.py", "buildcheck.py", "judge.py"):
        assert '"hidden-tests"' not in (judge / name).read_text(encoding="utf-8"), name
    with pytest.raises(ValueError, match="hidden_cases"):
        M.cell_role({"cell_type": "code", "metadata": {"nbgrader": {"grade_id": "s3-c1-x"},
                                                       "rlf": {"kind": "hidden-tests"}}})
