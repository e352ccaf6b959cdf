"""On-policy rollout collection shared by A2C and PPO."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..nn import Categorical, Module
from .common import EnvPool, Monitor

__all__ = ["Rollout", "collect_rollout"]


@dataclass
class Rollout:
    """``n_steps`` x ``num_envs`` transitions; ``next_values`` are filled by :func:`collect_rollout`."""

    obs: np.ndarray
    """(T, N, obs_dim) observations s_t."""
    actions: np.ndarray
    """(T, N) actions a_t."""
    log_probs: np.ndarray
    """(T, N) log pi_old(a_t | s_t) at collection time."""
    rewards: np.ndarray
    """(T, N) rewards r_t."""
    terminated: np.ndarray
    """(T, N) 1.0 where s_{t+1} is terminal."""
    dones: np.ndarray
    """(T, N) 1.0 where the episode ended (terminated or truncated)."""
    values: np.ndarray
    """(T, N) V(s_t)."""
    next_values: np.ndarray
    """(T, N) V(s_{t+1}) of the true next observation (final observation at truncation)."""


def collect_rollout(
    pool: EnvPool,
    obs: np.ndarray,
    actor: Module,
    critic: Module,
    n_steps: int,
    rng: np.random.Generator,
    monitor: Monitor,
    step: int,
    bootstrap_on_truncation: bool = True,
) -> tuple[Rollout, np.ndarray, int]:
    """Run the current policy for ``n_steps`` in every env of ``pool``.

    The critic is evaluated once, batched, after the rollout (on all ``s_t``, the last
    observation, and the final observations of truncated episodes) rather than per step.

    Returns:
        ``(rollout, next_obs, step)`` with the global step counter advanced.
    """
    n = pool.num_envs
    d = obs.shape[1]
    buf_obs = np.empty((n_steps, n, d))
    actions = np.empty((n_steps, n), np.int64)
    logp = np.empty((n_steps, n))
    rewards = np.empty((n_steps, n))
    term = np.zeros((n_steps, n))
    trunc = np.zeros((n_steps, n), dtype=bool)
    final_obs = np.empty((n_steps, n, d))
    for t in range(n_steps):
        buf_obs[t] = obs
        dist = Categorical(actor.forward(obs))
        a = dist.sample(rng)
        actions[t] = a
        logp[t] = dist.log_prob(a)
        obs, rewards[t], te, tr, final_obs[t] = pool.step(a)
        term[t] = te
        trunc[t] = tr
        step += n
        for _, ret, length in pool.finished:
            monitor.episode(ret, length, step)
    dones = np.maximum(term, trunc)
    # ALGO LOGIC: values in one batched pass; V(s_{t+1}) uses the true final obs at truncation
    all_v = critic.forward(np.concatenate([buf_obs.reshape(-1, d), obs])).reshape(n_steps + 1, n)
    values = all_v[:-1]
    next_values = all_v[1:].copy()
    ti, ei = np.nonzero(trunc)
    if len(ti):
        if bootstrap_on_truncation:
            next_values[ti, ei] = critic.forward(final_obs[ti, ei])[:, 0]
        else:  # treat truncation like termination (the common bug)
            term[ti, ei] = 1.0
    return Rollout(buf_obs, actions, logp, rewards, term, dones, values, next_values), obs, step


class ActorCritic:
    """Separate policy (actor) and value (critic) MLPs with CleanRL's PPO initialisation.

    Orthogonal weights, gain sqrt(2) in hidden layers, 0.01 on the policy head (near-uniform
    initial policy) and 1 on the value head (Engstrom et al. 2020; Andrychowicz et al. 2021).

    Example:
        >>> ac = ActorCritic(4, 2, (8,), rng=np.random.default_rng(0))
        >>> ac.actor(np.zeros((3, 4))).shape, ac.critic(np.zeros((3, 4))).shape
        ((3, 2), (3, 1))
    """

    def __init__(
        self, obs_dim: int, n_actions: int, hidden: tuple[int, ...], *,
        rng: np.random.Generator, activation: str = "tanh",
    ) -> None:
        from ..nn import mlp

        self.actor = mlp([obs_dim, *hidden, n_actions], rng=rng, activation=activation,
                         init="orthogonal", out_gain=0.01, input_grad=False)
        self.critic = mlp([obs_dim, *hidden, 1], rng=rng, activation=activation,
                          init="orthogonal", out_gain=1.0, input_grad=False)

    @property
    def modules(self) -> list[Module]:
        return [self.actor, self.critic]
