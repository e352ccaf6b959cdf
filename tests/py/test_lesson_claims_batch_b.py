"""Claims and exercises of lessons 07-15 (batch B) that the lessons' own cells do not print.

* numbers stated only in prose are recomputed here;
* the formative key cells pasted into the sources match what ``rlf.judge.assign`` builds
  from the same sources (so a changed answer cannot leave a stale key behind);
* the graded exercises go through the assign pipeline and the autograder: the instructor
  build earns every point, the student build none;
* the UCB1 test cases agree with the reference ``rlf.bandits.UCB1``.
"""

from __future__ import annotations

import copy
import math
import re
import sys
from pathlib import Path

import lesson_text
import numpy as np
import pytest

from rlf.bandits import UCB1
from rlf.envs import corridor, tabular_model
from rlf.grading import CodeExercise
from rlf.judge.assign import _exercises, assign_all, key_source
from rlf.judge.judge import grade_submission
from rlf.judge.keys import build_key
from rlf.judge.metadata import NOTEBOOK_RLF_KEYS, exercise_specs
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
    specs = {s["id"]: s for _, s in exercise_specs(_lesson("09-gate-corner"))}
    # every option of question 2 evaluates to the number it prints (the chapter's did not)
    opts = specs["s9-a2"]["options"]
    for option in opts:
        value, printed = lesson_text.printed(option)
        assert value == pytest.approx(printed, abs=0.005), option
    # the keyed option is the kernels' value of a state 3 moves out; the others are what the
    # prose says they are: 4 moves out, no discounting, the goal discounted once too often
    v = {k: value_iteration(tabular_model(corridor(k)), 0.9).v[0] for k in (3, 4, 5)}
    (key,) = specs["s9-a2"]["answer"]
    assert lesson_text.printed(opts[key])[0] == pytest.approx(v[3])
    assert lesson_text.printed(opts[1])[0] == pytest.approx(v[4])
    text = lesson_text.flat("09-gate-corner")
    assert "4.58 is, with rewards on moves, the value of a state one move further out" in text
    assert lesson_text.printed(opts[2])[0] == 10 - 3 and lesson_text.printed(opts[3])[0] == pytest.approx(0.9**3 * 10)
    # the numeric exercise: the key is the kernels' value of a state 5 moves out
    assert "what is $V^*$ of a state **5 moves** from the goal" in text
    assert specs["s9-b1"]["answer"] == pytest.approx(v[5], rel=1e-4)
    # "if the move into the goal also costs -1 (+9 in total) three moves out is worth 5.39"
    m = re.search(r"so it pays \+(\d+) in total\), three moves out is worth \$(.*?) = ([0-9.]+)\$", text)
    assert m, "09 should state the +9 variant"
    v_nine = value_iteration(tabular_model(corridor(3, goal_reward=float(m.group(1)))), 0.9).v[0]
    assert v_nine == pytest.approx(float(m.group(3)), abs=0.005)
    assert lesson_text.arith(m.group(2)) == pytest.approx(v_nine)


# ── lesson 08: numbers stated in the prose ───────────────────────────────────
def test_misconceptions_prose_numbers() -> None:
    import gymnasium as gym

    from rlf.envs import GridWorld

    text = lesson_text.flat("08-misconceptions")
    # potential-based shaping: F = gamma * phi(s') - phi(s), with the lesson's gamma and phi
    gamma = float(re.search(r"^gamma = ([0-9.]+)$", lesson_text.cell_with("08-misconceptions", "honest = GridWorld("), re.M).group(1))
    phi = float(re.search(r"^phi\[5\] = ([0-9.]+)", lesson_text.cell_with("08-misconceptions", "phi[5] ="), re.M).group(1))
    m = re.search(r"With \$\\Phi = ([0-9.]+)\$ on the checkpoint, stepping on pays \$\+([0-9.]+)\$ and stepping "
                  r"off costs \$-([0-9.]+)\$", text)
    assert m, "08 should state the shaping bonus on and off the checkpoint"
    assert float(m.group(1)) == phi
    assert float(m.group(2)) == pytest.approx(gamma * phi - 0.0)
    assert -float(m.group(3)) == pytest.approx(gamma * 0.0 - phi)
    # "a tenth of its moves are random, a quarter of those random moves point down": the
    # experiment's epsilon, and one of CliffWalking's four actions
    settings = lesson_text.cell_with("08-misconceptions", "settings = dict(")
    eps = float(re.search(r"settings = dict\(.*epsilon=([0-9.]+)", settings).group(1))
    n_actions = int(gym.make("CliffWalking-v1").action_space.n)
    words = {"a tenth": 1 / 10, "a quarter": 1 / 4}
    m = re.search(r"(a \w+) of its moves are random, and from the edge row (a \w+) of those random moves point "
                  r"down", text)
    assert words[m.group(1)] == pytest.approx(eps) and words[m.group(2)] == pytest.approx(1 / n_actions)
    # the near/far goal switch: the prose's gamma is where gamma * 1 = gamma^5 * 10, and value
    # iteration on the lesson's grid changes its mind there
    switch = float(re.search(r"Below γ ≈ ([0-9.]+) the agent settles for the small nearby reward", text).group(1))
    assert switch == round(0.1**0.25, 2)
    assert 'GridWorld(["G.S.....G"], cell_rewards={(0, 0): 1.0}, goal_reward=10.0)' in lesson_text.cell_with(
        "08-misconceptions", "two_goals = GridWorld(")
    model = tabular_model(GridWorld(["G.S.....G"], cell_rewards={(0, 0): 1.0}, goal_reward=10.0))
    first = {g: int(value_iteration(model, g).pi[2]) for g in (switch - 0.01, switch + 0.01)}
    assert first[switch - 0.01] != first[switch + 0.01]
