"""rlf.grading core: ids and seeds, tolerances, exercise types, result schema.

Every grading test shows both sides: the reference answer earns full points and a
wrong or blank answer earns zero (or the designed partial credit).
"""

import json

import numpy as np
import pytest

from rlf.grading import generators as G
from rlf.judge import solvers as S
from rlf.grading.exercises import (
    MISSING, ArrayAnswer, Case, CodeExercise, Exercise, MultipleChoice, Numeric, Rubric,
)
from rlf.grading.ids import (
    is_exercise_id, is_grade_id, normalise_student_id, parse_exercise_id, permutation_for,
    rng_for, seed_for,
)
from rlf.grading.results import CheckResult, GradeReport, Verdict, validate_report
from rlf.grading.tolerance import Tolerance


# ------------------------------------------------------------------------------ ids / seeds
@pytest.mark.parametrize("good", ["s1-a1", "s12-b4", "s3-a1b", "s99-z99"])
def test_exercise_ids_accepted(good):
    assert is_exercise_id(good)
    assert is_grade_id(good) and is_grade_id(good + "-tests")


@pytest.mark.parametrize("bad", ["s123-a1", "S3-a1", "s3-a", "s3-1a", "s3-ab1", "s3_a1", "", None, "s3-a1-"])
def test_exercise_ids_rejected(bad):
    assert not is_exercise_id(bad)
    with pytest.raises(ValueError):
        parse_exercise_id(bad)


def test_seed_is_stable_known_value_and_normalised():
    # a frozen value: the same in CPython and Pyodide (sha256 based, no hash())
    assert seed_for("alice", "s3-b4") == 6018161993108929415
    assert seed_for("Alice ", "s3-b4") == seed_for("alice", "s3-b4")
    assert normalise_student_id("  ÉLÈVE ") == "élève"
    assert seed_for("alice", "s3-b4") != seed_for("alice", "s3-b5")
    assert seed_for("alice", "s3-b4", "shuffle") != seed_for("alice", "s3-b4")


def test_rng_and_permutation_are_deterministic_and_do_not_touch_global_rng():
    state = np.random.get_state()[1].copy()
    a = rng_for("alice", "s3-b1").random(3)
    b = rng_for("alice", "s3-b1").random(3)
    np.testing.assert_array_equal(a, b)
    assert np.array_equal(np.random.get_state()[1], state)
    assert permutation_for("alice", "s3-a1", 6) == permutation_for("alice", "s3-a1", 6)
    perms = {tuple(permutation_for(f"student{i}", "s3-a1", 4)) for i in range(40)}
    assert len(perms) > 10  # really shuffled across students


def test_generator_params_frozen_values():
    # bit-identical parameters are what makes formative checks agree with the grader
    p = G.discounted_return_params(rng_for("alice", "s3-b1"))
    assert p == {"rewards": p["rewards"], "gamma": p["gamma"]}
    assert json.loads(json.dumps(p)) == p
    assert p == G.discounted_return_params(rng_for("alice", "s3-b1"))


# ------------------------------------------------------------------------------ tolerance
def test_relabs_matches_prairielearn_and_numpy_isclose():
    t = Tolerance()  # rtol 1e-2, atol 1e-8
    assert t.ok(1.0099, 1.0) and not t.ok(1.0101, 1.0)
    x = np.linspace(-3, 3, 101)
    y = x * (1 + np.linspace(-0.02, 0.02, 101))
    np.testing.assert_array_equal(t.ok_array(y, x), np.isclose(y, x, rtol=1e-2, atol=1e-8))


def test_sigfig_and_decimal():
    s = Tolerance("sigfig", digits=2)
    assert s.ok(1.25, 1.2) and not s.ok(1.3, 1.2)  # eps = 0.051
    assert s.ok(0.0012, 0.00123) and not s.ok(0.0013, 0.00123)
    assert s.ok(0.0, 0.0)
    d = Tolerance("decimal", digits=2)
    assert d.ok(3.145, 3.14) and not d.ok(3.16, 3.14)
    assert Tolerance("exact").ok(3, 3.0) and not Tolerance("exact").ok(3.0000001, 3)


