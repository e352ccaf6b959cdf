"""Numbers behind the lesson-text corrections of issue 16 (lessons 05, 09, 12 B3b, the θ⁻ account).

Each prose claim is recomputed here, and the prose is checked to say what the numbers say.
"""

from __future__ import annotations

import re
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

from rlf.envs import tabular_model
from rlf.tabular import value_iteration

ROOT = Path(__file__).resolve().parents[2]
LEFT, DOWN, RIGHT, UP = range(4)


def _text(stem: str) -> str:
    return (ROOT / "lessons" / f"{stem}.md").read_text(encoding="utf-8")


def _flat(text: str) -> str:
    return re.sub(r"\s+", " ", text)


@pytest.fixture(scope="module")
def lake():
    return gym.make("FrozenLake-v1").unwrapped


def test_b3b_left_is_optimal_because_it_never_reaches_state_1(lake) -> None:
    desc = "".join(ch.decode() for row in lake.desc.tolist() for ch in row)
    holes = [s for s, ch in enumerate(desc) if ch == "H"]
    assert holes == [5, 7, 11, 12]
    # no hole is one move from state 0, whatever the slip
    reach = {a: {s2: p for p, s2, _, _ in lake.P[0][a]} for a in range(4)}
    for a in range(4):
        assert not set(reach[a]) & set(holes)
    # LEFT: stays at 0 two times in three, slides down to 4 one time in three, never reaches 1
    left = {}
    for p, s2, _, _ in lake.P[0][LEFT]:
        left[s2] = left.get(s2, 0.0) + p
    assert left == {0: pytest.approx(2 / 3), 4: pytest.approx(1 / 3)}
    # every other action can slide into state 1
    for a in (DOWN, RIGHT, UP):
        assert sum(p for p, s2, _, _ in lake.P[0][a] if s2 == 1) == pytest.approx(1 / 3)
    vi = value_iteration(tabular_model(lake), 0.99, theta=1e-12)
    v = vi.v
    assert v[1] < v[0] < v[4]  # state 1 is worth less than states 0 and 4
    assert np.round(v[[0, 1, 4]], 4).tolist() == [0.542, 0.4988, 0.5585]
    assert int(np.argmax(vi.q[0])) == LEFT
    # the prose says so, and no longer says "half the time" or blames a hole
    text = _flat(_text("12-exercises"))
    assert "the holes are 5, 7, 11 and 12" in text
    assert "slides down to state 4 one time in three" in text
    assert "state 1 is worth less than state 0 and state 4" in text
    assert "half the time" not in text


def test_05_the_chapters_visit_counts_add_up_to_1000_not_1600() -> None:
    ref = Path("/work/shared/reference/chapter19.txt")
    chapter = _flat(ref.read_text(encoding="utf-8")) if ref.exists() else None
    visits = [480, 120, 400]
    assert sum(visits) == 1000
    if chapter is not None:  # the chapter states both numbers
        assert "~1600 MCTS simulations" in chapter
        assert all(f"N={n}" in chapter for n in visits)
    text = _flat(_text("05-worked-examples"))
    assert "480, 120 and 400). Those add up to 1,000" in text
    assert "about 1,600 simulations per turn" in text
    assert "does not state" not in text


def test_09_names_no_2023_gate_da_paper() -> None:
    text = _flat(_text("09-gate-corner"))
    assert "### Question 2 (GATE-style)" in text
    assert "adapted from GATE DA 2023" not in text
    assert "first held in 2024" in text


def test_one_account_of_the_lost_theta_minus_superscript() -> None:
    # 04d states the account; 07 and 12 (B6, C2 and the summary) repeat it in the same words.
    for stem in ("04d-dqn", "07-visual-diagrams", "12-exercises"):
        text = _flat(_text(stem))
        assert "superscript" in text and "lost in print" in text, stem
    twelve = _flat(_text("12-exercises"))
    assert twelve.count("lost in printing") >= 3  # B6, C2 and the summary
    assert "the chapter writes $y$ with the *online* θ" not in twelve
