"""Dynamic programming kernels on FrozenLake, CliffWalking and the GridWorld presets."""

from __future__ import annotations

import itertools

import gymnasium as gym
import numpy as np
import pytest

from rlf.envs import corridor, five_by_five, tabular_model, two_by_two
from rlf.tabular import (
    bellman_expectation_backup,
    greedy_policy,
    monte_carlo_evaluate,
    optimal_success_probability,
    policy_evaluation,
    policy_evaluation_exact,
    policy_iteration,
    q_from_v,
    success_probability,
    value_iteration,
)


@pytest.fixture(scope="module")
def frozen():
    return tabular_model(gym.make("FrozenLake-v1"))


def test_value_iteration_frozen_lake_success_is_optimal(frozen) -> None:
    """VI's greedy policy vs the best finite-horizon success probability within 100 steps."""
    res = value_iteration(frozen, gamma=0.99, theta=1e-12)
    p_vi = success_probability(frozen, res.pi, horizon=100)
    best = optimal_success_probability(frozen, horizon=100)
    # The best achievable uses a time-dependent policy (gamble near the deadline):
    assert best.probability == pytest.approx(0.74419, abs=5e-5)
    # The stationary greedy policy gets within 0.005 of it ...
    assert p_vi == pytest.approx(0.74016, abs=5e-5)
    assert best.probability - 0.005 < p_vi <= best.probability
    # ... and no single-state change of action improves it (it is the best stationary one
    # among its neighbours), ...
    for s, a in itertools.product(range(16), range(4)):
        pi = res.pi.copy()
        pi[s] = a
        assert success_probability(frozen, pi, 100) <= p_vi + 1e-12
    # ... and with many steps left the time-dependent optimum acts exactly like it.
    nonterminal = ~frozen.terminal
    assert np.array_equal(best.pi[-1][nonterminal], res.pi[nonterminal])
    # Without a step limit the greedy policy achieves VI's gamma=1 value exactly.
    undiscounted = value_iteration(frozen, gamma=1.0, theta=1e-13)
    assert np.array_equal(undiscounted.pi, res.pi)
    p_inf = success_probability(frozen, res.pi, horizon=20_000)
    assert p_inf == pytest.approx(undiscounted.v[0], abs=1e-9)
    assert p_inf == pytest.approx(0.82353, abs=5e-5)


def test_exact_success_probability_matches_monte_carlo(frozen) -> None:
    pi = value_iteration(frozen, gamma=0.99).pi
    exact = success_probability(frozen, pi, 100)
    mc = monte_carlo_evaluate(gym.make("FrozenLake-v1"), pi, n_episodes=3000, seed=0)
    assert mc.success_rate == pytest.approx(exact, abs=3 * np.sqrt(exact * (1 - exact) / 3000))


def test_policy_iteration_agrees_with_value_iteration(frozen) -> None:
    vi = value_iteration(frozen, gamma=0.99, theta=1e-12)
    for evaluation in ("exact", "iterative"):
        pi_res = policy_iteration(frozen, gamma=0.99, evaluation=evaluation, theta=1e-12)
        assert pi_res.stable
        assert np.array_equal(pi_res.pi, vi.pi)
        assert np.allclose(pi_res.v, vi.v, atol=1e-8)
        assert len(pi_res.policies) == pi_res.iterations
    assert policy_iteration(frozen, gamma=0.99).iterations < 10


def test_iterative_and_exact_evaluation_agree(frozen) -> None:
    rng = np.random.default_rng(0)
    pi = rng.dirichlet(np.ones(4), size=16)  # a random stochastic policy
    exact = policy_evaluation_exact(frozen, pi, gamma=0.9)
    sync = policy_evaluation(frozen, pi, gamma=0.9, theta=1e-12)
    gauss_seidel = policy_evaluation(frozen, pi, gamma=0.9, theta=1e-12, in_place=True)
    assert sync.converged and gauss_seidel.converged
    assert np.allclose(sync.v, exact, atol=1e-10) and np.allclose(gauss_seidel.v, exact, atol=1e-10)
    assert gauss_seidel.sweeps < sync.sweeps
    # The fixed point really is a fixed point of the Bellman expectation operator.
    assert np.allclose(bellman_expectation_backup(frozen, exact, pi, 0.9), exact, atol=1e-12)


def test_traces_for_visualisers() -> None:
    m = tabular_model(corridor(3))
    res = value_iteration(m, gamma=0.9, trace=True)
    assert len(res.trace) == res.sweeps + 1 and np.all(res.trace[0] == 0)
    assert res.deltas[-1] < 1e-10 and len(res.deltas) == res.sweeps
    # Value information travels one cell per sweep from the goal.
    assert res.trace[1].tolist() == [-1.0, -1.0, 10.0, 0.0]
    ev = policy_evaluation(m, np.array([2, 2, 2, 2]), gamma=0.9, trace=True)
    assert np.allclose(ev.trace[-1], ev.v)


def test_greedy_ties_are_deterministic() -> None:
    q = np.array([[1.0, 1.0, 0.0], [0.0, 2.0, 2.0 - 1e-12], [-1.0, -1.0, -1.0]])
    assert greedy_policy(q).tolist() == [0, 1, 0]
    m = tabular_model(gym.make("FrozenLake-v1"))
    v = value_iteration(m, gamma=0.99, theta=1e-12).v
    q = q_from_v(m, v, 0.99)
    assert greedy_policy(q)[6] == 0  # LEFT and RIGHT tie exactly in state 6: lowest wins
    assert q[6, 0] == pytest.approx(q[6, 2], abs=1e-12)


def test_gridworld_presets_value_iteration() -> None:
    two = value_iteration(tabular_model(two_by_two()), gamma=0.9)
    assert two.v.round(10).tolist() == [0.86, 1.0, 0.0, 0.0]
    five = value_iteration(tabular_model(five_by_five()), gamma=0.9)
    # From the start the goal is 8 moves away on a clear path: -1 * (1 + ... + 0.9^6) + 0.9^7 * 10.
    expected = -sum(0.9**t for t in range(7)) + 0.9**7 * 10
    assert five.v[0] == pytest.approx(expected, abs=1e-9)
    slippery = value_iteration(tabular_model(five_by_five(slip=0.2)), gamma=0.9)
    assert slippery.v[0] < five.v[0]


def test_cliff_walking_dp_path() -> None:
    m = tabular_model(gym.make("CliffWalking-v1"))
    res = value_iteration(m, gamma=1.0)
    assert res.v[36] == pytest.approx(-13.0)  # 13 steps along the cliff edge