def test_nan_inf_handling():
    t = Tolerance()
    assert t.ok(float("inf"), float("inf")) and not t.ok(float("-inf"), float("inf"))
    assert t.ok(float("nan"), float("nan")) and not t.ok(float("nan"), 1.0)
    assert not t.ok(float("inf"), 1.0)


def test_tolerance_validation():
    with pytest.raises(ValueError):
        Tolerance("fuzzy")
    with pytest.raises(ValueError):
        Tolerance("sigfig", digits=0)


@pytest.mark.parametrize("tol", [Tolerance(), Tolerance(rtol=1e-4), Tolerance(rtol=1e-3, atol=1e-3),
                                 Tolerance(atol=0.0), Tolerance("sigfig", digits=3),
                                 Tolerance("sigfig", digits=1), Tolerance("decimal", digits=2)])
def test_buckets_cover_everything_the_comparison_accepts(tol):
    rng = np.random.default_rng(0)
    truths = np.concatenate([rng.normal(0, 50, 200), rng.uniform(-1, 1, 50),
                             rng.uniform(-1e-3, 1e-3, 50), [0.0]])
    for t in truths:
        b = tol.bucket(t)
        for f in (-0.999, -0.5, 0.5, 0.999):
            if tol.comparison == "decimal":
                x = t + f * 0.51 * 10.0 ** -tol.digits
            elif tol.comparison == "sigfig":
                x = t + f * float(tol._eps(np.array(t)))
            else:
                x = t + f * (tol.atol + tol.rtol * abs(t))
            if not tol.ok(x, t):
                continue
            assert b in tol.candidates(x), (t, x)
    for t in (0.0, 1e-9, -1e-9):
        assert tol.bucket(t) in tol.candidates(t)


# ------------------------------------------------------------------------------ mcq
def test_mcq_single_answer_labels_texts_and_blank():
    mc = MultipleChoice("s3-a1", ["SARSA", "Q-learning", "MC control"], answer=["Q-learning"])
    label = mc.label_for("Q-learning", "alice")
    assert mc.grade(label, "alice").points == 1.0
    assert mc.grade(label.lower(), "alice").status == "correct"
    assert mc.grade("q-learning", "alice").status == "correct"
    wrong = next(lab for lab, _ in mc.options_for("alice") if lab != label)
    r = mc.grade(wrong, "alice")
    assert r.points == 0 and r.status == "incorrect"
    assert "Q-learning" not in " ".join(r.feedback)
    assert mc.grade(MISSING).status == "unanswered"
    assert mc.grade(...).status == "unanswered"
    assert mc.grade("Z", "alice").feedback == ["'Z' is not one of the options A-C."]
    assert mc.grade([label, wrong], "alice").feedback == ["Choose exactly one option."]


def test_mcq_shuffle_is_per_student_and_consistent():
    mc = MultipleChoice("s3-a1", list("abcdef"), answer=[2])
    orders = {tuple(mc.order_for(f"s{i}")) for i in range(30)}
    assert len(orders) > 5
    for i in range(30):
        sid = f"s{i}"
        assert mc.grade(mc.label_for(2, sid), sid).status == "correct"
    assert MultipleChoice("s3-a1", list("abc"), answer=[0], shuffle=False).order_for("x") == [0, 1, 2]


@pytest.mark.parametrize("method,expected", [
    ("PC", [3.0, 1.5, 0.0, 0.0, 1.5]),
    ("EDC", [3.0, 2.25, 1.5, 1.5, 2.25]),
    ("COV", [3.0, 1.5, 0.75, 1.5, 2.0]),
    ("none", [3.0, 0.0, 0.0, 0.0, 0.0]),
])
def test_mcq_multiple_partial_credit_methods(method, expected):
    mc = MultipleChoice("s3-a2", list("abcd"), answer=[0, 2], multiple=True, shuffle=False,
                        partial_credit=method, points=3)
    picks = [["A", "C"], ["A"], ["A", "B"], ["A", "B", "C", "D"], "A, B, C"]
    assert [round(mc.grade(p).points, 4) for p in picks] == pytest.approx(expected, abs=1e-3)


