"""Claims of the deep-RL lessons (04d, 04e, 04f, 06b, 06c: batch C) stated in prose but not
printed by the lessons' own cells (they need budgets too long for the browser).

Each test names the lesson sentence it backs. All runs are seeded CPython runs of the public
``rlf`` API, so they are deterministic.
"""

from __future__ import annotations

import pytest

from rlf.agents import train

SEEDS = [0, 1, 2]


def _best_mean(res, window=100):
    r = res.episode_returns
    if len(r) < window:
        return 0.0
    return max(sum(r[i - window:i]) / window for i in range(window, len(r) + 1))


# ── 06c / 04e: full-budget REINFORCE ──────────────────────────────────────────
@pytest.mark.slow
@pytest.mark.parametrize("seed", SEEDS)
def test_reinforce_normalised_solves_within_200k(seed):
    """06c: "reaches a 100-episode mean of 475 on each of seeds 0, 1 and 2 within 200,000 steps"."""
    res = train("reinforce", seed=seed)
    assert res.steps_to_threshold is not None and res.steps_to_threshold <= 200_000, res.steps_to_threshold


@pytest.mark.slow
@pytest.mark.parametrize("seed", SEEDS)
def test_reinforce_learned_baseline_solves_within_160k(seed):
    """06c: "475 reached within 160,000 steps on seeds 0, 1 and 2" with baseline=True, normalize=False."""
    res = train("reinforce", seed=seed, baseline=True, normalize=False)
    assert res.steps_to_threshold is not None and res.steps_to_threshold <= 160_000, res.steps_to_threshold


# ── 04e / 04f: full-budget A2C and PPO ────────────────────────────────────────
@pytest.mark.slow
@pytest.mark.parametrize("seed", SEEDS)
def test_a2c_solves_within_150k(seed):
    """04e: A2C reaches 475 within 150,000 steps on seeds 0-2."""
    res = train("a2c", seed=seed)
    assert res.steps_to_threshold is not None and res.steps_to_threshold <= 150_000, res.steps_to_threshold


@pytest.mark.slow
@pytest.mark.parametrize("seed", SEEDS)
def test_ppo_solves_within_100k(seed):
    """04f: PPO reaches 475 within 100,000 steps on seeds 0-2."""
    res = train("ppo", seed=seed)
    assert res.steps_to_threshold is not None and res.steps_to_threshold <= 100_000, res.steps_to_threshold


# ── 06b: which of the chapter's listed bugs matter ───────────────────────────
BUG_BUDGET = 15_000


@pytest.fixture(scope="module")
def dqn_bug_runs():
    runs = {
        "correct": {},
        "online_target": {"bug": "online_target"},
        "no_zero_grad": {"bug": "no_zero_grad"},
        "online_and_through": {"bug": "online_target,grad_through_target"},
    }
    return {k: train("dqn", total_steps=BUG_BUDGET, seed=0, threshold=None, **v) for k, v in runs.items()}


@pytest.mark.slow
def test_online_target_alone_stops_learning(dqn_bug_runs):
    """06b: "the online-network target alone is enough to stop learning"."""
    assert _best_mean(dqn_bug_runs["online_target"]) < 30
    assert dqn_bug_runs["correct"].mean_last(100) > 80


@pytest.mark.slow
def test_missing_zero_grad_only_slows(dqn_bug_runs):
    """06b: "the missing zero_grad alone only slows it down"."""
    slow, good = dqn_bug_runs["no_zero_grad"].mean_last(100), dqn_bug_runs["correct"].mean_last(100)
    assert 50 < slow < good, (slow, good)


@pytest.mark.slow
def test_online_target_with_gradient_through_it_learns(dqn_bug_runs):
    """06b: "the online-target bug together with the missing no_grad learns again"."""
    assert dqn_bug_runs["online_and_through"].mean_last(100) > 80
