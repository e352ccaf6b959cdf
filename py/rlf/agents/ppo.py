"""Proximal Policy Optimization with the clipped surrogate (Schulman et al. 2017).

Follows CleanRL's ``ppo.py`` and "The 37 implementation details of PPO" (Huang et al. 2022):
parallel envs, GAE, several epochs of shuffled minibatches, advantage normalisation per
minibatch, clipped surrogate, value loss, entropy bonus, global gradient clipping and linear
learning-rate annealing. Defaults are RL Baselines3 Zoo's tuned CartPole-v1 values
(8 envs x 32 steps, 20 epochs, gamma 0.98, lambda 0.8, lr 1e-3 annealed, no entropy bonus).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..nn import Adam, Categorical
from .advantages import compute_gae
from .common import Callback, Run, StopFlag, TrainResult
from .rollout import ActorCritic, Rollout, actor_critic_step, train_on_policy

__all__ = ["PPOConfig", "PPO_CARTPOLE", "PPO_CARTPOLE_TUNING_SEEDS", "PPOAgent", "clipped_surrogate", "train_ppo"]


@dataclass
class PPOConfig:
    """Hyperparameters of PPO (defaults solve CartPole-v1)."""

    env_id: str = "CartPole-v1"
    """Gymnasium environment id (ignored when ``train_ppo`` gets ``env_fn``)."""
    seed: int = 0
    """Seed of networks, action sampling, minibatch shuffling and environments."""
    total_steps: int = 150_000
    """Step budget (all envs)."""
    num_envs: int = 8
    """Parallel environments."""
    n_steps: int = 32
    """Steps per env per rollout."""
    learning_rate: float = 1e-3
    """Adam step size."""
    anneal_lr: bool = True
    """Decay the step size linearly to 0 over the budget."""
    gamma: float = 0.98
    """Discount factor."""
    gae_lambda: float = 0.8
    """GAE lambda."""
    update_epochs: int = 20
    """Passes over each rollout."""
    num_minibatches: int = 1
    """Minibatches per epoch."""
    clip_coef: float = 0.2
    """Surrogate clipping epsilon."""
    anneal_clip: bool = True
    """Decay the clipping epsilon linearly to 0 with the learning rate (Zoo)."""
    norm_adv: bool = True
    """Standardise advantages per minibatch."""
    ent_coef: float = 0.0
    """Entropy bonus weight."""
    vf_coef: float = 0.5
    """Value loss weight."""
    max_grad_norm: float = 0.5
    """Global gradient-norm clip."""
    hidden: tuple[int, ...] = (64, 64)
    """Hidden widths of the actor and of the critic."""
    bootstrap_on_truncation: bool = True
    """Bootstrap V(final obs) at time-limit truncation."""
    threshold: float | None = 475.0
    """Solved when the mean of the last 100 returns reaches this."""
    stop_at_threshold: bool = True
    """Stop as soon as solved."""
    extra: dict = field(default_factory=dict)
    """Free-form notes carried into the result."""


PPO_CARTPOLE = PPOConfig(hidden=(64,), update_epochs=5, learning_rate=4e-3, gae_lambda=0.95,
                         total_steps=200_000)
"""The Zoo's CartPole-v1 settings sized for the browser: one hidden layer of 64 units instead
of two, 5 epochs per rollout instead of 20 at four times the step size (4e-3), GAE lambda 0.95
instead of 0.8, a 200k-step budget.

