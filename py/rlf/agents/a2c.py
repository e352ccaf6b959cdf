"""Advantage actor-critic (A2C; synchronous A3C of Mnih et al. 2016) in numpy.

The critic's TD error is the actor's advantage estimate:
``delta_t = r_t + gamma (1 - terminated_t) V(s_{t+1}) - V(s_t)`` (``gae_lambda=0``), or the
n-step / GAE generalisation of it (``gae_lambda > 0``). The advantage is computed *before* the
gradient step from the critic's current outputs and used as a constant weight in the actor's
gradient ``-mean(A_t * grad log pi(a_t|s_t))``: no gradient flows from the actor's loss into
the critic (the equivalent of ``advantage.detach()`` in PyTorch).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..nn import Adam, Categorical
from .advantages import compute_gae
from .common import Callback, Run, StopFlag, TrainResult
from .rollout import ActorCritic, Rollout, actor_critic_step, train_on_policy

__all__ = ["A2CConfig", "A2CAgent", "train_a2c"]


@dataclass
class A2CConfig:
    """Hyperparameters of A2C (defaults solve CartPole-v1)."""

    env_id: str = "CartPole-v1"
    """Gymnasium environment id (ignored when ``train_a2c`` gets ``env_fn``)."""
    seed: int = 0
    """Seed of networks, action sampling and environments."""
    total_steps: int = 200_000
    """Step budget (all envs)."""
    num_envs: int = 8
    """Parallel environments (decorrelate the on-policy batch)."""
    n_steps: int = 5
    """Steps per env per update."""
    learning_rate: float = 1e-3
    """Adam step size."""
    anneal_lr: bool = True
    """Decay the step size linearly to 0 over the budget."""
    gamma: float = 0.99
    """Discount factor."""
    gae_lambda: float = 1.0
    """0 = one-step TD-error advantage; 1 = n-step return advantage."""
    norm_adv: bool = False
    """Standardise advantages per update."""
    ent_coef: float = 0.0
    """Entropy bonus weight."""
    vf_coef: float = 0.5
    """Critic loss weight."""
    max_grad_norm: float = 0.5
    """Global gradient-norm clip."""
    hidden: tuple[int, ...] = (64, 64)
    """Hidden widths of actor and critic."""
    bootstrap_on_truncation: bool = True
    """Bootstrap V(final obs) at time-limit truncation."""
    threshold: float | None = 475.0
    """Solved when the mean of the last 100 returns reaches this."""
    stop_at_threshold: bool = True
    """Stop as soon as solved."""


class A2CAgent:
    """Actor, critic, optimiser and the A2C gradient step."""

    def __init__(self, cfg: A2CConfig, obs_dim: int, n_actions: int, rng: np.random.Generator) -> None:
        self.cfg = cfg
        self.ac = ActorCritic(obs_dim, n_actions, cfg.hidden, rng=rng)
        self.opt = Adam(self.ac.modules, lr=cfg.learning_rate, eps=1e-5)
        self.updates = 0

    def advantages(self, ro: Rollout) -> tuple[np.ndarray, np.ndarray]:
        """``(advantages, critic targets)`` of a rollout, flattened to ``(T*N,)``."""
        adv, ret = compute_gae(ro.rewards, ro.values, ro.next_values, ro.terminated, ro.dones,
                               self.cfg.gamma, self.cfg.gae_lambda)
        return adv.reshape(-1), ret.reshape(-1)

    # ALGO LOGIC: one actor-critic gradient step ---------------------------------------------
    def update(self, ro: Rollout) -> dict[str, float]:
        """Accumulate actor and critic gradients for one rollout and take an Adam step."""
        adv, ret = self.advantages(ro)  # constants from here on
        if self.cfg.norm_adv:
            adv = (adv - adv.mean()) / (adv.std() + 1e-8)
        obs = ro.obs.reshape(-1, ro.obs.shape[-1])
        actions = ro.actions.reshape(-1)
        self.opt.zero_grad()
        dist = Categorical(self.ac.actor.forward(obs))
        pg_loss = -float(np.mean(adv * dist.log_prob(actions)))
        stats = actor_critic_step(self.ac, self.opt, self.cfg, dist, actions, -adv / len(actions), pg_loss, obs, ret)
        self.updates += 1
        return stats


def train_a2c(
    cfg: A2CConfig | None = None,
    *,
    env_fn: Callable[[], Any] | None = None,
    callback: Callback | None = None,
    stop: StopFlag | None = None,
) -> TrainResult:
    """Train A2C and return a :class:`TrainResult`.

    Example:
        >>> res = train_a2c(A2CConfig(total_steps=400, threshold=None))
        >>> res.steps, res.updates
        (400, 10)
    """
    cfg = cfg or A2CConfig()
    run = Run.start(cfg, A2CAgent, "a2c", num_envs=cfg.num_envs, env_fn=env_fn, callback=callback, stop=stop)
    return train_on_policy(run, cfg, lambda ro, frac: run.agent.update(ro))