def test_mcq_spec_roundtrip_and_validation():
    mc = MultipleChoice("s3-a2", list("abcd"), answer=[1, 3], multiple=True, points=2)
    spec = mc.to_spec()
    assert Exercise.from_spec(spec).to_spec() == spec
    assert "answer" not in mc.to_spec(include_key=False)
    with pytest.raises(ValueError):
        MultipleChoice("s3-a1", list("abc"), answer=[0, 1])  # single answer, two keys
    with pytest.raises(ValueError):
        MultipleChoice("s3-a1", list("abc"), answer=["zzz"])


# ------------------------------------------------------------------------------ numeric
def test_numeric_fixed_answer_both_sides_and_hints():
    ex = Numeric("s3-b2", answer=10.0, points=2, comparison="sigfig", digits=3)
    assert ex.grade(10.0).points == 2 and ex.grade(np.float32(10.02)).points == 2
    assert ex.grade("10.0").points == 2  # a numeric string is read
    r = ex.grade(-10.0)
    assert r.points == 0 and "Check the sign." in r.feedback
    assert "power of ten" in " ".join(ex.grade(100.0).feedback)
    assert all("10" not in line for line in ex.grade(7.0).feedback)  # no answer leak
    assert ex.grade(None).status == "unanswered"
    assert ex.grade([1.0, 2.0]).status == "incorrect"
    assert ex.grade(True).status == "incorrect"
    assert ex.grade("ten").status == "incorrect"


def test_numeric_randomised_answer_is_computed_by_the_solver():
    ex = Numeric("s3-b1", generator="rlf.grading.generators:discounted_return_params",
                 solver="rlf.judge.solvers:discounted_return", rtol=1e-3, points=2)
    p = ex.params("alice")
    right = S.discounted_return(**p)
    assert ex.expected("alice") == right
    assert ex.grade(right, "alice").points == 2
    assert ex.grade(right + 1.0, "alice").points == 0
    assert ex.params("alice") != ex.params("bob")
    with pytest.raises(ValueError):  # a solver without the parameters it solves for
        Numeric("s3-b1", solver="rlf.judge.solvers:discounted_return")
    # the student's copy: a generator (its own numbers) and no solver, so no answer to give away
    copy = Numeric("s3-b1", generator="rlf.grading.generators:discounted_return_params", rtol=1e-3)
    assert copy.params("alice") == p and copy.expected("alice") is None
    assert copy.grade(right, "alice").points == 0


# ------------------------------------------------------------------------------ arrays
def test_array_q_table_feedback_names_rows_not_values():
    ex = ArrayAnswer("s3-b3", generator="rlf.grading.generators:q_learning_params",
                     solver="rlf.judge.solvers:q_learning_updates", array_args=["Q"],
                     name="Q", labels=["s", "a"], atol=1e-4, rtol=1e-4, points=4)
    right = ex.expected("alice")
    assert right.shape == (4, 4)
    assert ex.grade(right, "alice").points == 4
    assert ex.grade(right.tolist(), "alice").status == "correct"
    wrong = right.copy()
    wrong[2, 0] += 1
    wrong[2, 3] += 1
    wrong[1, 1] -= 1
    r = ex.grade(wrong, "alice")
    assert r.status == "partial" and r.points == pytest.approx(4 * 13 / 16)
    assert r.feedback[0] == "3 of 16 entries are off; check Q[s=2], Q[s=1]."
    text = " ".join(r.feedback)
    for v in right.ravel():
        assert f"{v:.3f}" not in text
    r = ex.grade(right.ravel(), "alice")
    assert r.points == 0 and "shape (4, 4)" in r.feedback[0] and "reshape" in r.feedback[0]
    z = ex.grade(np.zeros((4, 4)), "alice")
    assert z.points < 1.0  # random initial Q: zeros are (almost) all wrong
    nanr = ex.grade(np.full((4, 4), np.nan), "alice")
    assert nanr.points == 0 and any("NaN" in f for f in nanr.feedback)


