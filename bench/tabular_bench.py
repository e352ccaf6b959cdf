"""Benchmark: 10,000 episodes of Q-learning on slippery FrozenLake-v1 4x4.

Compares
  (a) ``rlf.tabular.q_learning`` on ``rlf.envs.FastFrozenLake`` (the browser path),
  (a') the same kernel on ``gymnasium.make("FrozenLake-v1")`` (env cost separated out),
  (b) a loop in the chapter's style: gymnasium env, numpy Q table, ``np.argmax`` and
      numpy scalar arithmetic every step.

All runs use the chapter's hyper-parameters (alpha 0.1, gamma 0.99, epsilon 1.0 x 0.995
per episode down to 0.01).  Prints one JSON object per line:
``{"name", "seconds", "steps", "us_per_step"}``.

Run it with ``python bench/tabular_bench.py [n_episodes]`` in CPython, or in Pyodide::

    import tabular_bench; tabular_bench.run_benchmarks()
"""

from __future__ import annotations

import json
import os
import sys
import time

try:
    import rlf  # noqa: F401
except ImportError:  # running from a source checkout: make py/ importable
    sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "py"))

import gymnasium as gym
import numpy as np

from rlf.envs import FastFrozenLake
from rlf.tabular import CHAPTER_RECIPE, q_learning


def chapter_style_q_learning(n_episodes: int, seed: int = 0) -> tuple[np.ndarray, int]:
    """Q-learning written the way the chapter's listing does it (numpy per step).

    Returns the Q table and the number of environment steps taken.
    """
    env = gym.make("FrozenLake-v1", is_slippery=True)
    env.action_space.seed(seed)
    rng = np.random.default_rng(seed)
    q = np.zeros((env.observation_space.n, env.action_space.n))
    alpha, gamma, epsilon = 0.1, 0.99, 1.0
    steps = 0
    for episode in range(n_episodes):
        state, _ = env.reset(seed=seed if episode == 0 else None)
        finished = False
        while not finished:
            if rng.random() < epsilon:
                action = env.action_space.sample()
            else:
                action = int(np.argmax(q[state]))
            new_state, reward, terminated, truncated, _ = env.step(action)
            bootstrap = 0.0 if terminated else gamma * np.max(q[new_state])
            q[state, action] += alpha * (reward + bootstrap - q[state, action])
            state = new_state
            finished = terminated or truncated
            steps += 1
        epsilon = max(0.01, epsilon * 0.995)
    return q, steps


def _timed(name: str, fn) -> dict:
    t0 = time.perf_counter()
    steps = fn()
    seconds = time.perf_counter() - t0
    return {
        "name": name,
        "seconds": round(seconds, 4),
        "steps": int(steps),
        "us_per_step": round(1e6 * seconds / max(steps, 1), 3),
    }


def run_benchmarks(n_episodes: int = 10_000, seed: int = 0, verbose: bool = False) -> list[dict]:
    """Time the three variants; returns one dict per variant (and prints JSON if verbose)."""
    cases = [
        (
            "rlf.q_learning+FastFrozenLake",
            lambda: q_learning(FastFrozenLake(), n_episodes, seed=seed, **CHAPTER_RECIPE).steps,
        ),
        (
            "rlf.q_learning+gymnasium",
            lambda: (
                q_learning(gym.make("FrozenLake-v1"), n_episodes, seed=seed, **CHAPTER_RECIPE).steps
            ),
        ),
        ("chapter_style_numpy_loop", lambda: chapter_style_q_learning(n_episodes, seed)[1]),
    ]
    results = []
    for name, fn in cases:
        row = _timed(name, fn)
        results.append(row)
        if verbose:
            print(json.dumps(row), flush=True)
    return results


if __name__ == "__main__":
    run_benchmarks(int(sys.argv[1]) if len(sys.argv) > 1 else 10_000, verbose=True)
