"""REINFORCE: Monte-Carlo policy gradient (Williams 1992), with optional baselines.

``grad J = E[ sum_t grad log pi(a_t|s_t) * (G_t - b(s_t)) ]``. Variants (flags of
:class:`ReinforceConfig`):

* ``baseline=False, normalize=False`` -- vanilla REINFORCE with raw returns-to-go;
* ``normalize=True`` -- standardise the weights per update (mean 0, std 1), the chapter's
  choice; the mean acts as a constant baseline;
* ``baseline=True`` -- a learned state-value baseline ``V(s; w)`` fitted by regression on
  ``G_t``; with it, a time-limit truncation is completed by bootstrapping ``V(s_T)``
  (pure Monte Carlo has no value estimate, so without a critic truncated returns are cut).

The policy is updated after ``episodes_per_update`` complete episodes of a single
environment, so every sample comes from the current policy (strictly on-policy).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..nn import Adam, Categorical, clip_grad_norm, mlp
from .common import Callback, Run, StopFlag, TrainResult, linear_schedule

__all__ = ["ReinforceConfig", "ReinforceAgent", "Episode", "train_reinforce"]


@dataclass
class ReinforceConfig:
    """Hyperparameters of REINFORCE (defaults solve CartPole-v1)."""

    env_id: str = "CartPole-v1"
    """Gymnasium environment id (ignored when ``train_reinforce`` gets ``env_fn``)."""
    seed: int = 0
    """Seed of networks, action sampling and the environment."""
    total_steps: int = 300_000
    """Step budget."""
    learning_rate: float = 4e-3
    """Adam step size of the policy."""
    critic_learning_rate: float = 5e-3
    """Adam step size of the value baseline."""
    anneal_lr: bool = True
    """Decay both step sizes linearly to 0 over the budget."""
    gamma: float = 0.99
    """Discount factor."""
    episodes_per_update: int = 2
    """Complete episodes per gradient step."""
    normalize: bool = True
    """Standardise the policy-gradient weights per update."""
    baseline: bool = False
    """Learn a state-value baseline."""
    hidden: tuple[int, ...] = (32,)
    """Hidden widths of the policy (and baseline)."""
    max_grad_norm: float | None = 1.0
    """Global gradient-norm clip of the policy (None: off)."""
    bootstrap_on_truncation: bool = True
    """With a baseline: complete truncated returns with V(s_T)."""
    threshold: float | None = 475.0
    """Solved when the mean of the last 100 returns reaches this."""
    stop_at_threshold: bool = True
    """Stop as soon as solved."""


@dataclass
class Episode:
    """One finished episode: observations, actions, rewards and how it ended."""

    obs: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    final_obs: np.ndarray
    truncated: bool


class ReinforceAgent:
    """Policy network, optional value baseline and the REINFORCE update."""

    def __init__(self, cfg: ReinforceConfig, obs_dim: int, n_actions: int, rng: np.random.Generator) -> None:
        self.cfg = cfg
        self.rng = rng
        self.policy = mlp([obs_dim, *cfg.hidden, n_actions], rng=rng, init="orthogonal", out_gain=0.01,
                          input_grad=False)
        self.opt = Adam(self.policy, lr=cfg.learning_rate)
        self.value = mlp([obs_dim, *cfg.hidden, 1], rng=rng, init="orthogonal",
                         input_grad=False) if cfg.baseline else None
        self.value_opt = Adam(self.value, lr=cfg.critic_learning_rate) if cfg.baseline else None
        self.updates = 0

    def act(self, obs: np.ndarray) -> np.ndarray:
        """Sample actions from pi(.|s) for a batch of observations."""
        return Categorical(self.policy.forward(obs)).sample(self.rng)

    def returns(self, episodes: list[Episode]) -> np.ndarray:
        """Concatenated returns-to-go; truncated episodes bootstrap V(s_T) when a baseline exists."""
        out = []
        for ep in episodes:
            acc = 0.0  # G_T: 0 after a real end, V(s_T) after a time-limit cut (with a critic)
            if ep.truncated and self.value is not None and self.cfg.bootstrap_on_truncation:
                acc = float(self.value.forward(ep.final_obs[None])[0, 0])
            g = np.empty(len(ep.rewards))
            for t in range(len(ep.rewards) - 1, -1, -1):  # G_t = r_t + gamma G_{t+1}
                acc = ep.rewards[t] + self.cfg.gamma * acc
                g[t] = acc
            out.append(g)
        return np.concatenate(out)

    # ALGO LOGIC: the Monte-Carlo policy-gradient step ---------------------------------------
    def update(self, episodes: list[Episode]) -> float:
        """One gradient step from complete episodes; returns the policy loss."""
        cfg = self.cfg
        obs = np.concatenate([ep.obs for ep in episodes])
        actions = np.concatenate([ep.actions for ep in episodes])
        g = self.returns(episodes)
        weights = g
        if self.value is not None:
            v = self.value.forward(obs)[:, 0]
            weights = g - v  # advantage estimate G_t - V(s_t), a constant for the policy
            self.value_opt.zero_grad()
            self.value.backward(((v - g) / len(g))[:, None])  # d/dv of 0.5 * mean((v - G)^2)
            self.value_opt.step()
        if cfg.normalize:
            weights = (weights - weights.mean()) / (weights.std() + 1e-8)
        self.opt.zero_grad()
        dist = Categorical(self.policy.forward(obs))
        n = len(actions)
        loss = -float(np.mean(weights * dist.log_prob(actions)))
        self.policy.backward(dist.log_prob_grad(actions, -weights / n))
        if cfg.max_grad_norm is not None:
            clip_grad_norm(self.opt.grads, cfg.max_grad_norm)
        self.opt.step()
        self.updates += 1
        return loss


def train_reinforce(
    cfg: ReinforceConfig | None = None,
    *,
    env_fn: Callable[[], Any] | None = None,
    callback: Callback | None = None,
    stop: StopFlag | None = None,
) -> TrainResult:
    """Train REINFORCE and return a :class:`TrainResult`.

    Example:
        >>> res = train_reinforce(ReinforceConfig(total_steps=300, episodes_per_update=1, threshold=None))
        >>> res.steps, res.updates > 0
        (300, True)
    """
    cfg = cfg or ReinforceConfig()
    name = "reinforce" + ("-baseline" if cfg.baseline else "") + ("-norm" if cfg.normalize else "")
    run = Run.start(cfg, ReinforceAgent, name, env_fn=env_fn, callback=callback, stop=stop)
    pool, agent, result, mon = run.pool, run.agent, run.result, run.monitor
    obs = pool.reset()
    step = 0
    ep_obs, ep_act, ep_rew = [], [], []
    episodes: list[Episode] = []
    while not mon.check(step):
        a = agent.act(obs)
        next_obs, r, term, trunc, final = pool.step(a)
        step += 1
        ep_obs.append(obs[0])
        ep_act.append(a[0])
        ep_rew.append(r[0])
        obs = next_obs
        if term[0] or trunc[0]:
            episodes.append(Episode(np.array(ep_obs), np.array(ep_act), np.array(ep_rew), final[0], bool(trunc[0])))
            ep_obs, ep_act, ep_rew = [], [], []
            for _, ret, length in pool.finished:
                mon.episode(ret, length, step)
            if len(episodes) == cfg.episodes_per_update:
                if cfg.anneal_lr:
                    frac = linear_schedule(1.0, 0.0, cfg.total_steps, step)
                    agent.opt.lr = cfg.learning_rate * frac
                    if agent.value_opt is not None:
                        agent.value_opt.lr = cfg.critic_learning_rate * frac
                result.losses.append(agent.update(episodes))
                episodes = []
    return run.finish(step)