def test_array_single_entry_and_none_partial():
    ex = ArrayAnswer("s3-b5", answer=[1.0, 2.0, 3.0], name="V", labels=["s"], partial="none")
    assert ex.grade([1, 2, 3]).points == 1
    r = ex.grade([1, 2, 4])
    assert r.points == 0 and r.feedback[0] == "1 of 3 entries are off; check V[s=2]."


# ------------------------------------------------------------------------------ code
def _td0_ex(**kw):
    return CodeExercise(
        "s3-c1", function="td0_update", solver="rlf.judge.solvers:td0_update",
        generator="rlf.grading.generators:td0_params", array_args=["V"], forbid_mutation=True,
        cases=[Case(kwargs=dict(V=[0.0, 1.0], s=0, r=1.0, s_next=1, alpha=0.5, gamma=0.9),
                    expected=[0.95, 1.0], label="one step")],
        hidden_cases=[Case(seed=1), Case(seed=2), Case(seed=3),
                      Case(kwargs=dict(V=[0.5, 2.0], s=0, r=1.0, s_next=1, alpha=0.5, gamma=0.9, done=True),
                           hint="terminal transitions do not bootstrap")],
        points=4, **kw)


def test_code_exercise_reference_passes_wrong_and_blank_fail():
    ex = _td0_ex()
    assert ex.grade(S.td0_update).points == 4
    assert ex.grade(S.td0_update, which="public").points == 4

    def no_terminal(V, s, r, s_next, alpha, gamma, done=False):
        V = np.array(V, dtype=float)
        V[s] += alpha * (r + gamma * V[s_next] - V[s])
        return V

    r = ex.grade(no_terminal)
    assert 0 < r.points < 4 and r.status == "partial"
    fb = " ".join(r.feedback)
    assert "hidden case 4: 1 of 2 entries are wrong" in fb and "terminal transitions do not bootstrap" in fb
    assert "0.5, 2.0" not in fb  # hidden inputs are not shown

    def blank(*a, **k):
        raise NotImplementedError()

    b = ex.grade(blank)
    assert b.points == 0 and b.status == "unanswered"
    assert ex.grade(MISSING).status == "unanswered"
    assert ex.grade(42).status == "incorrect"


def test_code_exercise_failure_kinds():
    ex = _td0_ex()

    def mutates(V, s, r, s_next, alpha, gamma, done=False):
        V[s] += alpha * (r + (0 if done else gamma * V[s_next]) - V[s])
        return V

    def crashes(*a, **k):
        raise ZeroDivisionError("boom")

    def exits(*a, **k):
        raise SystemExit(0)

    def returns_none(*a, **k):
        return None

    def wrong_shape(V, *a, **k):
        return np.zeros((2, 2))

    m = ex.grade(mutates)
    assert m.points == 0 and "modified its input 'V' in place" in " ".join(m.feedback)
    assert ex.grade(mutates, which="public").feedback[1].endswith(
        "(inputs: V=[0.0, 1.0], s=0, r=1.0, s_next=1, alpha=0.5, gamma=0.9).")
    c = ex.grade(crashes)
    assert c.status == "error" and "raised ZeroDivisionError: boom" in c.feedback[1]
    assert ex.grade(exits).status == "error"
    assert "forget `return`" in " ".join(ex.grade(returns_none).feedback)
    assert "returned shape (2, 2)" in " ".join(ex.grade(wrong_shape).feedback)


