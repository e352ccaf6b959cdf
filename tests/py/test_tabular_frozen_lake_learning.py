"""Q-learning on slippery FrozenLake 4x4, judged by the *exact* 100-step success probability.

About 20 s of CPU in CPython: 10 seeds x 2 recipes x 10,000 episodes on FastFrozenLake
(which is step-for-step identical to gymnasium's FrozenLake-v1).
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from rlf.envs import FastFrozenLake, tabular_model
from rlf.tabular import (
    CHAPTER_RECIPE,
    ROBUST_FROZEN_LAKE,
    optimal_success_probability,
    q_learning,
    success_probability,
)

SEEDS = range(10)


@pytest.fixture(scope="module")
def model():
    return tabular_model(gym.make("FrozenLake-v1"))


def _success(model, recipe) -> list[float]:
    return [
        success_probability(model, q_learning(FastFrozenLake(), 10_000, seed=s, **recipe).pi, 100)
        for s in SEEDS
    ]


@pytest.mark.slow
def test_robust_recipe_learns_a_near_optimal_policy_on_every_seed(model) -> None:
    probs = _success(model, ROBUST_FROZEN_LAKE)
    best = optimal_success_probability(model, 100).probability
    assert sum(p >= 0.72 for p in probs) >= 9  # the requirement ...
    assert min(probs) == pytest.approx(0.740165, abs=1e-6)  # ... measured: all 10 are optimal
    assert max(probs) <= best


@pytest.mark.slow
def test_chapter_recipe_fails_some_seeds(model) -> None:
    """alpha=0.1, gamma=0.99, epsilon 1.0 * 0.995^episode (min 0.01), np.argmax ties.

    Measured (numpy 2.0.2): seeds 0 and 3 never find the goal at all (Q stays 0, the greedy
    policy is all-LEFT, success 0.0); seeds 2 and 5 end with a noisy suboptimal policy
    (~0.71).  4 of 10 below 0.72 (13 of seeds 0-39).
    """
    probs = np.array(_success(model, CHAPTER_RECIPE))
    failing = np.flatnonzero(probs < 0.72).tolist()
    assert failing == [0, 2, 3, 5]
    assert probs[[0, 3]].tolist() == [0.0, 0.0]