Without BLAS (Pyodide) the arithmetic is the cost: the 64 x 64 layer is about 90% of the
multiply-adds of an epoch, and the epochs are most of a step. Measured in Pyodide 0.27.7 (Node),
20 epochs: 173 us per step, 10 epochs: 97 us. Chosen on the tuning seeds 0-5 only, in CPython
(BLAS kernels), steps to mean100 >= 475: 74,000; 81,536; 119,672; 76,408; 93,040; 96,216
(median 87k), every run still at 500 twenty episodes later. The 10-epoch recipe before it
(Adam 2e-3, lambda 0.8): median 92k on the same seeds, at twice the epochs a step. What did not
do as well (medians of 6): 5 epochs at 4e-3 with lambda 0.8 (96k) or 0.9 (92k), at 3e-3 (146k,
one never solved), at 5e-3 (122k); 4 epochs at 5e-3 (162k, two never solved); 8 epochs at 2.5e-3
(94k); 6 epochs, two minibatches at 3e-3 (87k, at more cost a step). Before that: the Zoo's 20
epochs with one layer and a 150k budget (one run never solves: the step size anneals to zero
first); 10 epochs at the Zoo's step size (two never solve).
"""

PPO_CARTPOLE_TUNING_SEEDS: tuple[int, ...] = (0, 1, 2, 3, 4, 5)
"""The seeds :data:`PPO_CARTPOLE` was chosen on (the 12 runs above). Benchmarks of how the
preset does on unseen seeds use others (``bench/deep_bench.py``: held-out seeds from 100 up)."""


def clipped_surrogate(
    new_log_probs: np.ndarray, old_log_probs: np.ndarray, advantages: np.ndarray, clip_coef: float
) -> tuple[float, np.ndarray, float]:
    """PPO's clipped loss ``-mean(min(rho A, clip(rho, 1-eps, 1+eps) A))`` with ``rho = pi/pi_old``.

    Returns:
        ``(loss, dloss/d new_log_probs, clip_fraction)``. The gradient is ``-A rho / B`` where the
        unclipped term is the active one and 0 where clipping is active.

    Example:
        >>> lp_old = np.log(np.full(2, 0.5))
        >>> lp_new = np.log(np.array([0.9, 0.9]))           # rho = 1.8 for both
        >>> loss, g, frac = clipped_surrogate(lp_new, lp_old, np.array([1.0, -1.0]), 0.2)
        >>> round(loss, 6), g.tolist(), frac   # A>0: clipped at 1.2 (no grad); A<0: rho counts
        (0.3, [0.0, 0.9], 1.0)
    """
    ratio = np.exp(new_log_probs - old_log_probs)
    clipped = np.clip(ratio, 1.0 - clip_coef, 1.0 + clip_coef)
    un, cl = -advantages * ratio, -advantages * clipped
    per = np.maximum(un, cl)
    b = len(ratio)
    grad = np.where(un >= cl, -advantages * ratio, 0.0) / b
    return float(per.mean()), grad, float(np.mean(np.abs(ratio - 1.0) > clip_coef))


class PPOAgent:
    """Actor-critic networks, optimiser and the PPO update on a rollout."""

    def __init__(self, cfg: PPOConfig, obs_dim: int, n_actions: int, rng: np.random.Generator) -> None:
        self.cfg = cfg
        self.rng = rng
        self.ac = ActorCritic(obs_dim, n_actions, cfg.hidden, rng=rng)
        self.opt = Adam(self.ac.modules, lr=cfg.learning_rate, eps=1e-5)
        self.updates = 0

    # ALGO LOGIC: epochs of minibatch updates on one rollout ---------------------------------
    def update(self, ro: Rollout, clip_coef: float) -> dict[str, float]:
        """Run ``update_epochs`` passes of minibatch gradient steps; returns diagnostics."""
        cfg = self.cfg
        adv, ret = compute_gae(ro.rewards, ro.values, ro.next_values, ro.terminated, ro.dones,
                               cfg.gamma, cfg.gae_lambda)
        d = ro.obs.shape[-1]
        obs = ro.obs.reshape(-1, d)
        actions, old_logp = ro.actions.reshape(-1), ro.log_probs.reshape(-1)
        adv, ret = adv.reshape(-1), ret.reshape(-1)
        n = len(actions)
        mb = n // cfg.num_minibatches
        stats: dict[str, float] = {}
        for _ in range(cfg.update_epochs):
            perm = self.rng.permutation(n)
            for start in range(0, n - mb + 1, mb):
                idx = perm[start:start + mb]
                a_mb = adv[idx]
                if cfg.norm_adv:
                    a_mb = (a_mb - a_mb.mean()) / (a_mb.std() + 1e-8)
                obs_mb, act_mb = obs[idx], actions[idx]
                self.opt.zero_grad()
                dist = Categorical(self.ac.actor.forward(obs_mb))
                new_logp = dist.log_prob(act_mb)
                pg_loss, g_logp, clipfrac = clipped_surrogate(new_logp, old_logp[idx], a_mb, clip_coef)
                stats = actor_critic_step(self.ac, self.opt, cfg, dist, act_mb, g_logp, pg_loss, obs_mb, ret[idx])
                self.updates += 1
                log_ratio = new_logp - old_logp[idx]
                stats["approx_kl"] = float(np.mean(np.exp(log_ratio) - 1.0 - log_ratio))  # Schulman's k3
                stats["clipfrac"] = clipfrac
        return stats


def train_ppo(
    cfg: PPOConfig | None = None,
    *,
    env_fn: Callable[[], Any] | None = None,
    callback: Callback | None = None,
    stop: StopFlag | None = None,
) -> TrainResult:
    """Train PPO and return a :class:`TrainResult` (``extra["stats"]`` has the last diagnostics).

    Example:
        >>> res = train_ppo(PPOConfig(total_steps=512, threshold=None))
        >>> res.steps, res.updates
        (512, 40)
    """
    cfg = cfg or PPOConfig()
    run = Run.start(cfg, PPOAgent, "ppo", num_envs=cfg.num_envs, env_fn=env_fn, callback=callback, stop=stop)
    return train_on_policy(run, cfg, lambda ro, frac: run.agent.update(ro, cfg.clip_coef * (frac if cfg.anneal_clip else 1.0)))
