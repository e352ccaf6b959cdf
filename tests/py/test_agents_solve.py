"""Each agent solves CartPole-v1 (mean of the last 100 training returns >= 475) on 3/3 seeds.

Budgets are the configs' ``total_steps``. Measured on CPython 3.11, one core (see the report
in the commit history / bench/deep_bench.py for steps and seconds per seed).
"""

from dataclasses import replace

import pytest

from rlf.agents import A2CConfig, DQNConfig, PPOConfig, ReinforceConfig, train_a2c, train_dqn, train_ppo, train_reinforce
from rlf.agents.dqn import DQN_CARTPOLE
from rlf.agents.ppo import PPO_CARTPOLE

SEEDS = [0, 1, 2]



def _solved(res):
    return res.steps_to_threshold is not None and res.mean_last(100) >= 475


@pytest.mark.slow
@pytest.mark.parametrize("seed", SEEDS)
def test_ppo_solves_cartpole(seed):
    res = train_ppo(PPOConfig(seed=seed))  # budget 150k steps
    assert _solved(res), (res.steps, res.mean_last())


@pytest.mark.slow
@pytest.mark.parametrize("seed", SEEDS)
def test_ppo_browser_preset_solves_cartpole(seed):
    res = train_ppo(replace(PPO_CARTPOLE, seed=seed))  # solved at 132k, 79k, 100k
    assert _solved(res), (res.steps, res.mean_last())
    assert res.steps_to_threshold <= 140_000  # lessons/04f-ppo-rlhf.md states this bound


@pytest.mark.slow
@pytest.mark.parametrize("seed", SEEDS)
def test_a2c_solves_cartpole(seed):
    res = train_a2c(A2CConfig(seed=seed))  # budget 200k steps
    assert _solved(res), (res.steps, res.mean_last())


@pytest.mark.slow
@pytest.mark.parametrize("seed", SEEDS)
def test_reinforce_solves_cartpole(seed):
    res = train_reinforce(ReinforceConfig(seed=seed))  # budget 300k steps, normalised returns
    assert _solved(res), (res.steps, res.mean_last())


@pytest.mark.slow
def test_reinforce_with_value_baseline_solves_cartpole():
    res = train_reinforce(ReinforceConfig(seed=0, baseline=True, learning_rate=5e-3, gamma=0.995, episodes_per_update=4, hidden=(64,)))
    assert _solved(res), (res.steps, res.mean_last())


@pytest.mark.slow
@pytest.mark.parametrize("seed", SEEDS)
def test_dqn_solves_cartpole(seed):
    res = train_dqn(replace(DQN_CARTPOLE, seed=seed))  # budget 400k steps; solved at 108k, 190k, 195k
    assert _solved(res), (res.steps, res.mean_last())


def _best_mean100(res):
    r = res.episode_returns
    return max(sum(r[i - 100:i]) / 100 for i in range(100, len(r) + 1)) if len(r) >= 100 else 0.0


@pytest.mark.slow
def test_chapter_find_the_bug_dqn_fails_where_correct_learns():
    """The textbook's buggy DQN (online-net target, gradient through it, no zero_grad) stays at
    random-policy level while the correct DQN with the same budget learns."""
    budget = 50_000
    good = train_dqn(DQNConfig(seed=0, total_steps=budget, threshold=None))
    bad = train_dqn(DQNConfig(seed=0, total_steps=budget, threshold=None, bug="chapter", loss="mse", max_grad_norm=None))
    assert _best_mean100(good) >= 100, _best_mean100(good)
    assert _best_mean100(bad) < 30, _best_mean100(bad)