def test_code_exercise_non_numeric_results():
    ex = CodeExercise("s3-c2", function="greedy", points=2, cases=[
        Case(args=[[1.0, 3.0, 2.0]], expected=1), Case(args=[[5.0, 1.0]], expected=0)])
    assert ex.grade(lambda q: int(np.argmax(q)), which="public").points == 2
    assert ex.grade(lambda q: int(np.argmin(q)), which="public").points == 0
    ex2 = CodeExercise("s3-c3", function="name", cases=[Case(args=[1], expected="left")])
    assert ex2.grade(lambda a: "left").points == 1
    assert ex2.grade(lambda a: "right").points == 0
    assert "returned a int" in " ".join(ex2.grade(lambda a: 3).feedback)


def test_code_exercise_runs_untrusted_and_scores_trusted():
    """Phase 1 (run_case, in the student's runtime) knows no expected value and returns plain
    data; phase 2 (score, in the judge) compares that data with the solver's results. Whatever
    comes back malformed is a failed case, never an exception."""
    from rlf.grading import wire

    ex = _td0_ex()
    cases, hidden = ex.cases_for("hidden")
    assert hidden and len(cases) == 4 and ex.cases_for("public") == (ex.cases, False)

    def records(fn):
        # what a Session sends: JSON text of the records, read back by the judge
        out = [ex.run_case(fn, *ex.case_inputs(c)) for c in cases]
        return wire.decode(json.dumps(out))

    right = records(S.td0_update)
    assert all(set(r) == {"out", "mutated"} and r["mutated"] == [] for r in right)
    assert ex.score(right).points == 4
    for case, rec in zip(cases, right):
        assert np.allclose(rec["out"], ex.expected_for(case))

    def frozen_values(V, s, r, s_next, alpha, gamma, done=False):
        return np.array(V, dtype=float)

    wrong = ex.score(records(frozen_values))
    assert wrong.points == 0 and wrong.status == "incorrect"
    for junk in (None, "all passed", [], [None] * 4, [{}] * 4, [{"out": "x"}] * 4,
                 [{"out": [[1.0], [2.0, 3.0]]}] * 4, [{"out": {"a": 1}}] * 4, [{"raised": 7}] * 4,
                 right[:3], right + right[:1]):
        r = ex.score(junk)
        assert r.points == 0 and r.status in ("error", "incorrect"), (junk, r)


