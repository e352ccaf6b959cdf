"""Feedback that names the mistake, on the course's own exercises.

Each annotated exercise lists known wrong answers (``mistakes:`` in its ``rlf`` block) with a
message. Here every mistaken value is computed again, with the kernels or plain arithmetic, from
what the question gives, so a number in the lessons' metadata is never trusted as typed; then the
real lesson goes through the assign pipeline and the judge's ``Exercise`` grades

* the mistaken answer: wrong, with that mistake's message in the feedback and its id in
  ``details["mistake"]``;
* a near miss (just outside the tolerance around the mistaken value, away from the key, or a wrong
  option no mistake names): still wrong, and no mistake named.

Randomised exercises name their mistakes by rules (``rlf.judge.mistakes``, judge-only); their
mistaken answers are computed here per student from that student's parameters.
"""

from __future__ import annotations

import itertools
import json
import math
import sys
import zipfile
from functools import lru_cache
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path[:0] = [str(ROOT / "tools"), str(ROOT / "py")]

from lessons import load_lesson  # noqa: E402
from rlf.judge.assign import assign_all  # noqa: E402
from rlf.grading.exercises import Exercise, resolve  # noqa: E402
from rlf.grading.tolerance import Tolerance  # noqa: E402

LESSON_OF = {"s9": "09-gate-corner.md", "s12": "12-exercises.md", "s42": "04b-mdps-bellman.md",
             "s43": "04c-q-learning.md", "s5": "05-worked-examples.md"}
STUDENTS = [f"s{n:07d}" for n in range(1, 31)]


@lru_cache(maxsize=None)
def _source(fname: str) -> dict:
    return load_lesson(ROOT / "lessons" / fname)


@lru_cache(maxsize=None)
def _assigned(fname: str):
    return assign_all(load_lesson(ROOT / "lessons" / fname), name=fname)


def _lesson(exercise_id: str) -> str:
    return LESSON_OF[exercise_id.split("-")[0]]


def _source_mistakes(exercise_id: str) -> list[dict]:
    """The ``mistakes:`` list as the lesson source writes it."""
    nb = _source(_lesson(exercise_id))
    [cell] = [c for c in nb["cells"] if c["metadata"].get("nbgrader", {}).get("grade_id") == exercise_id]
    return cell["metadata"]["rlf"]["mistakes"]


def _exercise(exercise_id: str) -> Exercise:
    return Exercise.from_spec(_assigned(_lesson(exercise_id)).master["secrets"]["keys"][exercise_id])


def _tolerance(exercise_id: str) -> Tolerance:
    return Tolerance.from_spec(_assigned(_lesson(exercise_id)).master["secrets"]["keys"][exercise_id])


def _width(tol: Tolerance, x: float) -> float:
    """How far from ``x`` the tolerance reaches (for ``exact``: half a unit, off any integer)."""
    if tol.comparison == "relabs":
        return tol.atol + tol.rtol * abs(x)
    if tol.comparison == "exact":
        return 0.25
    return float(tol._eps(np.array([float(x)]))[0])


# ------------------------------------------------------------ the mistaken values, computed
def _b2_replay(episodes: int, alpha: float = 0.1, gamma: float = 0.9) -> np.ndarray:
    """04c's replay of exercise B2: A -> B -> C -> GOAL, one reward of +1 at the end."""
    from rlf.envs import b2_path
    from rlf.tabular import q_learning_update

    env, q = b2_path(), np.zeros((6, 4))
    env.reset(seed=0)
    for _ in range(episodes):
        env.reset()
        for s, a in [(0, 2), (1, 1), (4, 2)]:
            s2, r, term, _, _ = env.step(a)
            q_learning_update(q, s, a, r, s2, term, alpha=alpha, gamma=gamma)
    return q


def _two_by_two_episode3(alpha: float = 0.5, gamma: float = 0.9) -> tuple[float, float]:
    """05's worked example: two episodes of right, down; then episode 3's first update of
    Q(0, right). Returns (that new value, the TD target it used)."""
    from rlf.envs import two_by_two
    from rlf.tabular import q_learning_update

    env, q = two_by_two(), np.zeros((4, 2))
    env.reset(seed=0)
    for _ in range(2):
        env.reset()
        for a in (0, 1):
            s = env.unwrapped.s
            s2, r, term, _, _ = env.step(a)
            q_learning_update(q, s, a, r, s2, term, alpha=0.5, gamma=0.9)
    assert np.isclose(q[0, 0], 0.195) and np.isclose(q[1, 1], 0.75)  # what the question states
    env.reset()
    s2, r, term, _, _ = env.step(0)
    target = r + gamma * q[s2].max()
    q_learning_update(q, 0, 0, r, s2, term, alpha=alpha, gamma=gamma)
    return float(q[0, 0]), float(target)


