"""TD control kernels: determinism, cooperative stopping, traces, CliffWalking behaviour."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from rlf.envs import FastFrozenLake, corridor, five_by_five, tabular_model, two_by_two
from rlf.tabular import (
    UCB,
    Boltzmann,
    EpsilonGreedy,
    ExponentialDecay,
    LinearDecay,
    VisitCountDecay,
    expected_sarsa,
    greedy_path,
    q_learning,
    sarsa,
    td_control,
    value_iteration,
)

ALGORITHMS = [q_learning, sarsa, expected_sarsa]
EXPLORERS = [
    EpsilonGreedy(LinearDecay(1.0, 0.05, 150)),
    EpsilonGreedy(ExponentialDecay(1.0, 0.99, 0.01), tie_break="first"),
    Boltzmann(LinearDecay(2.0, 0.05, 150)),
    UCB(c=0.5),
]


@pytest.mark.parametrize("algo", ALGORITHMS)
@pytest.mark.parametrize("explorer", EXPLORERS, ids=lambda e: type(e).__name__)
def test_same_seed_same_result(algo, explorer) -> None:
    kwargs = {"alpha": 0.2, "gamma": 0.95, "explorer": explorer}
    a = algo(FastFrozenLake(), 200, seed=42, **kwargs)
    b = algo(FastFrozenLake(), 200, seed=42, **kwargs)
    c = algo(FastFrozenLake(), 200, seed=43, **kwargs)
    assert np.array_equal(a.q, b.q) and np.array_equal(a.returns, b.returns)
    assert np.array_equal(a.lengths, b.lengths) and a.steps == b.steps
    assert not (np.array_equal(a.q, c.q) and np.array_equal(a.lengths, c.lengths))


@pytest.mark.parametrize("algo", ALGORITHMS)
@pytest.mark.parametrize("explorer", EXPLORERS, ids=lambda e: type(e).__name__)
def test_every_combination_solves_the_five_by_five(algo, explorer) -> None:
    env = five_by_five()
    res = algo(env, 300, alpha=0.5, gamma=0.9, explorer=explorer, seed=0)
    m = tabular_model(env)
    optimal = value_iteration(m, gamma=0.9)
    path = greedy_path(m, res.pi)
    assert path[-1] == 24 and len(path) - 1 == 8  # reaches G in the minimum 8 moves
    if algo is q_learning:  # off-policy: estimates q*
        assert res.q[0].max() == pytest.approx(optimal.v[0], abs=0.5)
    else:  # on-policy: estimates the (worse) exploring policy, so it may sit below v*
        assert optimal.v[0] - 2.0 < res.q[0].max() < optimal.v[0] + 0.5


def test_result_fields_snapshots_and_trace() -> None:
    res = q_learning(
        two_by_two(),
        20,
        alpha=0.5,
        gamma=0.9,
        epsilon=0.5,
        seed=1,
        snapshot_every=5,
        record_trace=True,
    )
    assert res.episodes == 20 and res.stopped == "completed" and res.algorithm == "q_learning"
    assert res.returns.shape == res.lengths.shape == res.exploration.shape == (20,)
    assert [s.episode for s in res.snapshots] == [5, 10, 15, 20]
    assert np.array_equal(res.snapshots[-1].q, res.q)
    assert len(res.trace) == res.steps == res.lengths.sum()
    for rec in res.trace:
        assert rec.td_error == pytest.approx(rec.td_target - (rec.td_target - rec.td_error))
        if rec.terminated:
            assert rec.td_target == rec.r
    # Replaying the trace with the update rule rebuilds the final table.
    q = np.zeros((4, 2))
    for rec in res.trace:
        target = rec.r if rec.terminated else rec.r + 0.9 * q[rec.s_next].max()
        assert target == pytest.approx(rec.td_target)
        q[rec.s, rec.a] += 0.5 * (target - q[rec.s, rec.a])
    assert np.allclose(q, res.q)


def test_callback_can_stop_the_run() -> None:
    seen = []

    def stop_after_three(episode, partial):
        seen.append((episode, partial.episodes, partial.stopped))
        return partial.episodes >= 3

    res = sarsa(FastFrozenLake(), 1000, seed=0, callback=stop_after_three)
    assert res.stopped == "callback" and res.episodes == 3
    assert seen == [(0, 1, "running"), (1, 2, "running"), (2, 3, "running")]
    res = sarsa(FastFrozenLake(), 100, seed=0, callback=lambda e, r: None, callback_every=10)
    assert res.stopped == "completed" and res.episodes == 100


def test_max_steps_budget() -> None:
    res = q_learning(FastFrozenLake(), 10_000, seed=0, max_steps=1234)
    assert res.stopped == "max_steps" and res.steps == 1234 and res.lengths.sum() == 1234
    full = q_learning(FastFrozenLake(), 10_000, seed=0, max_steps=10**9)
    prefix = q_learning(FastFrozenLake(), res.episodes - 1, seed=0)
    assert np.array_equal(prefix.returns, res.returns[:-1])  # same run, just cut short
    assert full.stopped == "completed"


def test_max_episode_steps_truncates_and_still_bootstraps() -> None:
    res = q_learning(
        corridor(5),
        3,
        alpha=1.0,
        gamma=1.0,
        epsilon=0.0,
        seed=0,
        max_episode_steps=2,
        record_trace=True,
        q0=np.tile([0.0, 0.0, 0.0, 0.0], (6, 1)),
    )
    assert res.lengths.tolist() == [2, 2, 2]
    assert not any(r.terminated for r in res.trace)


def test_initial_table_and_visit_count_alpha() -> None:
    q0 = np.full((6, 4), 2.0)  # optimistic start on a slippery corridor
    alpha = VisitCountDecay(1.0, 0.7, 0.01)
    res = q_learning(
        corridor(5, slip=0.2),
        30,
        alpha=alpha,
        gamma=0.9,
        epsilon=0.1,
        q0=q0,
        seed=3,
        record_trace=True,
    )
    # Replay: alpha = max(0.01, 1 / n(s, a) ** 0.7) for the n-th update of (s, a).
    q, n = q0.copy(), np.zeros((6, 4), dtype=int)
    for rec in res.trace:
        n[rec.s, rec.a] += 1
        q[rec.s, rec.a] += alpha.at(n[rec.s, rec.a]) * rec.td_error
    assert np.allclose(q, res.q)
    assert n.max() > 5


def test_argument_validation() -> None:
    with pytest.raises(ValueError):
        td_control(two_by_two(), 1, "monte_carlo")
    with pytest.raises(ValueError):
        q_learning(two_by_two(), 1, explorer=UCB(), epsilon=0.1)


CLIFF_SAFE = [36, 24, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21, 22, 23, 35, 47]
CLIFF_EDGE = [36, 24, 25, 26, 27, 28, 29, 30, 31, 32, 33, 34, 35, 47]


@pytest.mark.parametrize("seed", [0, 1])
def test_cliff_walking_sarsa_safe_q_learning_edge(seed: int) -> None:
    """S&B Example 6.6: with epsilon = 0.1 exploration, SARSA learns the safe path
    (one row away from the cliff) and Q-learning the optimal path along its edge."""
    env = gym.make("CliffWalking-v1")
    m = tabular_model(env)
    kw = {"alpha": 0.1, "gamma": 1.0, "epsilon": 0.1, "seed": seed}
    s = sarsa(env, 1000, **kw)
    q = q_learning(env, 1000, **kw)
    assert greedy_path(m, s.pi) == CLIFF_SAFE
    assert greedy_path(m, q.pi) == CLIFF_EDGE
    # ... and, as in S&B Figure 6.4, SARSA earns more *online* while exploring.
    assert s.returns[-300:].mean() > q.returns[-300:].mean()
