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

from ..nn import Adam, Categorical, clip_grad_norm
from .advantages import compute_gae
from .common import Callback, EnvPool, Monitor, StopFlag, TrainResult, linear_schedule, make_env_fn
from .rollout import ActorCritic, Rollout, collect_rollout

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
        cfg = self.cfg
        adv, ret = self.advantages(ro)  # constants from here on
        if cfg.norm_adv:
            adv = (adv - adv.mean()) / (adv.std() + 1e-8)
        obs = ro.obs.reshape(-1, ro.obs.shape[-1])
        actions = ro.actions.reshape(-1)
        b = len(actions)
        self.opt.zero_grad()
        dist = Categorical(self.ac.actor.forward(obs))
        logp = dist.log_prob(actions)
        entropy = dist.entropy()
        pg_loss = -float(np.mean(adv * logp))
        g_logits = dist.log_prob_grad(actions, -adv / b)
        if cfg.ent_coef:
            g_logits += dist.entropy_grad(np.full(b, -cfg.ent_coef / b))
        self.ac.actor.backward(g_logits)
        v = self.ac.critic.forward(obs)[:, 0]
        v_err = v - ret
        v_loss = 0.5 * float(np.mean(v_err**2))
        self.ac.critic.backward((cfg.vf_coef * v_err / b)[:, None])
        clip_grad_norm(self.opt.grads, cfg.max_grad_norm)
        self.opt.step()
        self.updates += 1
        loss = pg_loss - cfg.ent_coef * float(entropy.mean()) + cfg.vf_coef * v_loss
        return {"loss": loss, "pg_loss": pg_loss, "v_loss": v_loss, "entropy": float(entropy.mean())}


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
    rng = np.random.default_rng(cfg.seed)
    pool = EnvPool(env_fn or make_env_fn(cfg.env_id), cfg.num_envs, seed=cfg.seed)
    agent = A2CAgent(cfg, pool.obs_dim, pool.n_actions, rng)
    result = TrainResult(agent="a2c", seed=cfg.seed)
    mon = Monitor(result, total_steps=cfg.total_steps, threshold=cfg.threshold,
                  stop_at_threshold=cfg.stop_at_threshold, callback=callback, stop=stop)
    obs = pool.reset()
    step = 0
    while not mon.check(step):
        if cfg.anneal_lr:
            agent.opt.lr = cfg.learning_rate * linear_schedule(1.0, 0.0, cfg.total_steps, step)
        ro, obs, step = collect_rollout(pool, obs, agent.ac.actor, agent.ac.critic, cfg.n_steps, rng,
                                        mon, step, cfg.bootstrap_on_truncation)
        stats = agent.update(ro)
        result.losses.append(stats["loss"])
        result.extra["stats"] = stats
    result.updates = agent.updates
    result.model = agent
    pool.close()
    return mon.close(step)
