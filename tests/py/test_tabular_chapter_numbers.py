"""The chapter's hand-worked numbers, recomputed with the rlf kernels.

Where the chapter's printed value differs from the correct one, the comment says
"CHAPTER STATES" with its number; the assertion holds the correct value.
"""

from __future__ import annotations

import re
from pathlib import Path

import gymnasium as gym
import lesson_text
import numpy as np
import pytest

from rlf.envs import b2_path, corridor, tabular_model, three_state_chain, two_by_two
from rlf.tabular import (
    discounted_return,
    policy_evaluation_exact,
    q_learning,
    q_learning_update,
    success_probability,
    value_iteration,
)


CHAPTER = Path("/work/shared/reference/chapter19.txt")  # the reference chapter, where at hand


def _step_and_update(env, q, action, alpha, gamma):
    """Take ``action`` in the env and apply the Q-learning update to the transition."""
    s = env.unwrapped.s
    s2, r, terminated, _, _ = env.step(action)
    q_learning_update(q, s, action, r, s2, terminated, alpha, gamma)
    return s2, r, terminated


# ── Worked Example 1: by-hand Q-learning on the 2x2 grid (gamma 0.9, alpha 0.5) ──
def test_two_by_two_hand_q_updates() -> None:
    env, q = two_by_two(), np.zeros((4, 2))
    RIGHT, DOWN = 0, 1
    env.reset(seed=0)
    # Episode 1, step 1: 0 -right-> 1, r = -0.04.
    assert _step_and_update(env, q, RIGHT, 0.5, 0.9) == (1, -0.04, False)
    assert q[0, 0] == pytest.approx(-0.02)  # chapter: -0.02 (correct)
    # Episode 1, step 2: 1 -down-> 3 (goal), r = +1.
    assert _step_and_update(env, q, DOWN, 0.5, 0.9) == (3, 1.0, True)
    assert q[1, 1] == pytest.approx(0.5)  # chapter: 0.5 (correct)
    # Episode 2, step 1: 0 -right-> 1 again: -0.02 + 0.5 * (-0.04 + 0.9 * 0.5 + 0.02).
    env.reset()
    _step_and_update(env, q, RIGHT, 0.5, 0.9)
    assert q[0, 0] == pytest.approx(0.195)  # chapter: 0.195 (correct)
    # One more step the chapter does not show: Q(1, down) <- 0.5 + 0.5 * (1 - 0.5).
    _step_and_update(env, q, DOWN, 0.5, 0.9)
    assert q[1, 1] == pytest.approx(0.75)
    # Where these updates lead: the fixed point Q* (value iteration) ...
    vi = value_iteration(tabular_model(two_by_two()), gamma=0.9)
    assert vi.q.round(10).tolist() == [[0.86, -1.0], [0.86, 1.0], [0.0, 0.0], [0.0, 0.0]]
    # ... which Q-learning with the chapter's alpha reaches from experience.
    res = q_learning(two_by_two(), 200, alpha=0.5, gamma=0.9, epsilon=0.3, seed=0)
    assert np.allclose(res.q, vi.q, atol=1e-3)


# ── B1: the 3-state chain, gamma = 0.5 ──
def test_b1_three_state_chain() -> None:
    m = tabular_model(three_state_chain())
    vi = value_iteration(m, gamma=0.5)
    assert vi.v.tolist() == [10.0, 10.0, 0.0]  # chapter: V*(s1) = 10, V*(s2) = 10 (correct)
    # Same via the linear solve of the Bellman expectation equation for "always a1".
    assert np.allclose(policy_evaluation_exact(m, np.zeros(3, dtype=int), 0.5), [10, 10, 0])


# ── B2: three Q-learning updates along A -> B -> C -> GOAL (alpha 0.1, gamma 0.9) ──
def test_b2_three_q_learning_updates() -> None:
    env, q = b2_path(), np.zeros((6, 4))
    A, B, C, GOAL = 0, 1, 4, 5
    DOWN, RIGHT = 1, 2
    env.reset(seed=0)
    assert _step_and_update(env, q, RIGHT, 0.1, 0.9) == (B, 0.0, False)
    assert q[A, RIGHT] == 0.0  # chapter: 0 (correct)
    assert _step_and_update(env, q, DOWN, 0.1, 0.9) == (C, 0.0, False)
    assert q[B, DOWN] == 0.0  # chapter: 0 (correct)
    assert _step_and_update(env, q, RIGHT, 0.1, 0.9) == (GOAL, 1.0, True)
    assert q[C, RIGHT] == pytest.approx(0.1)  # chapter: 0.1 (correct)
    assert np.count_nonzero(q) == 1


# ── B4: discounted returns of r = 2, 3, -1, 5 ──
def test_b4_returns() -> None:
    assert discounted_return([2, 3, -1, 5], 0.9) == pytest.approx(7.535)  # chapter: 7.535
    assert discounted_return([2, 3, -1, 5], 0.5) == pytest.approx(3.875)  # chapter: 3.875