def _corridor_value(k: int, gamma: float = 0.9) -> float:
    from rlf.envs import corridor, tabular_model
    from rlf.tabular import value_iteration

    return float(value_iteration(tabular_model(corridor(k)), gamma).v[0])


def _lake_q14_right(slippery: bool = True, gamma: float = 0.9) -> tuple[float, np.ndarray]:
    """Q^pi(14, RIGHT) from the uniformly random policy's V^pi (gamma 0.9), backed up with
    ``gamma``; and V^pi itself."""
    import gymnasium as gym
    from rlf.envs import tabular_model
    from rlf.tabular import policy_evaluation_exact

    lake = gym.make("FrozenLake-v1").unwrapped
    v_pi = policy_evaluation_exact(tabular_model(lake), np.full((16, 4), 0.25), 0.9)
    outcomes = (lake if slippery else gym.make("FrozenLake-v1", is_slippery=False).unwrapped).P[14][2]
    return float(sum(p * (r + (0.0 if done else gamma * v_pi[s2])) for p, s2, r, done in outcomes)), v_pi


def fixed_values() -> dict[str, tuple[float, dict[str, float]]]:
    """exercise -> (its key, {mistake id: the mistaken answer}), all computed here."""
    from rlf.envs import tabular_model, two_by_two
    from rlf.tabular import value_iteration

    out = {}
    # 09 s9-b1: V* five moves from the goal, -1 a move, +10 for the move into the goal
    out["s9-b1"] = (_corridor_value(5), {
        "rewards-on-states": _corridor_value(6),            # one -1 too many
        "no-discount": -4.0 + 10.0,
        "goal-move-costs": sum(-(0.9 ** t) for t in range(4)) + 0.9 ** 4 * 9.0,
        "no-step-costs": 0.9 ** 4 * 10.0,
    })
    # 12 s12-b3: Q^pi(14, RIGHT) on the slippery lake
    key, v_pi = _lake_q14_right()
    out["s12-b3"] = (key, {"v-not-q": float(v_pi[14]), "not-slippery": _lake_q14_right(slippery=False)[0],
                           "no-discount": _lake_q14_right(gamma=1.0)[0]})
    # 12 s12-b8b: the smallest k with 0.9^k * 10 <= 0.01
    k_real = math.log(0.01 / 10) / math.log(0.9)
    assert 0.9 ** math.floor(k_real) * 10 > 0.01 >= 0.9 ** math.ceil(k_real) * 10  # what "rounded-down" says
    out["s12-b8b"] = (math.ceil(k_real), {"rounded-down": math.floor(k_real),
                                          "no-start-distance": math.ceil(math.log(0.01) / math.log(0.9))})
    # 04b s42-b1: Q*(0, right) on the 2x2 grid
    vi = value_iteration(tabular_model(two_by_two()), gamma=0.9)
    r_right = -0.04
    out["s42-b1"] = (float(vi.q[0, 0]), {
        "no-step-reward": 0.9 * float(vi.v[1]),
        "no-discount": float(value_iteration(tabular_model(two_by_two()), gamma=1.0).q[0, 0]),
        "discounted-reward": 0.9 * (r_right + float(vi.v[1])),
    })
    # 04c s43-b1: Q(B, down) after episode 2 of the B2 replay
    out["s43-b1"] = (float(_b2_replay(2)[1, 1]), {
        "no-alpha": 0.0 + 0.9 * float(_b2_replay(1)[4, 2]),   # the TD target itself
        "no-discount": float(_b2_replay(2, gamma=1.0)[1, 1]),
        "episode-one": float(_b2_replay(1)[1, 1]),
    })
    # 05 s5-b1: Q(0, right) after episode 3's first step
    new, target = _two_by_two_episode3()
    out["s5-b1"] = (new, {"alpha-one": _two_by_two_episode3(alpha=1.0)[0],
                          "no-discount": _two_by_two_episode3(gamma=1.0)[0],
                          "no-old-value": 0.195 + 0.5 * target})
    # 05 s5-b2: the actions of the orbit-insertion MDP
    dirs, durs = ["+X", "-X", "+Y", "-Y", "+Z", "-Z"], ["short", "medium", "long"]
    burns = len(list(itertools.product(dirs, durs)))
    out["s5-b2"] = (burns + 1, {"no-op-twice": burns + 2,
                                "no-burn-in-product": len(list(itertools.product(dirs + ["none"], durs))),
                                "no-burn-missing": burns})
    return out


