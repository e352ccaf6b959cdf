"""GridWorld, its presets, tabular_model, and the bandit environments."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from rlf.envs import (
    BanditTestbed,
    GridWorld,
    KArmedBandit,
    b2_path,
    corridor,
    five_by_five,
    tabular_model,
    three_state_chain,
    two_by_two,
)

PRESETS = [two_by_two, five_by_five, three_state_chain, b2_path, lambda: corridor(4)]


@pytest.mark.parametrize("make", PRESETS)
def test_presets_pass_gymnasium_env_checker(make) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # env_checker warns about render modes etc.
        check_env(make(), skip_render_check=True)


@pytest.mark.parametrize("make", PRESETS + [lambda: five_by_five(slip=0.2)])
def test_model_is_a_probability_distribution(make) -> None:
    m = tabular_model(make())
    assert np.allclose(m.P.sum(axis=2), 1.0)
    assert np.all(m.done[m.P == 0] == 0) and np.all((m.done >= 0) & (m.done <= 1))
    assert np.isclose(m.initial.sum(), 1.0)


def test_slip_splits_probability_perpendicular() -> None:
    env = GridWorld(["...", ".S.", "..G"], slip=0.2)
    s = env.start_state  # 4, the centre
    right = {s2: p for p, s2, _, _ in env.P[s][2]}
    assert right == pytest.approx({5: 0.8, 1: 0.1, 7: 0.1})
    # Slipping into a wall merges with "stay put".
    env2 = GridWorld(["#", "S", "G"], slip=0.2)
    left = {s2: p for p, s2, _, _ in env2.P[1][0]}
    # intended left hits the border (0.8), the up-slip hits the wall (0.1): both stay.
    assert left == pytest.approx({1: 0.9, 2: 0.1})  # the down-slip reaches the goal


def test_sampling_matches_the_model() -> None:
    env = GridWorld(["...", ".S.", "..G"], slip=0.3)
    env.reset(seed=5)
    hits: dict[int, int] = {}
    for _ in range(4000):
        env.s = 4
        s2 = env.step(2)[0]
        hits[s2] = hits.get(s2, 0) + 1
    assert hits[5] / 4000 == pytest.approx(0.7, abs=0.03)
    assert hits[1] / 4000 == pytest.approx(0.15, abs=0.02)


def test_rewards_walls_penalties_and_truncation() -> None:
    env = GridWorld(["SX#G"], step_cost=-1, penalty_reward=-5, goal_reward=10, max_episode_steps=3)
    env.reset(seed=0)
    assert env.step(0)[:4] == (0, -1.0, False, False)  # bump into the border
    assert env.step(2)[:4] == (1, -5.0, False, False)  # enter the penalty cell
    assert env.step(2)[:4] == (1, -1.0, False, True)  # wall: stay; 3rd step truncates
    m = tabular_model(env)
    assert m.terminal.tolist() == [False, False, True, True]  # wall and goal


def test_two_by_two_matches_the_chapter_figure() -> None:
    env = two_by_two()
    assert env.action_names == ("right", "down")
    assert env.P[0][0] == [(1.0, 1, -0.04, False)]
    assert env.P[0][1] == [(1.0, 2, -1.0, True)]
    assert env.P[1][0] == [(1.0, 1, -0.04, False)]  # right from s=1 bumps the border
    assert env.P[1][1] == [(1.0, 3, 1.0, True)]
    assert tabular_model(env).terminal.tolist() == [False, False, True, True]


def test_ascii_render() -> None:
    env = GridWorld(["S.", ".G"], render_mode="ansi")
    env.reset(seed=0)
    env.step(2)
    assert env.render() == "S@\n.G"
    assert five_by_five().policy_ascii(np.full(25, 2)).splitlines()[1] == ">#>>>"


def test_invalid_layouts_are_rejected() -> None:
    with pytest.raises(ValueError):
        GridWorld(["S.", "."])
    with pytest.raises(ValueError):
        GridWorld(["..", ".G"])
    with pytest.raises(ValueError):
        GridWorld(["S?"])


def test_tabular_model_of_gymnasium_envs() -> None:
    fl = tabular_model(gym.make("FrozenLake-v1"))
    assert fl.P.shape == (16, 4, 16)
    assert fl.P[0, 0].tolist()[:5] == pytest.approx([2 / 3, 0, 0, 0, 1 / 3])
    assert np.flatnonzero(fl.success.sum(axis=(1, 2))).tolist() == [
        14
    ]  # only 14 borders G (11 is a hole)
    cliff = tabular_model(gym.make("CliffWalking-v1"))
    assert cliff.P.shape == (48, 4, 48)
    assert cliff.r[36, 1] == -100 and cliff.P[36, 1, 36] == 1.0  # off the cliff: back to start
    assert np.flatnonzero(cliff.terminal).tolist() == [47]
    assert cliff.initial[36] == 1.0
    with pytest.raises(TypeError):
        tabular_model(gym.make("CartPole-v1"))


def test_bandit_env_checker_and_drift() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        check_env(KArmedBandit([0.1, 0.5, 0.9], kind="bernoulli"), skip_render_check=True)
    env = KArmedBandit([0.0, 0.0], drift_std=0.1)
    env.reset(seed=0)
    for _ in range(50):
        env.step(0)
    assert not np.allclose(env.means, 0.0)
    env.reset(seed=0)
    assert np.allclose(env.means, 0.0)


def test_bandit_testbed_is_seeded_and_drifts() -> None:
    a = BanditTestbed.gaussian_testbed(n_runs=5, seed=3)
    b = BanditTestbed.gaussian_testbed(n_runs=5, seed=3)
    arms = np.zeros(5, dtype=int)
    assert np.array_equal(a.means, b.means) and np.array_equal(a.pull(arms), b.pull(arms))
    d = BanditTestbed.gaussian_testbed(n_runs=5, seed=3, drift_std=0.01)
    assert np.all(d.means == 0)
    d.pull(arms)
    assert np.all(d.means != 0)
    bern = BanditTestbed([0.25, 0.75], kind="bernoulli", n_runs=4000, seed=0)
    r = bern.pull(np.ones(4000, dtype=int))
    assert set(np.unique(r)) <= {0.0, 1.0} and r.mean() == pytest.approx(0.75, abs=0.03)
    assert bern.regret(np.zeros(4000, dtype=int))[0] == 0.5
