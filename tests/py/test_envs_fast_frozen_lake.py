"""FastFrozenLake must be indistinguishable from gymnasium.make("FrozenLake-v1", ...)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from rlf.envs import FastFrozenLake, tabular_model
from rlf.tabular import CHAPTER_RECIPE, q_learning


def _compare(
    kwargs: dict, gym_id: str, seed: int, n_steps: int, action_p, fast_kwargs: dict | None = None
) -> dict[str, int]:
    """Drive both envs with the same actions; every output must match exactly."""
    fast, ref = FastFrozenLake(**kwargs, **(fast_kwargs or {})), gym.make(gym_id, **kwargs)
    actions = np.random.default_rng(1000 + seed)
    reseed = np.random.default_rng(2000 + seed)
    assert fast.reset(seed=seed) == ref.reset(seed=seed)
    counts = {"episodes": 0, "terminated": 0, "truncated": 0, "goals": 0}
    for _ in range(n_steps):
        a = int(actions.choice(4, p=action_p))
        out_fast, out_ref = fast.step(a), ref.step(a)
        assert out_fast == out_ref
        assert type(out_fast[0]) is type(out_ref[0]) and type(out_fast[1]) is type(out_ref[1])
        _, r, terminated, truncated, _ = out_ref
        if terminated or truncated:
            counts["episodes"] += 1
            counts["terminated"] += terminated
            counts["truncated"] += truncated
            counts["goals"] += r > 0
            # Mostly continue the stream, sometimes re-seed: both paths must match.
            new_seed = int(reseed.integers(0, 2**31)) if reseed.random() < 0.1 else None
            assert fast.reset(seed=new_seed) == ref.reset(seed=new_seed)
    return counts


@pytest.mark.parametrize("seed", [0, 1, 7])
def test_identical_to_gymnasium_4x4_slippery(seed: int) -> None:
    # Mostly-UP actions keep the agent in the top row (slips go left/right only),
    # so TimeLimit truncation at 100 steps is frequent; uniform actions terminate.
    c1 = _compare({}, "FrozenLake-v1", seed, 8000, [0.02, 0.01, 0.02, 0.95])
    c2 = _compare({}, "FrozenLake-v1", seed, 8000, [0.25, 0.25, 0.25, 0.25])
    assert c1["truncated"] > 5 and c2["terminated"] > 100 and c2["goals"] > 0


def test_identical_to_gymnasium_variants() -> None:
    c = _compare({"map_name": "8x8"}, "FrozenLake-v1", 3, 6000, [0.05, 0.05, 0.05, 0.85])
    assert c["episodes"] > 10 and c["truncated"] > 5  # FrozenLake-v1 cuts 8x8 at 100 too
    _compare({"is_slippery": False}, "FrozenLake-v1", 4, 3000, [0.25] * 4)
    _compare({"success_rate": 0.8}, "FrozenLake-v1", 5, 3000, [0.1, 0.4, 0.4, 0.1])
    c = _compare(
        {},
        "FrozenLake8x8-v1",
        6,
        6000,
        [0.05, 0.05, 0.05, 0.85],
        fast_kwargs={"map_name": "8x8", "max_episode_steps": 200},
    )
    assert c["truncated"] > 5


def test_default_time_limits_match_registry() -> None:
    assert FastFrozenLake().max_episode_steps == gym.spec("FrozenLake-v1").max_episode_steps
    assert FastFrozenLake(map_name="8x8").max_episode_steps == 100  # as FrozenLake-v1
    assert FastFrozenLake(max_episode_steps=None).max_episode_steps is None


def test_same_model_as_gymnasium() -> None:
    a, b = tabular_model(FastFrozenLake()), tabular_model(gym.make("FrozenLake-v1"))
    assert np.array_equal(a.P, b.P) and np.array_equal(a.R, b.R)
    assert np.array_equal(a.terminal, b.terminal)


def test_q_learning_identical_on_both_envs() -> None:
    fast = q_learning(FastFrozenLake(), 300, seed=11, **CHAPTER_RECIPE)
    ref = q_learning(gym.make("FrozenLake-v1"), 300, seed=11, **CHAPTER_RECIPE)
    assert fast.steps == ref.steps
    assert np.array_equal(fast.q, ref.q) and np.array_equal(fast.returns, ref.returns)


def test_ansi_render() -> None:
    env = FastFrozenLake(render_mode="ansi")
    env.reset(seed=0)
    assert env.render() == "@FFF\nFHFH\nFFFH\nHFFG"