FIXED = fixed_values()
MCQ = {  # exercise -> {mistake id: the wrong option's authoring index}, and a wrong option no mistake names
    "s9-a1": ({"on-policy": 0, "model-based": 2}, 3),
    "s9-a2": ({"rewards-on-states": 1, "no-discount": 2, "no-step-costs": 3}, None),
    "s12-b8": ({"constant-step": 1, "steps-sum-finite": 2, "squares-diverge": 3}, None),
}


# rule mistakes, each recomputed from the student's parameters by plain arithmetic
def _g(rewards, gamma, start=0, power_from=None):
    power_from = start if power_from is None else power_from
    return sum(gamma ** (k - power_from) * r for k, r in enumerate(rewards) if k >= start)


def _rtg(rewards, gamma):
    return np.array([_g(rewards, gamma, start=k) for k in range(len(rewards))])


RULES = {
    "s12-b4": {
        "one-step-early": lambda p: _g(p["rewards"], p["gamma"], start=p["t"] - 1),
        "from-start": lambda p: _g(p["rewards"], p["gamma"]),
        "no-discount": lambda p: float(sum(p["rewards"][p["t"]:])),
        "gamma-wrong-power": lambda p: _g(p["rewards"], p["gamma"], start=p["t"], power_from=0),
    },
    "s12-b1": {
        "reversed": lambda p: _rtg(p["rewards"], p["gamma"])[::-1],
        "no-discount": lambda p: _rtg(p["rewards"], 1.0),
        "immediate-reward": lambda p: np.array(p["rewards"], dtype=float),
    },
}
CASES = ([(ex, m) for ex, (_, ms) in FIXED.items() for m in ms] + [(ex, m) for ex, (ms, _) in MCQ.items() for m in ms]
         + [(ex, m) for ex, ms in RULES.items() for m in ms])


def _message(exercise_id: str, mistake_id: str) -> str:
    [m] = [m for m in _source_mistakes(exercise_id) if m["id"] == mistake_id]
    return m["message"]


def _assert_named(res, exercise_id, mistake_id):
    assert res.points < res.max_points, res
    assert res.details.get("mistake") == mistake_id, (res.details, res.feedback)
    msg = _message(exercise_id, mistake_id)
    assert any(msg in line for line in res.feedback), res.feedback


def _assert_not_named(res):
    assert res.points < res.max_points, res
    assert "mistake" not in res.details, res.details
    assert not any(m["message"] in line for m in _source_mistakes(res.exercise) for line in res.feedback)


# ------------------------------------------------------------------------------- the metadata
def test_the_course_names_mistakes_in_enough_exercises_and_lessons():
    annotated = set(FIXED) | set(MCQ) | set(RULES)
    assert len(annotated) >= 8 and len({_lesson(e) for e in annotated}) >= 4
    assert {"s9", "s12"} <= {e.split("-")[0] for e in annotated}
    for ex in annotated:  # the test covers what the lessons list, no more and no less
        want = set(FIXED.get(ex, (0, {}))[1]) | set(MCQ.get(ex, ({}, 0))[0]) | set(RULES.get(ex, {}))
        ids = [m["id"] for m in _source_mistakes(ex)]
        assert len(ids) == len(set(ids)) and set(ids) == want, ex
        assert all(len(m["message"]) <= 300 for m in _source_mistakes(ex)), ex  # short