def test_formula_sheet_return_needs_gamma_to_the_k() -> None:
    # CHAPTER STATES (formula sheet, item 1): G_t = sum_k gamma * r_{t+k+1}; the
    # exponent k is missing.  Multiplying every reward by the same gamma is wrong:
    rewards = [2, 3, -1, 5]
    assert 0.9 * sum(rewards) == pytest.approx(8.1)  # what the printed formula gives
    assert discounted_return(rewards, 0.9) == pytest.approx(7.535)  # G = sum gamma^k r


# ── GATE-style question (the chapter labels it "GATE DA 2023"): 5x5 grid, +10 goal, -1 per step, gamma 0.9, "3 steps away" ──
def test_gate_state_three_steps_from_goal() -> None:
    # Lesson 09 quotes the chapter's options A and B as printed; read them from the lesson (and
    # from the chapter, where it is at hand) and evaluate their expressions.
    quoted = dict(re.findall(r"^\* ([AB])\. \$(.+?)\$$", lesson_text.text("09-gate-corner"), re.M))
    assert set(quoted) == {"A", "B"}
    a_value, a_printed = lesson_text.printed(quoted["A"])
    b_value, b_printed = lesson_text.printed(quoted["B"])
    # CHAPTER STATES: option A "= 4.559" and option B "= 4.411" (the explanation then gets 4.58
    # and calls the gap "rounding"; 4.411 vs 4.58 is not rounding).
    assert (a_printed, b_printed) == (4.559, 4.411)
    # Both expressions are 4.58: the same number written two ways, so two right answers.
    assert a_value == pytest.approx(4.58, abs=5e-3) and b_value == pytest.approx(a_value)
    chapter = CHAPTER.read_text(encoding="utf-8") if CHAPTER.exists() else None
    if chapter is not None:
        assert "V* = +10 × 0.9³ − 1 − 0.9 − 0.81 = 4.559" in chapter
        assert "V* = −1 + 0.9 × (−1 + 0.9 × (−1 + 0.9 × 10)) = 4.411" in chapter
        assert "V* = 0.9³ × 10 = 7.29" in chapter  # option D as printed (correct arithmetic)
    # The lesson's own options of the corrected question print what they evaluate to.
    options = dict(lesson_text.printed(o)[::-1] for o in _s9_a2_options())
    assert options[7.29] == pytest.approx(0.9**3 * 10)
    # With the kernels: value iteration on a corridor with -1 per move and +10 on the move
    # *into* the goal. A start 3 moves from the goal is worth 6.2; the chapter's expression
    # (three -1 rewards, then +10 discounted by 0.9^3) is the value of a start 4 moves away
    # under this convention (and of a start 3 moves away when the goal *state* is worth 10).
    v3 = value_iteration(tabular_model(corridor(3)), gamma=0.9).v[0]
    v4 = value_iteration(tabular_model(corridor(4)), gamma=0.9).v[0]
    assert v3 == pytest.approx(options[6.2]) and v3 == pytest.approx(6.2)
    assert v4 == pytest.approx(b_value) == pytest.approx(options[4.58])


def _s9_a2_options() -> list[str]:
    from rlf.judge.metadata import exercise_specs

    nb = lesson_text.load_lesson(lesson_text.ROOT / "lessons" / "09-gate-corner.md")
    return {s["id"]: s for _, s in exercise_specs(nb)}["s9-a2"]["options"]


# ── Implementation 1: the chapter's printed FrozenLake result ──
def test_chapter_printed_frozen_lake_policy() -> None:
    # Printed arrows (L D R U = 0 1 2 3):  <^<^ / <<<< / ^v<< / <>v<
    printed = np.array([0, 3, 0, 3, 0, 0, 0, 0, 3, 1, 0, 0, 0, 2, 1, 0])
    m = tabular_model(gym.make("FrozenLake-v1"))
    p_printed = success_probability(m, printed, horizon=100)
    optimal = value_iteration(m, gamma=0.99, theta=1e-12)
    p_optimal = success_probability(m, optimal.pi, horizon=100)
    assert p_printed == pytest.approx(0.72977, abs=5e-5)
    assert p_optimal == pytest.approx(0.74016, abs=5e-5)
    # The printed policy differs from the gamma=0.99 optimum only in state 2 (LEFT vs UP):
    differ = np.flatnonzero((printed != optimal.pi) & ~m.terminal).tolist()
    assert differ == [2]
    # The chapter reports "Test success rate: 74.5%" over 1000 episodes for it: 1.1
    # standard errors above the exact 0.7298 -- plausible noise, not an error.
    se = np.sqrt(p_printed * (1 - p_printed) / 1000)
    assert abs(0.745 - p_printed) < 2 * se
