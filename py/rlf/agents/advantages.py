"""Returns and advantages with Gymnasium's terminated/truncated semantics.

All functions take explicit ``terminated`` and ``truncated`` (or ``dones``) flags, so the two
kinds of episode end can never be confused:

* after ``terminated`` the next-state value is 0: no bootstrap;
* after ``truncated`` the return is completed with the value of the true final observation.
"""

from __future__ import annotations

import numpy as np

__all__ = ["compute_gae", "td_errors"]


def td_errors(
    rewards: np.ndarray, values: np.ndarray, next_values: np.ndarray, terminated: np.ndarray, gamma: float
) -> np.ndarray:
    """One-step TD errors ``delta_t = r_t + gamma * (1 - terminated_t) * V(s_{t+1}) - V(s_t)``.

    ``next_values`` must be the value of the *true* next observation (for a truncated step,
    the final observation of the episode, not the reset observation).

    Example:
        >>> td_errors(np.ones(2), np.zeros(2), np.full(2, 10.0), np.array([0.0, 1.0]), 0.9).tolist()
        [10.0, 1.0]
    """
    return rewards + gamma * (1.0 - terminated) * next_values - values


def compute_gae(
    rewards: np.ndarray,
    values: np.ndarray,
    next_values: np.ndarray,
    terminated: np.ndarray,
    dones: np.ndarray,
    gamma: float,
    lam: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Generalised advantage estimation (Schulman et al. 2016) over a ``(T, N)`` rollout.

    ``A_t = delta_t + gamma * lam * (1 - done_t) * A_{t+1}``, where ``done_t`` is
    ``terminated or truncated`` (the trace never crosses into the next episode) while
    ``delta_t`` only zeroes the bootstrap on ``terminated``. ``lam=0`` gives the TD error,
    ``lam=1`` the Monte-Carlo return (bootstrapped at truncation and at the rollout's end).

    Args:
        rewards, values, next_values, terminated, dones: arrays of shape ``(T, N)`` (or ``(T,)``).
        gamma: discount.
        lam: GAE lambda.

    Returns:
        ``(advantages, returns)`` with ``returns = advantages + values`` (the critic's targets).

    Example:
        >>> r = np.ones(3); v = np.zeros(3); nv = np.array([0.0, 0.0, 5.0])
        >>> adv, ret = compute_gae(r, v, nv, np.zeros(3), np.array([0, 0, 1.0]), 1.0, 1.0)
        >>> adv.tolist()          # truncated at the end: bootstrap V(s_3) = 5
        [8.0, 7.0, 6.0]
    """
    delta = td_errors(rewards, values, next_values, terminated, gamma)
    adv = np.zeros_like(delta)
    last = np.zeros_like(delta[0])
    for t in range(len(delta) - 1, -1, -1):
        last = delta[t] + gamma * lam * (1.0 - dones[t]) * last
        adv[t] = last
    return adv, adv + values
