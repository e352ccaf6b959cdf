"""Bandit agents on Bernoulli arms and the 10-armed Gaussian testbed (S&B chapter 2)."""

from __future__ import annotations

import numpy as np
import pytest

from rlf.bandits import (
    UCB1,
    BanditTestbed,
    BoltzmannBandit,
    EpsilonGreedyBandit,
    ThompsonBernoulli,
    ThompsonGaussian,
    compare_agents,
    fit_log_regret,
    run_testbed,
)

ARMS = [0.1, 0.3, 0.7, 0.2, 0.5]  # the chapter's interview problem; arm 2 is best


def test_ucb1_finds_arm_2_with_logarithmic_regret() -> None:
    tb = BanditTestbed(ARMS, kind="bernoulli", n_runs=200, seed=1)
    res = run_testbed(UCB1(), tb, 10_000, seed=1)
    # Every run pulls arm 2 the most, by far.
    assert np.all(res.counts.argmax(axis=1) == 2)
    assert res.counts[:, 2].mean() > 0.9 * 10_000
    # Sublinear regret: 10x more pulls -> ~2x more regret (linear would be 10x).
    r1k, r10k = res.regret[999], res.regret[9_999]
    assert r10k / r1k < 3.0
    # Logarithmic: regret(t) = a + b ln t fits almost perfectly from t = 100 on ...
    a, b, r2 = fit_log_regret(res.regret, start=100)
    assert r2 > 0.99 and 0 < b < 60
    # ... and far better than a straight line in t would.
    t = np.arange(100, 10_001)
    lin = np.polyfit(t, res.regret[99:], 1)
    resid_lin = res.regret[99:] - np.polyval(lin, t)
    resid_log = res.regret[99:] - (a + b * np.log(t))
    assert (resid_log**2).sum() < 0.2 * (resid_lin**2).sum()


def test_thompson_and_ucb_beat_epsilon_greedy_on_the_testbed() -> None:
    agents = [EpsilonGreedyBandit(0.1), UCB1(c=2.0), ThompsonGaussian()]
    out = compare_agents(
        agents, lambda s: BanditTestbed.gaussian_testbed(n_runs=100, seed=s), 10_000, seed=0
    )
    eps, ucb, ts = (out[a.name].regret[-1] for a in agents)
    assert ucb < 0.5 * eps and ts < 0.5 * eps
    assert ts < ucb  # measured: ~110 vs ~280 vs ~1600 with 200 runs
    assert out["Thompson(Gaussian)"].optimal_action[-1000:].mean() > 0.95


def test_thompson_bernoulli_beats_epsilon_greedy_on_the_chapter_arms() -> None:
    res = {
        name: run_testbed(
            agent, BanditTestbed(ARMS, kind="bernoulli", n_runs=100, seed=2), 3000, seed=2
        )
        for name, agent in [("ts", ThompsonBernoulli()), ("eps", EpsilonGreedyBandit(0.1))]
    }
    assert res["ts"].regret[-1] < 0.5 * res["eps"].regret[-1]
    assert np.all(res["ts"].counts.argmax(axis=1) == 2)


def test_constant_step_size_tracks_a_drifting_bandit() -> None:
    """S&B Exercise 2.5: sample averages lag behind drifting means; alpha = 0.1 keeps up."""
    make = lambda s: BanditTestbed.gaussian_testbed(n_runs=200, seed=s, drift_std=0.01)
    out = compare_agents(
        [EpsilonGreedyBandit(0.1), EpsilonGreedyBandit(0.1, alpha=0.1)], make, 3000, seed=0
    )
    sample_avg, constant = out.values()
    assert constant.optimal_action[-500:].mean() > sample_avg.optimal_action[-500:].mean() + 0.05


def test_boltzmann_learns_and_temperature_controls_greediness() -> None:
    tb = lambda: BanditTestbed(ARMS, kind="bernoulli", n_runs=100, seed=4)
    cold = run_testbed(BoltzmannBandit(tau=0.05), tb(), 2000, seed=4)
    hot = run_testbed(BoltzmannBandit(tau=10.0), tb(), 2000, seed=4)
    # Measured 0.58: a cold softmax over sample averages can lock onto a wrong arm
    # whose first rewards were lucky (no optimism, no bonus) -- S&B section 2.8's caveat.
    assert cold.optimal_action[-200:].mean() > hot.optimal_action[-200:].mean() + 0.25
    assert hot.optimal_action[-200:].mean() == pytest.approx(0.2, abs=0.05)  # ~uniform


@pytest.mark.parametrize(
    "make_agent",
    [
        lambda: EpsilonGreedyBandit(0.1),
        lambda: UCB1(),
        lambda: BoltzmannBandit(0.2),
        lambda: ThompsonBernoulli(),
        lambda: ThompsonGaussian(),
    ],
)
def test_same_seed_same_result(make_agent) -> None:
    def run(seed):
        return run_testbed(
            make_agent(), BanditTestbed(ARMS, "bernoulli", n_runs=20, seed=seed), 300, seed=seed
        )

    a, b, c = run(7), run(7), run(8)
    assert np.array_equal(a.regret, b.regret) and np.array_equal(a.counts, b.counts)
    assert not np.array_equal(a.counts, c.counts)


def test_curves_are_consistent() -> None:
    tb = BanditTestbed(ARMS, kind="bernoulli", n_runs=50, seed=0)
    res = run_testbed(EpsilonGreedyBandit(0.2), tb, 500, seed=0)
    assert res.regret.shape == res.average_reward.shape == res.optimal_action.shape == (500,)
    assert np.all(np.diff(res.regret) >= 0)
    assert res.final_regret.mean() == pytest.approx(res.regret[-1])
    assert res.counts.sum() == 50 * 500