def test_code_exercise_compares_nested_results_check_args_and_drivers():
    # lists and dicts are compared part by part, numbers within the tolerance
    ex = CodeExercise("s3-c2", function="stats", points=1, cases=[
        Case(args=[[1.0, 3.0]], expected={"mean": 2.0, "range": [1.0, 3.0], "name": "x"})])
    assert ex.grade(lambda v: {"mean": 2.0 + 1e-12, "range": [1, 3], "name": "x"}, which="public").points == 1
    for wrong, why in ((lambda v: {"mean": 2.5, "range": [1, 3], "name": "x"}, "in 'mean'"),
                       (lambda v: {"mean": 2.0, "range": [1, 4], "name": "x"}, "in 'range'"),
                       (lambda v: {"mean": 2.0, "range": [1, 3], "name": "y"}, "in 'name'"),
                       (lambda v: {"mean": 2.0}, "keys")):
        r = ex.grade(wrong, which="public")
        assert r.points == 0 and why in " ".join(r.feedback), r.feedback

    # check_args: an in-place update is judged on the argument after the call
    bump = CodeExercise("s3-c3", function="bump", check_args=["q"], points=1, cases=[
        Case(kwargs={"q": [1.0, 2.0], "i": 1}, expected=[None, [1.0, 3.0]])], array_args=["q"])

    def right(q, i):
        q[i] += 1.0

    def forgets(q, i):
        q = q.copy()
        q[i] += 1.0

    assert bump.grade(right, which="public").points == 1
    assert bump.grade(forgets, which="public").points == 0
    with pytest.raises(ValueError):
        CodeExercise("s3-c3", function="bump", check_args=["q"],
                     driver="rlf.grading.drivers:gridworld_transitions")

    # a driver exercises a class; the solver gives the reference transitions directly
    grid = CodeExercise("s3-c5", function="Grid", driver="rlf.grading.drivers:gridworld_transitions",
                        solver="rlf.judge.solvers:gridworld_transitions", points=2, cases=[
                            Case(args=[["S.#", ".XG"]]),
                            Case(args=[["#S.", "X#G"]], kwargs={"step_cost": -2.0, "goal_reward": 1.0,
                                                                "penalty": -3.0})])

    class Grid:
        MOVES = {0: (0, -1), 1: (1, 0), 2: (0, 1), 3: (-1, 0)}  # left, down, right, up

        def __init__(self, layout, step_cost=-1.0, goal_reward=10.0, penalty=-5.0):
            self.rows, self.nc = list(layout), len(layout[0])
            self.flat = "".join(self.rows)
            self.rewards = {"G": goal_reward, "X": penalty}
            self.step_cost = step_cost

        def reset(self):
            self.s = self.flat.index("S")
            return self.s

        def step(self, a):
            r, c = divmod(self.s, self.nc)
            dr, dc = self.MOVES[a]
            s2 = (r + dr) * self.nc + c + dc
            if not (0 <= r + dr < len(self.rows) and 0 <= c + dc < self.nc) or self.flat[s2] == "#":
                s2 = self.s  # a bump: stay, pay the step cost
            reward = self.rewards.get(self.flat[s2], self.step_cost) if s2 != self.s else self.step_cost
            self.s = s2
            return s2, reward, self.flat[s2] == "G", {}

    class NoPenalty(Grid):
        def __init__(self, layout, **kw):
            super().__init__(layout, **kw)
            self.rewards.pop("X")

    assert grid.grade(Grid, which="public").points == 2
    r = grid.grade(NoPenalty, which="public")
    assert r.points == 1 and "public case 1: 2 of 80 entries are wrong in 'steps'" in " ".join(r.feedback)


def test_code_spec_roundtrip_keeps_hidden_cases_only_with_key():
    ex = _td0_ex()
    spec = ex.to_spec()
    assert len(spec["hidden_cases"]) == 4
    assert "hidden_cases" not in ex.to_spec(include_key=False)
    again = Exercise.from_spec(json.loads(json.dumps(spec)))
    assert again.grade(S.td0_update).points == 4


def test_rubric_records_text_for_humans():
    ex = Rubric("s3-d1", points=2)
    r = ex.grade("Because it bootstraps.")
    assert r.status == "manual" and r.points == 0 and r.details["response"].startswith("Because")
    assert ex.grade("").status == "unanswered"


# ------------------------------------------------------------------------------ results
def test_report_json_roundtrip_and_schema_checks():
    rep = GradeReport("s3", "alice", [CheckResult("s3-b1", "numeric", 2, 2, "correct"),
                                      CheckResult("s3-d1", "rubric", 0, 2, "manual")],
                      [Verdict("stale-release", "warning", "old")], release="abc")
    d = json.loads(rep.to_json())
    assert d["schema"] == "rlf.grade/1" and d["points"] == 2 and d["max_points"] == 4
    assert d["manual_points"] == 2 and d["auto_max_points"] == 2
    assert GradeReport.from_dict(d).to_dict() == d
    bad = dict(d, schema="rlf.grade/0", results=[dict(d["results"][0], points=5)])
    errs = validate_report(bad)
    assert any("schema" in e for e in errs) and any("[0, max_points]" in e for e in errs)
    with pytest.raises(ValueError):
        GradeReport.from_dict(bad)
    with pytest.raises(ValueError):
        CheckResult("s3-b1", "numeric", status="great")
    html = CheckResult("s3-b1", "numeric", 0, 1, "incorrect", ["<b>x</b>"]).html()
    assert "&lt;b&gt;" in html and 'role="status"' in html