@pytest.mark.parametrize("exercise_id", sorted(FIXED))
def test_a_written_mistake_value_is_the_computed_one_and_far_from_the_key(exercise_id):
    key, computed = FIXED[exercise_id]
    tol = _tolerance(exercise_id)
    assert tol.ok(_exercise(exercise_id).expected(), key)  # the key is what we think it is
    values = {m["id"]: float(m["value"]) for m in _source_mistakes(exercise_id)}
    for mid, value in values.items():
        assert value == pytest.approx(computed[mid], rel=1e-7, abs=1e-12), (mid, value, computed[mid])
        assert abs(value - key) > 2 * _width(tol, key), (mid, value, key)  # not a rounding of the key
    for a, b in itertools.combinations(values, 2):  # and no two mistakes claim one answer
        assert not tol.ok(values[a], values[b]) and not tol.ok(values[b], values[a]), (a, b)


@pytest.mark.parametrize("exercise_id", sorted(MCQ))
def test_an_mcq_mistake_names_a_wrong_option(exercise_id):
    ex = _exercise(exercise_id)
    spec = {m["id"]: m["option"] for m in _source_mistakes(exercise_id)}
    assert spec == MCQ[exercise_id][0]
    correct = set(ex._indices(ex.answer)) if hasattr(ex, "answer") else set()
    assert correct and not correct & set(spec.values())


def test_the_rules_are_judge_only_and_left_out_of_the_student_build(tmp_path):
    from build_wheel import build_wheel, ships

    assert not ships("judge/mistakes.py")
    with zipfile.ZipFile(build_wheel(tmp_path)) as z:
        names = set(z.namelist())
        texts = "\n".join(z.read(n).decode("utf-8", "replace") for n in names if n.endswith(".py"))
    assert "rlf/judge/mistakes.py" not in names and "rlf/judge/solvers.py" not in names
    assert "def return_gamma_from_start(" not in texts
    for fname in sorted(set(LESSON_OF.values())):  # nor do messages or rules reach the notebook
        result = _assigned(fname)
        student = json.dumps(result.student, ensure_ascii=False)
        for ex in (e for e in list(FIXED) + list(MCQ) + list(RULES) if _lesson(e) == fname):
            for m in _source_mistakes(ex):
                assert m["message"] not in student, (ex, m["id"])
        assert "rlf.judge.mistakes" not in student
        assert "'mistakes'" not in student and '"mistakes"' not in student


# ------------------------------------------------------------------------------- the judge
@pytest.mark.parametrize("exercise_id,mistake_id", [c for c in CASES if c[0] in FIXED])
def test_a_fixed_mistake_is_named_and_a_near_miss_is_not(exercise_id, mistake_id):
    key, computed = FIXED[exercise_id]
    ex, tol = _exercise(exercise_id), _tolerance(exercise_id)
    value = computed[mistake_id]
    res = ex.grade(value, "s0000001")
    assert res.points == 0
    _assert_named(res, exercise_id, mistake_id)
    # a near miss: just outside the tolerance around the mistaken value, on the side away from the key
    near = value + math.copysign(2 * _width(tol, value), value - key)
    assert not tol.ok(near, value) and not tol.ok(near, key)
    assert not any(tol.ok(near, v) for v in computed.values())
    _assert_not_named(ex.grade(near, "s0000001"))
    if tol.comparison == "exact":
        return
    # and just inside it is still this mistake
    _assert_named(ex.grade(value + math.copysign(0.4 * _width(tol, value), value - key), "s0000001"),
                  exercise_id, mistake_id)


@pytest.mark.parametrize("exercise_id,mistake_id", [c for c in CASES if c[0] in MCQ])
def test_an_mcq_mistake_is_named_for_its_option_only(exercise_id, mistake_id):
    ex = _exercise(exercise_id)
    named, unnamed = MCQ[exercise_id]
    correct = sorted(ex._indices(ex.answer))
    for sid in STUDENTS[:3]:  # the options are shuffled per student: the label differs, the mistake not
        res = ex.grade(ex.label_for(named[mistake_id], sid) if not ex.multiple
                       else [ex.label_for(named[mistake_id], sid)], sid)
        assert res.points == 0
        _assert_named(res, exercise_id, mistake_id)
        for other_id, other in named.items():  # another wrong option names its own mistake
            if other_id != mistake_id:
                res = ex.grade(ex.label_for(other, sid) if not ex.multiple else [ex.label_for(other, sid)], sid)
                assert res.details.get("mistake") == other_id
        if unnamed is not None:  # a wrong option no mistake describes: wrong, nothing named
            _assert_not_named(ex.grade(ex.label_for(unnamed, sid), sid))
        # the right answer names nothing
        right = ex.grade([ex.label_for(i, sid) for i in correct] if ex.multiple else ex.label_for(correct[0], sid), sid)
        assert right.points == right.max_points and "mistake" not in right.details
        if ex.multiple:
            # the right options plus this wrong one: part of the points, and the mistake named
            res = ex.grade([ex.label_for(i, sid) for i in correct + [named[mistake_id]]], sid)
            assert 0 < res.points < res.max_points
            _assert_named(res, exercise_id, mistake_id)
            # missing a right option and picking no wrong one: wrong, but no known mistake
            _assert_not_named(ex.grade([ex.label_for(i, sid) for i in correct[:-1]], sid))


