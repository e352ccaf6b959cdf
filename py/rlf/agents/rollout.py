"""What A2C and PPO share: rollout collection, the actor-critic gradient step, the training loop."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..nn import Adam, Categorical, Module, clip_grad_norm
from .common import EnvPool, Monitor, Run, TrainResult, linear_schedule

__all__ = ["Rollout", "collect_rollout", "actor_critic_step", "train_on_policy"]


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


# ALGO LOGIC: the gradient step both actor-critics take -------------------------------------
def actor_critic_step(
    ac: ActorCritic,
    opt: Adam,
    cfg: Any,
    dist: Categorical,
    actions: np.ndarray,
    g_logp: np.ndarray,
    pg_loss: float,
    obs: np.ndarray,
    returns: np.ndarray,
) -> dict[str, float]:
    """Backpropagate one batch into actor and critic and take a clipped Adam step.

    The caller has zeroed the gradients, run the actor forward (``dist`` over ``obs``) and
    worked out its policy loss ``pg_loss`` and that loss's gradient ``g_logp`` with respect to
    ``log pi(actions|obs)``: that is where A2C and PPO differ. Here: the entropy bonus
    ``-ent_coef * mean(H)``, the critic's ``vf_coef * 0.5 * mean((V(s) - returns)^2)`` and
    the global gradient-norm clip at ``cfg.max_grad_norm``.

    Returns:
        ``{"loss", "pg_loss", "v_loss", "entropy"}`` of the batch (loss = the total).
    """
    b = len(actions)
    entropy = float(dist.entropy().mean())
    g_logits = dist.log_prob_grad(actions, g_logp)
    if cfg.ent_coef:
        g_logits += dist.entropy_grad(np.full(b, -cfg.ent_coef / b))
    ac.actor.backward(g_logits)
    v = ac.critic.forward(obs)[:, 0]
    v_err = v - returns
    v_loss = 0.5 * float(np.mean(v_err**2))
    ac.critic.backward((cfg.vf_coef * v_err / b)[:, None])
    clip_grad_norm(opt.grads, cfg.max_grad_norm)
    opt.step()
    loss = pg_loss - cfg.ent_coef * entropy + cfg.vf_coef * v_loss
    return {"loss": loss, "pg_loss": pg_loss, "v_loss": v_loss, "entropy": entropy}


def train_on_policy(run: Run, cfg: Any, update: Callable[[Rollout, float], dict[str, float]]) -> TrainResult:
    """The loop of A2C and PPO: anneal the step size, collect ``cfg.n_steps``, update; repeat.

    ``update(rollout, frac)`` is the algorithm's update on one rollout (``frac`` runs from 1
    down to 0 over the budget, for anything else the algorithm anneals); it returns the
    update's diagnostics, of which ``"loss"`` is logged and all are kept in
    ``result.extra["stats"]``.
    """
    agent, result, mon = run.agent, run.result, run.monitor
    obs = run.pool.reset()
    step = 0
    while not mon.check(step):
        frac = linear_schedule(1.0, 0.0, cfg.total_steps, step)
        if cfg.anneal_lr:
            agent.opt.lr = cfg.learning_rate * frac
        ro, obs, step = collect_rollout(run.pool, obs, agent.ac.actor, agent.ac.critic, cfg.n_steps, run.rng,
                                        mon, step, cfg.bootstrap_on_truncation)
        stats = update(ro, frac)
        result.losses.append(stats["loss"])
        result.extra["stats"] = stats
    return run.finish(step)
