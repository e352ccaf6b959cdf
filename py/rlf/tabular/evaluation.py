"""Measuring policies: returns, exact finite-horizon success probabilities, Monte Carlo.

"How often does this policy reach the goal?" has an exact answer on a tabular
model.  Let ``u_h(s)`` be the probability of a *successful* termination (a
terminating move with positive reward, e.g. FrozenLake's goal) within ``h`` steps
from ``s``.  Then ``u_0 = 0`` and

    u_h(s) = sum_a pi(a|s) sum_s2 [ success(s, a, s2) + P_cont(s, a, s2) * u_{h-1}(s2) ]

-- policy evaluation over time steps instead of over sweeps (finite-horizon DP,
S&B section 4.1 with gamma = 1 and the goal reward as the only reward).  Taking a
max over actions instead of the pi-average gives the best achievable probability,
attained by a *time-dependent* policy.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from rlf.envs.model import TabularModel
from rlf.tabular.dp import policy_matrix

__all__ = [
    "FiniteHorizonResult",
    "MonteCarloResult",
    "discounted_return",
    "greedy_path",
    "monte_carlo_evaluate",
    "optimal_success_probability",
    "success_probability",
]


def discounted_return(rewards: Sequence[float] | np.ndarray, gamma: float) -> float:
    """The return G_0 = r_1 + gamma r_2 + gamma^2 r_3 + ... (S&B eq. 3.8).

    Computed backwards with ``g = r + gamma * g`` (S&B eq. 3.9), which is exact and
    needs no powers.

    Args:
        rewards: r_1, r_2, ..., r_T.
        gamma: discount factor.

    Returns:
        The discounted return as a float.

    Example:
        >>> round(discounted_return([2, 3, -1, 5], 0.9), 10)
        7.535
    """
    g = 0.0
    for r in reversed(list(rewards)):
        g = float(r) + gamma * g
    return g


def _start(model: TabularModel, start: int | np.ndarray | None) -> np.ndarray:
    if start is None:
        return model.initial
    if np.ndim(start) == 0:
        d = np.zeros(model.n_states)
        d[int(start)] = 1.0
        return d
    return np.asarray(start, dtype=float)


def success_probability(
    model: TabularModel,
    pi: np.ndarray,
    horizon: int = 100,
    start: int | np.ndarray | None = None,
) -> float:
    """Exact probability that ``pi`` ends the episode successfully within ``horizon`` steps.

    "Successfully" means a terminating move with a positive reward (the goal of
    FrozenLake / GridWorld).  With ``horizon=100`` this is exactly the success rate of
    ``gymnasium.make("FrozenLake-v1")``, whose TimeLimit truncates at 100 steps.

    Args:
        model: the tabular model.
        pi: (S,) deterministic or (S, A) stochastic policy.
        horizon: number of steps allowed.
        start: start state, start distribution, or None for ``model.initial``.

    Returns:
        The probability, a float in [0, 1].

    Example:
        >>> import gymnasium as gym
        >>> from rlf.envs import tabular_model
        >>> m = tabular_model(gym.make("FrozenLake-v1", is_slippery=False))
        >>> right_down = np.array([2, 2, 1, 0, 1, 0, 1, 0, 2, 2, 1, 0, 0, 2, 2, 0])
        >>> success_probability(m, right_down, horizon=6), success_probability(m, right_down, 5)
        (1.0, 0.0)
    """
    pm = policy_matrix(pi, model.n_actions)
    win = np.einsum("sa,sa->s", pm, model.success.sum(axis=2))  # succeed on the next move
    P_pi = np.einsum("sa,sat->st", pm, model.P_cont)
    u = np.zeros(model.n_states)
    for _ in range(horizon):
        u = win + P_pi @ u
    return float(_start(model, start) @ u)


@dataclass(frozen=True, eq=False)
class FiniteHorizonResult:
    """Best achievable success probability within a horizon (finite-horizon DP).

    Attributes:
        probability: best success probability from the start distribution.
        u: (horizon + 1, S) ``u[h, s]`` = best probability with h steps left.
        pi: (horizon, S) ``pi[h - 1, s]`` = an optimal action with h steps left
            (lowest index on ties).
    """

    probability: float
    u: np.ndarray
    pi: np.ndarray


def optimal_success_probability(
    model: TabularModel, horizon: int = 100, start: int | np.ndarray | None = None
) -> FiniteHorizonResult:
    """The highest success probability any policy (even time-dependent) reaches in ``horizon`` steps.

    Backward induction over the number of steps left (Bellman optimality with
    gamma = 1 on the finite horizon): the benchmark a learned stationary policy
    can at best match.

    Args:
        model: the tabular model.
        horizon: number of steps allowed.
        start: start state, start distribution, or None for ``model.initial``.

    Returns:
        A :class:`FiniteHorizonResult`.

    Example:
        >>> import gymnasium as gym
        >>> from rlf.envs import tabular_model
        >>> m = tabular_model(gym.make("FrozenLake-v1", is_slippery=False))
        >>> optimal_success_probability(m, horizon=6).probability
        1.0
    """
    win = model.success.sum(axis=2)  # (S, A)
    u = np.zeros((horizon + 1, model.n_states))
    pi = np.zeros((horizon, model.n_states), dtype=int)
    for h in range(1, horizon + 1):
        q = win + model.P_cont @ u[h - 1]
        best = q.max(axis=1)
        pi[h - 1] = np.argmax(q >= best[:, None] - 1e-12, axis=1)
        u[h] = best
    return FiniteHorizonResult(probability=float(_start(model, start) @ u[horizon]), u=u, pi=pi)


@dataclass(frozen=True, eq=False)
class MonteCarloResult:
    """Monte Carlo estimate of a policy's performance on a (gymnasium) env.

    Attributes:
        mean_return: average undiscounted episode return.
        std_return: standard deviation of the episode returns.
        success_rate: fraction of episodes that terminated with a positive last reward.
        returns: (n,) episode returns.
        discounted: (n,) discounted returns (with ``gamma``).
        lengths: (n,) episode lengths.
    """

    mean_return: float
    std_return: float
    success_rate: float
    returns: np.ndarray
    discounted: np.ndarray
    lengths: np.ndarray


def monte_carlo_evaluate(
    env: Any,
    pi: np.ndarray | Callable[[Any], int],
    n_episodes: int = 1000,
    gamma: float = 1.0,
    seed: int | None = None,
    max_steps_per_episode: int | None = None,
) -> MonteCarloResult:
    """Run ``pi`` for ``n_episodes`` on a Gymnasium env and average (S&B section 5.1).

    Args:
        env: any Gymnasium env; FrozenLake truncates by itself after 100 steps.
        pi: (S,) deterministic actions, (S, A) action probabilities, or a callable
            ``obs -> action``.
        n_episodes: number of episodes.
        gamma: discount for the ``discounted`` returns.
        seed: seeds the env (first reset) and the action sampler.
        max_steps_per_episode: extra safety cap for envs without a TimeLimit.

    Returns:
        A :class:`MonteCarloResult`.

    Example:
        >>> import gymnasium as gym
        >>> env = gym.make("FrozenLake-v1", is_slippery=False)
        >>> pi = np.array([2, 2, 1, 0, 1, 0, 1, 0, 2, 2, 1, 0, 0, 2, 2, 0])
        >>> monte_carlo_evaluate(env, pi, n_episodes=5, seed=0).success_rate
        1.0
    """
    rng = np.random.default_rng(seed)
    if callable(pi):
        act = pi
    else:
        table = np.asarray(pi)
        if table.ndim == 1:
            actions = table.astype(int).tolist()
            act = actions.__getitem__
        else:
            cum = np.cumsum(table, axis=1)

            def act(obs: Any) -> int:
                return int(
                    np.searchsorted(cum[int(obs)], rng.random() * cum[int(obs), -1], "right")
                )

    returns, discounted, lengths, wins = [], [], [], 0
    for episode in range(n_episodes):
        obs, _ = env.reset(seed=seed if episode == 0 else None)
        rewards: list[float] = []
        while True:
            obs, r, terminated, truncated, _ = env.step(act(obs))
            rewards.append(float(r))
            if terminated or truncated:
                break
            if max_steps_per_episode is not None and len(rewards) >= max_steps_per_episode:
                break
        wins += int(terminated and rewards[-1] > 0)
        returns.append(sum(rewards))
        discounted.append(discounted_return(rewards, gamma))
        lengths.append(len(rewards))
    ret = np.array(returns)
    return MonteCarloResult(
        mean_return=float(ret.mean()),
        std_return=float(ret.std()),
        success_rate=wins / n_episodes,
        returns=ret,
        discounted=np.array(discounted),
        lengths=np.array(lengths),
    )


def greedy_path(
    model: TabularModel, pi: np.ndarray, start: int | None = None, max_steps: int = 1000
) -> list[int]:
    """The states visited by ``pi`` when every move takes its *most likely* outcome.

    For deterministic environments (CliffWalking, non-slippery grids) this is the
    path the policy actually walks.  Stops at a terminal state, after ``max_steps``
    moves, or when a state repeats (the policy loops).

    Args:
        model: the tabular model.
        pi: (S,) deterministic or (S, A) policy (argmax action is followed).
        start: start state (default: most likely initial state).
        max_steps: cap on the path length.

    Returns:
        The list of visited states, start included.

    Example:
        >>> from rlf.envs import tabular_model, corridor
        >>> greedy_path(tabular_model(corridor(3)), np.array([2, 2, 2, 2]))
        [0, 1, 2, 3]
    """
    pi = np.asarray(pi)
    actions = pi.argmax(axis=1) if pi.ndim == 2 else pi.astype(int)
    s = int(np.argmax(model.initial)) if start is None else int(start)
    path, seen = [s], {s}
    for _ in range(max_steps):
        a = int(actions[s])
        s2 = int(np.argmax(model.P[s, a]))
        path.append(s2)
        if model.done[s, a, s2] >= 0.5 or s2 in seen:
            break
        seen.add(s2)
        s = s2
    return path