@pytest.mark.parametrize("exercise_id,mistake_id", [c for c in CASES if c[0] in RULES])
def test_a_rule_mistake_is_named_per_student_and_a_near_miss_is_not(exercise_id, mistake_id):
    ex, tol = _exercise(exercise_id), _tolerance(exercise_id)
    rules = RULES[exercise_id]
    assert {m["id"]: m["rule"] for m in _source_mistakes(exercise_id)} == {
        mid: f"rlf.judge.mistakes:{fn}" for mid, fn in zip(rules, {
            "s12-b4": ["return_one_step_early", "return_from_start", "return_without_discount", "return_gamma_from_start"],
            "s12-b1": ["rewards_to_go_reversed", "rewards_to_go_undiscounted", "immediate_rewards"]}[exercise_id])}
    rule = resolve(next(m["rule"] for m in _source_mistakes(exercise_id) if m["id"] == mistake_id))
    tested = 0
    for sid in STUDENTS:
        p = ex.raw_params(sid)
        key = np.asarray(ex.expected(sid), dtype=float)
        wrong = {mid: np.asarray(f(p), dtype=float) for mid, f in rules.items()}
        # the lesson's rule, called as the solver is, computes what this test's arithmetic does
        np.testing.assert_allclose(rule(**ex.params(sid)), wrong[mistake_id], rtol=1e-12, atol=1e-12)
        mine = wrong[mistake_id]
        # this student's mistaken answer must be wrong, and no other mistake may claim it
        if tol.ok(mine, key) or any(tol.ok(mine, w) for m, w in wrong.items() if m != mistake_id):
            continue
        tested += 1
        res = ex.grade(mine.tolist() if mine.ndim else float(mine), sid)
        if not tol.ok_array(mine, key).any():
            assert res.points == 0
        _assert_named(res, exercise_id, mistake_id)
        # a near miss: the first entry moved just outside the tolerance, away from the key
        near = np.array(mine, dtype=float, ndmin=1)
        k0 = float(np.ravel(key)[0])
        near[0] += math.copysign(2 * _width(tol, near[0]), (near[0] - k0) or 1.0)
        if tol.ok(near, key) or any(tol.ok(near, np.ravel(w)) for w in wrong.values()):
            continue
        _assert_not_named(ex.grade(near.tolist() if mine.ndim else float(near[0]), sid))
    assert tested >= 15, f"only {tested} of {len(STUDENTS)} students had a distinct {mistake_id} answer"


def test_the_judge_writes_the_named_mistake_into_the_students_feedback():
    """End to end: a submission of 04c whose s43-b1 cell leaves the step size out is run and
    judged; the report (what the student's feedback file holds) names the mistake."""
    import copy

    from rlf.judge.judge import grade_submission

    result = _assigned("04c-q-learning.md")
    nb = copy.deepcopy(result.instructor)
    [cell] = [c for c in nb["cells"] if c["metadata"].get("nbgrader", {}).get("grade_id") == "s43-b1"]
    cell["source"] = 'ans_b1 = 0.0 + 0.9 * 0.1   # Q(B, down) <- the target\ncheck("s43-b1", ans_b1)\n'
    report = grade_submission(result.master, nb, "s0000001")
    [r] = [r for r in report.results if r.exercise == "s43-b1"]
    assert r.points == 0 and r.details["mistake"] == "no-alpha"
    assert _message("s43-b1", "no-alpha") in report.text()
    others = [x for x in report.results if x.exercise != "s43-b1"]
    assert others and all(x.points == x.max_points and "mistake" not in x.details for x in others)
