"""Claims and exercises of lessons 07-15 (batch B) that the lessons' own cells do not print.

* numbers stated only in prose are recomputed here;
* the formative key cells pasted into the sources match what ``rlf.grading.assign`` builds
  from the same sources (so a changed answer cannot leave a stale key behind);
* the graded exercises go through the assign pipeline and the autograder: the instructor
  build earns every point, the student build none;
* the UCB1 test cases agree with the reference ``rlf.bandits.UCB1``.
"""

from __future__ import annotations

import copy
import math
import sys
from pathlib import Path

import numpy as np
import pytest

from rlf.bandits import UCB1
from rlf.envs import corridor, tabular_model
from rlf.grading import CodeExercise
from rlf.grading.assign import _exercises, assign_all, key_source
from rlf.grading.autograde import grade_submission
from rlf.grading.keys import build_key
from rlf.grading.metadata import NOTEBOOK_RLF_KEYS, exercise_specs
from rlf.tabular import value_iteration

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tools"))
from lessons import load_lesson  # noqa: E402

GRADED = ["09-gate-corner", "10-interview-prep"]


def _lesson(stem: str) -> dict:
    return load_lesson(ROOT / "lessons" / f"{stem}.md")


def _for_grading(nb: dict) -> dict:
    """The course header keys (section, minutes, bloom) are not grading metadata."""
    nb = copy.deepcopy(nb)
    meta = nb["metadata"]["rlf"]
    for k in list(meta):
        if k not in NOTEBOOK_RLF_KEYS:
            del meta[k]
    return nb


# ── keys and grading ─────────────────────────────────────────────────────────
@pytest.mark.parametrize("stem", GRADED)
def test_pasted_key_cell_is_what_assign_builds(stem: str) -> None:
    nb = _lesson(stem)
    lesson = nb["metadata"]["rlf"]["lesson"]
    expected = key_source(build_key(_exercises(nb), lesson, mode="hashed"))
    key_cells = [c for c in nb["cells"] if (c["metadata"].get("rlf") or {}).get("kind") == "key"]
    assert len(key_cells) == 1
    assert "".join(key_cells[0]["source"]) == expected, (
        f"{stem}: the key cell is stale; regenerate it from the exercise specs"
    )


@pytest.mark.slow
@pytest.mark.parametrize("stem", GRADED)
def test_instructor_build_earns_all_points_student_build_none(stem: str, monkeypatch, tmp_path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    monkeypatch.chdir(tmp_path)
    res = assign_all(_for_grading(_lesson(stem)), name=f"{stem}.md")
    full = grade_submission(res.master, res.instructor, "demo-student")
    blank = grade_submission(res.master, res.student, "demo-student")
    assert full.max_points > 0
    assert full.points == full.max_points, [r.feedback for r in full.results]
    assert blank.points == 0


# ── lesson 10: the UCB1 cases against the reference implementation ──────────
def _reference_choice(counts, values, t, c) -> int:
    agent = UCB1(c=c)
    agent.reset(k=len(counts), rng=np.random.default_rng(0))
    agent.n[0] = counts
    agent.q[0] = values
    agent.t = t - 1  # UCB1.select uses t = completed rounds + 1
    return int(agent.select()[0])


def _ucb_cases():
    nb = _lesson("10-interview-prep")
    (spec,) = [s for _, s in exercise_specs(nb) if s["id"] == "s10-c1"]
    ex = CodeExercise._from_spec(spec)
    return ex, ex.cases + ex.hidden_cases


def test_ucb1_cases_agree_with_rlf_bandits() -> None:
    ex, cases = _ucb_cases()
    assert len(ex.hidden_cases) >= 5
    for case in cases:
        kw = case.kwargs
        scores = np.asarray(kw["values"]) + kw["c"] * np.sqrt(
            math.log(kw["t"]) / np.maximum(np.asarray(kw["counts"], float), 1e-300)
        )
        untried = [i for i, n in enumerate(kw["counts"]) if n == 0]
        tied = not untried and np.sum(np.isclose(scores, scores.max(), rtol=0, atol=1e-12)) > 1
        if tied:
            # The reference breaks ties at random; the exercise asks for the lowest index.
            assert case.expected == int(np.flatnonzero(np.isclose(scores, scores.max()))[0])
            continue
        if untried:
            assert case.expected == untried[0]
        else:
            assert case.expected == _reference_choice(kw["counts"], kw["values"], kw["t"], kw["c"])
        # and t is "pulls so far + 1" in every case, as the lesson says
        assert kw["t"] == sum(kw["counts"]) + 1


def test_ucb1_wrong_solutions_fail_hidden_cases() -> None:
    ex, _ = _ucb_cases()

    def greedy_only(counts, values, t, c):
        return int(np.argmax(values))

    def last_untried(counts, values, t, c):
        counts = np.asarray(counts)
        if (counts == 0).any():
            return int(np.flatnonzero(counts == 0)[-1])
        return int(np.argmax(np.asarray(values) + c * np.sqrt(np.log(t) / counts)))

    def log_of_counts(counts, values, t, c):  # ln N(a) instead of ln t
        counts = np.asarray(counts, float)
        if (counts == 0).any():
            return int(np.flatnonzero(counts == 0)[0])
        return int(np.argmax(np.asarray(values) + c * np.sqrt(np.log(counts) / counts)))

    for wrong in (greedy_only, last_untried, log_of_counts):
        assert ex.grade(wrong, "demo-student").status != "correct", wrong.__name__


# ── lesson 09: numbers stated in the prose ───────────────────────────────────
def test_gate_corner_prose_numbers() -> None:
    # "if the move into the goal also costs -1 (+9 in total) the answer would be 5.39"
    v_nine = value_iteration(tabular_model(corridor(3, goal_reward=9.0)), 0.9).v[0]
    assert v_nine == pytest.approx(5.39)
    assert -1 - 0.9 + 0.81 * 9 == pytest.approx(5.39)
    # the numeric exercise: a state 5 moves away is worth 3.122
    assert value_iteration(tabular_model(corridor(5)), 0.9).v[0] == pytest.approx(3.122)
    # distractors: 10 - 3 = 7 and 0.9^3 * 10 = 7.29
    assert 0.9**3 * 10 == pytest.approx(7.29)


# ── lesson 08: numbers stated in the prose ───────────────────────────────────
def test_misconceptions_prose_numbers() -> None:
    # potential-based shaping with phi = 0.3 on X and gamma = 0.9: +0.27 on, -0.3 off
    assert 0.9 * 0.3 - 0 == pytest.approx(0.27)
    assert 0.9 * 0 - 0.3 == pytest.approx(-0.3)
    # "a tenth of its moves are random, a quarter of those point down": eps = 0.1, 4 actions
    assert 0.1 / 4 == pytest.approx(0.025)
    # the near/far goal switch: gamma^4 = 0.1
    assert 0.1**0.25 == pytest.approx(0.5623, abs=1e-4)
