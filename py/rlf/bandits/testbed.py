"""Testbed experiments: average many independent bandit runs (S&B 2nd ed., section 2.3).

``run_testbed`` plays one agent on ``n_runs`` problems at once (numpy rows) and
returns per-step curves averaged over runs: reward, fraction of optimal actions
and cumulative (pseudo-)regret ``sum_t [max_a mu(a) - mu(A_t)]``.
``compare_agents`` gives every agent the *same* problems (same testbed seed).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from rlf.bandits.agents import BanditAgent
from rlf.envs.bandit import BanditTestbed

__all__ = ["TestbedResult", "compare_agents", "fit_log_regret", "run_testbed"]


@dataclass(frozen=True, eq=False)
class TestbedResult:
    """Curves averaged over runs.

    Attributes:
        name: the agent's name.
        average_reward: (T,) mean reward at every step.
        optimal_action: (T,) fraction of runs that pulled an optimal arm.
        regret: (T,) mean cumulative pseudo-regret after every step.
        final_regret: (n_runs,) cumulative regret of every run at the end.
        counts: (n_runs, k) pulls of every arm in every run.
        n_runs: number of runs.
        n_steps: number of steps T.
    """

    name: str
    average_reward: np.ndarray
    optimal_action: np.ndarray
    regret: np.ndarray
    final_regret: np.ndarray = field(repr=False)
    counts: np.ndarray = field(repr=False)
    n_runs: int = 0
    n_steps: int = 0


def run_testbed(
    agent: BanditAgent,
    testbed: BanditTestbed,
    n_steps: int,
    seed: int | None = None,
) -> TestbedResult:
    """Play ``agent`` on every run of ``testbed`` for ``n_steps`` rounds.

    Args:
        agent: a bandit agent (it is reset here).
        testbed: the problems (its own Generator draws rewards and drift).
        n_steps: rounds per run.
        seed: seeds the agent's Generator.

    Returns:
        A :class:`TestbedResult`.

    Example:
        >>> from rlf.bandits import UCB1
        >>> tb = BanditTestbed([0.2, 0.8], kind="bernoulli", n_runs=50, seed=0)
        >>> res = run_testbed(UCB1(), tb, 200, seed=0)
        >>> bool(res.optimal_action[-20:].mean() > 0.8), res.regret.shape
        (True, (200,))
    """
    agent.reset(testbed.k, testbed.n_runs, np.random.default_rng(seed))
    rewards = np.empty(n_steps)
    optimal = np.empty(n_steps)
    regret_step = np.empty(n_steps)
    run_regret = np.zeros(testbed.n_runs)
    rows = np.arange(testbed.n_runs)
    for t in range(n_steps):
        arms = agent.select()
        mu = testbed.means[rows, arms]
        best = testbed.means.max(axis=1)
        gap = best - mu
        optimal[t] = np.mean(gap <= 0.0)
        regret_step[t] = gap.mean()
        run_regret += gap
        r = testbed.pull(arms)  # may drift the means afterwards
        rewards[t] = r.mean()
        agent.update(arms, r)
    return TestbedResult(
        name=agent.name,
        average_reward=rewards,
        optimal_action=optimal,
        regret=np.cumsum(regret_step),
        final_regret=run_regret,
        counts=agent.n.copy(),
        n_runs=testbed.n_runs,
        n_steps=n_steps,
    )


def compare_agents(
    agents: Sequence[BanditAgent],
    make_testbed: Callable[[int | None], BanditTestbed],
    n_steps: int,
    seed: int | None = 0,
) -> dict[str, TestbedResult]:
    """Run several agents on identical problems (``make_testbed(seed)`` for each).

    Args:
        agents: the agents.
        make_testbed: ``seed -> BanditTestbed``, e.g.
            ``lambda s: BanditTestbed.gaussian_testbed(n_runs=200, seed=s)``.
        n_steps: rounds per run.
        seed: testbed seed; agent ``i`` is seeded with ``[seed, i]`` via SeedSequence.

    Returns:
        ``{agent.name: TestbedResult}`` in input order (a repeated name gets ``#i``).

    Example:
        >>> from rlf.bandits import EpsilonGreedyBandit, UCB1
        >>> out = compare_agents([EpsilonGreedyBandit(0.1), UCB1(2.0)],
        ...     lambda s: BanditTestbed.gaussian_testbed(n_runs=20, seed=s), 100)
        >>> list(out)
        ['eps-greedy(eps=0.1)', 'UCB1(c=2)']
    """
    results: dict[str, TestbedResult] = {}
    for i, agent in enumerate(agents):
        agent_seed = (
            None if seed is None else int(np.random.SeedSequence([seed, i]).generate_state(1)[0])
        )
        name = agent.name if agent.name not in results else f"{agent.name}#{i}"
        results[name] = run_testbed(agent, make_testbed(seed), n_steps, seed=agent_seed)
    return results


def fit_log_regret(regret: np.ndarray, start: int = 10) -> tuple[float, float, float]:
    """Least-squares fit ``regret(t) ~ a + b * ln t`` from step ``start`` on.

    Logarithmic regret (the Lai-Robbins rate, reached by UCB1 and Thompson sampling)
    shows up as a good fit (R^2 near 1) with a modest slope b.

    Args:
        regret: (T,) cumulative regret curve.
        start: first step (1-based) to include; the first pulls are transient.

    Returns:
        ``(a, b, r_squared)``.

    Example:
        >>> t = np.arange(1, 1001)
        >>> a, b, r2 = fit_log_regret(3.0 + 2.0 * np.log(t))
        >>> round(a, 6), round(b, 6), round(r2, 6)
        (3.0, 2.0, 1.0)
    """
    t = np.arange(1, len(regret) + 1, dtype=float)[start - 1 :]
    y = np.asarray(regret, dtype=float)[start - 1 :]
    X = np.column_stack([np.ones_like(t), np.log(t)])
    coef, *_ = np.linalg.lstsq(X, y, rcond=None)
    resid = y - X @ coef
    ss_tot = float(((y - y.mean()) ** 2).sum())
    r2 = 1.0 - float((resid**2).sum()) / ss_tot if ss_tot > 0 else 1.0
    return float(coef[0]), float(coef[1]), r2
