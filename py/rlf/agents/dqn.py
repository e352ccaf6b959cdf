"""Deep Q-Network (Mnih et al. 2015) and its classic variants, in numpy.

Variants are flags of :class:`DQNConfig`:

* ``double=True``  -- Double DQN (van Hasselt et al. 2016): the online net *chooses* the next
  action, the target net *evaluates* it.
* ``dueling=True`` -- dueling head ``Q = V + A - mean(A)`` (Wang et al. 2016).
* ``prioritized=True`` -- proportional prioritized replay (Schaul et al. 2016).
* ``tau < 1`` -- Polyak-averaged target network instead of a hard copy every C steps.
* ``bug=...`` -- re-creates the textbook's "find the bug" DQN (see :data:`BUGS`); those agents
  live in :mod:`rlf.agents.dqn_bugs`, away from the correct rule.

Layout follows CleanRL's ``dqn.py``: a config dataclass, the agent (networks + update rule,
unit-testable) and a ``train_dqn`` loop. The speed paths (flat parameter vectors, one-env
acting, gymnasium's wrappers skipped) are in :mod:`rlf.agents.fast`, each tested equal to the
plain code.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..nn import Adam, Linear, Module, clip_grad_norm, hard_update, huber_loss, mlp, mse_loss, polyak_update
from ..nn.layers import ReLU
from .common import Callback, Run, StopFlag, TrainResult, linear_schedule
from .fast import act1, flatten, params_of
from .replay import Batch, PrioritizedReplayBuffer, ReplayBuffer

__all__ = ["DQNConfig", "DQN_CARTPOLE", "DQN_CARTPOLE_TUNING_SEEDS", "DuelingQNet", "DQNAgent", "train_dqn", "BUGS"]

BUGS = {
    "online_target": "next-state values come from the online net instead of the target net",
    "grad_through_target": "the target is not treated as a constant: the gradient also flows "
    "through max_a' Q(s', a') (PyTorch: missing torch.no_grad()). Needs online_target: with a "
    "separate target net the gradient would reach only theta^-, which no optimiser steps",
    "no_zero_grad": "gradients are never reset, so they accumulate over all past updates",
    "broadcast": "Q(s,a) of shape (B, 1) is compared with targets of shape (B,): the loss "
    "broadcasts to (B, B) and every Q-value is pulled to the mean target",
}
"""Bugs that ``DQNConfig.bug`` can switch on (comma-separated). ``"chapter"`` means the three
the textbook's answer names: ``online_target,grad_through_target,no_zero_grad``. An agent with
any of them is a :class:`rlf.agents.dqn_bugs.BuggyDQNAgent` (the correct rule stays free of them)."""


@dataclass
class DQNConfig:
    """Hyperparameters of DQN and its variants (defaults tuned for CartPole-v1)."""

    env_id: str = "CartPole-v1"
    """Gymnasium environment id (ignored when ``train_dqn`` gets ``env_fn``)."""
    seed: int = 0
    """Seed of the networks, exploration and the environment."""
    total_steps: int = 100_000
    """Step budget."""
    learning_rate: float = 1e-3
    """Adam step size."""
    anneal_lr: bool = True
    """Decay the step size linearly to ``lr_end_fraction * learning_rate`` over the budget."""
    lr_end_fraction: float = 0.1
    """Final step size as a fraction of the initial one."""
    lr_anneal_steps: int | None = None
    """Steps over which the step size decays (None: the whole budget); constant after that."""
    buffer_size: int = 50_000
    """Replay capacity (transitions)."""
    gamma: float = 0.99
    """Discount factor."""
    tau: float = 1.0
    """Target update rate: 1.0 = hard copy every ``target_update_every`` steps, < 1 = Polyak."""
    target_update_every: int = 500
    """Steps between target updates (C in the paper)."""
    batch_size: int = 64
    """Transitions per gradient step."""
    start_epsilon: float = 1.0
    """Initial exploration rate."""
    end_epsilon: float = 0.01
    """Final exploration rate."""
    exploration_steps: int = 10_000
    """Steps over which epsilon decays linearly."""
    learning_starts: int = 1_000
    """Steps of pure collection before the first update."""
    train_every: int = 1
    """Environment steps between training phases."""
    gradient_steps: int = 1
    """Gradient steps per training phase (Zoo's CartPole recipe: 128 every 256 steps)."""
    hidden: tuple[int, ...] = (64, 64)
    """Hidden layer widths."""
    loss: str = "huber"
    """``"huber"`` (Mnih et al.'s error clipping) or ``"mse"``."""
    max_grad_norm: float | None = 10.0
    """Global gradient-norm clip (None: off)."""
    double: bool = False
    """Double DQN target."""
    dueling: bool = False
    """Dueling value/advantage head."""
    prioritized: bool = False
    """Prioritized replay."""
    per_alpha: float = 0.6
    """Priority exponent alpha."""
    per_beta0: float = 0.4
    """Initial importance-sampling exponent (annealed to 1 over the budget)."""
    bootstrap_on_truncation: bool = True
    """Bootstrap through time-limit truncation (correct); False stores ``terminated or truncated``."""
    n_step: int = 1
    """n-step targets ``y = r_t + ... + gamma^(n-1) r_(t+n-1) + gamma^n max_a Q^-(s_(t+n), a)``
    (1: one-step DQN). Transitions within n steps of a termination store the rest of the
    episode's discounted reward and no bootstrap; those within n steps of a time-limit
    truncation are not stored (their target would need a shorter bootstrap)."""
    bug: str = ""
    """Comma-separated keys of :data:`BUGS`, or ``"chapter"``; empty = correct DQN."""
    threshold: float | None = 475.0
    """Solved when the mean of the last 100 returns reaches this."""
    stop_at_threshold: bool = True
    """Stop as soon as solved."""

    def bugs(self) -> set[str]:
        """The set of active bug keys."""
        keys = {b.strip() for b in self.bug.split(",") if b.strip()}
        if "chapter" in keys:
            keys = (keys - {"chapter"}) | {"online_target", "grad_through_target", "no_zero_grad"}
        unknown = keys - set(BUGS)
        if unknown:
            raise ValueError(f"unknown bug(s) {sorted(unknown)}; choose from {sorted(BUGS)}")
        if "grad_through_target" in keys and "online_target" not in keys:
            raise ValueError(
                "bug 'grad_through_target' needs 'online_target' too (bug='online_target,grad_through_target'): "
                "with a separate target net the gradient through the target would reach only the target "
                "net, which no optimiser steps, so alone it would change nothing")
        return keys


DQN_CARTPOLE = DQNConfig(
    total_steps=400_000,
    double=True,
    n_step=4,
    loss="mse",
    max_grad_norm=None,
    learning_rate=1.5e-3,
    lr_end_fraction=0.1,
    lr_anneal_steps=200_000,
    buffer_size=10_000,
    batch_size=128,
    train_every=8,
    target_update_every=500,
    learning_starts=5_000,
    start_epsilon=1.0,
    end_epsilon=0.02,
    exploration_steps=60_000,
    hidden=(128,),
)
"""DQN settings that solve CartPole-v1 (mean of the last 100 *training* returns >= 475) within
400k steps. Use a copy: ``dataclasses.replace(DQN_CARTPOLE, seed=1)``.

The recipe is CleanRL's ``dqn.py`` (small 10k replay buffer, batch 128, a gradient step every
few env steps, hard target copy every 500 steps, MSE loss without gradient clipping, long
epsilon decay), with fewer steps to solve and a much cheaper step in the browser:

* Double DQN with 4-step returns, ``y = r_t + ... + gamma^3 r_(t+3) + gamma^4 Q^-(s_(t+4),
  argmax_a Q(s_(t+4), a))``: the reward of keeping the pole up reaches the start states four
  times faster than with one-step targets;
* one hidden layer of 128 ReLU units (CleanRL: 120 and 84). Without BLAS (Pyodide) the
  arithmetic is what an update costs: 768 multiply-adds per sample and forward pass, against
  4,480 for two layers of 64;
* Adam 1.5e-3 decayed linearly to 1.5e-4 over 200k steps, constant after: the late, small steps
  stop undoing what the early ones learned, so the mean return stays at 475 once there;
* epsilon 1 -> 0.02 over 60k steps (the *training* returns must reach 475, so the final
  epsilon must be small, and a long decay keeps the replay data diverse);
* one update every 8 steps (16 replayed samples per env step, CleanRL: 12.8);
* bootstrapping through the 500-step time limit (only ``terminated`` stops the target).

Chosen on the tuning seeds 0-5 only, in CPython (numpy 2, one core), steps to 475 and the mean
of the last 100 returns 20 episodes later: 94,592 (494.2); 116,530 (488.3); 97,965 (492.4);
103,870 (484.8); 92,549 (495.7); 127,997 (486.7) -- median 100,918. The one-step recipe before
it (Adam 5e-4): 107,652 to 293,827, median 236k. DQN on CartPole is high-variance: Pyodide's
and other CPUs' float rounding differ in the last bits, so their runs follow other trajectories
from the same seeds (``npm run bench`` reports held-out seeds). What did not do as well on the
tuning seeds (medians of 6): 3-step returns at Adam 5e-4 (seed 0 never solved in 400k), 3-step
at 1e-3 (136k), 2-step at 1e-3 (127k), 3-step at 1.5e-3 (114k), Adam 2e-3 (103k, but seed 5's
mean fell back to 474.7 after the crossing), a target copy every 1,000 steps (162k), the step
size decayed over 100k steps (292k). Before that, with one-step targets (seeds 0-2, within 300k
steps): two layers of 32, one layer of 64 with Adam 1e-3, no Double DQN, an update every 16
steps, a 50k replay buffer, Huber loss with gradient clipping, and RL Zoo's 128 gradient steps
every 256 env steps all peaked below 475.
"""

DQN_CARTPOLE_TUNING_SEEDS: tuple[int, ...] = (0, 1, 2, 3, 4, 5)
"""The seeds :data:`DQN_CARTPOLE` was chosen on (every experiment above ran on these). A
benchmark that wants to know how the preset does on a seed it has never seen must use others
(``bench/deep_bench.py`` does: held-out seeds from 100 upward)."""


class DuelingQNet(Module):
    """Dueling architecture: shared trunk, then ``Q = V(h) + A(h) - mean_a A(h)``.

    Subtracting the mean advantage makes V and A identifiable (Wang et al. 2016, eq. 9).

    Example:
        >>> net = DuelingQNet(4, 2, (8,), rng=np.random.default_rng(0))
        >>> q = net(np.zeros((3, 4))); q.shape
        (3, 2)
        >>> net.backward(np.ones((3, 2))).shape
        (3, 4)
    """

    def __init__(
        self, obs_dim: int, n_actions: int, hidden: tuple[int, ...], *,
        rng: np.random.Generator, dtype: type = np.float64, input_grad: bool = True,
    ) -> None:
        super().__init__()
        self.trunk = mlp([obs_dim, *hidden], rng=rng, dtype=dtype, input_grad=input_grad)
        self.trunk.layers.append(ReLU())
        self.value = Linear(hidden[-1], 1, rng=rng, dtype=dtype)
        self.advantage = Linear(hidden[-1], n_actions, rng=rng, dtype=dtype)

    def children(self):
        return iter((("trunk", self.trunk), ("value", self.value), ("advantage", self.advantage)))

    def forward(self, x: np.ndarray) -> np.ndarray:
        h = self.trunk.forward(x)
        v = self.value.forward(h)
        a = self.advantage.forward(h)
        return v + a - a.mean(axis=1, keepdims=True)

    def backward(self, grad_out: np.ndarray) -> np.ndarray:
        gv = grad_out.sum(axis=1, keepdims=True)
        ga = grad_out - grad_out.mean(axis=1, keepdims=True)
        gh = self.value.backward(gv) + self.advantage.backward(ga)
        return self.trunk.backward(gh)


class DQNAgent:
    """Online and target Q-networks, the replay buffer and the DQN update rule.

    With ``cfg.bug`` set, ``DQNAgent(cfg, ...)`` builds a :class:`rlf.agents.dqn_bugs.BuggyDQNAgent`,
    which overrides :meth:`targets` and :meth:`update`; the rule below is the correct one.

    Args:
        cfg: hyperparameters.
        obs_dim: observation size.
        n_actions: number of discrete actions.
        rng: generator for initial weights, exploration and replay sampling.
        flat: keep each net's parameters in one flat vector (a speed path, the same numbers:
            :func:`rlf.agents.fast.flatten`); False keeps one array per layer.
    """

    def __new__(cls, cfg: DQNConfig, *args: Any, **kwargs: Any):
        if cls is DQNAgent and cfg.bugs():
            from .dqn_bugs import BuggyDQNAgent

            cls = BuggyDQNAgent
        return super().__new__(cls)

    def __init__(self, cfg: DQNConfig, obs_dim: int, n_actions: int, rng: np.random.Generator,
                 *, flat: bool = True) -> None:
        self.cfg = cfg
        self.n_actions = n_actions
        self.rng = rng
        self.bugs = cfg.bugs()
        self.q = self._make_net(obs_dim, n_actions)
        self.q_target = self._make_net(obs_dim, n_actions)
        if flat:  # a speed path: one parameter vector per net, the same numbers (fast.py)
            flatten(self.q)
            flatten(self.q_target)
        hard_update(self.q_target, self.q)
        self.opt = Adam(params_of(self.q), lr=cfg.learning_rate)
        self.loss_fn = huber_loss if cfg.loss == "huber" else mse_loss
        if cfg.prioritized:
            self.buffer: ReplayBuffer = PrioritizedReplayBuffer(cfg.buffer_size, obs_dim, alpha=cfg.per_alpha)
        else:
            self.buffer = ReplayBuffer(cfg.buffer_size, obs_dim)
        self.updates = 0

    def _make_net(self, obs_dim: int, n_actions: int) -> Module:
        if self.cfg.dueling:
            return DuelingQNet(obs_dim, n_actions, self.cfg.hidden, rng=self.rng, input_grad=False)
        return mlp([obs_dim, *self.cfg.hidden, n_actions], rng=self.rng, input_grad=False)

    def act(self, obs: np.ndarray, epsilon: float) -> np.ndarray:
        """Epsilon-greedy actions for a batch of observations ``(n, obs_dim)``."""
        u = self.rng.random((2, len(obs)))  # per env: explore? and which random action
        greedy = self.q.forward(obs).argmax(axis=1)
        return np.where(u[0] < epsilon, (u[1] * self.n_actions).astype(np.int64), greedy)

    # ALGO LOGIC: the TD target -------------------------------------------------------------
    def targets(self, batch: Batch) -> np.ndarray:
        """``y = r + gamma^n (1 - terminated) Q^-(s', a*)``, with a* the target net's argmax or,
        for Double DQN, the online net's (stored rewards are n-step discounted sums)."""
        q_next = self.q_target.forward(batch.next_obs)
        if self.cfg.double:
            a_star = self.q.forward(batch.next_obs).argmax(axis=1)
        else:
            a_star = q_next.argmax(axis=1)
        next_v = q_next[np.arange(len(a_star)), a_star]
        return batch.rewards + self.discount * (1.0 - batch.terminated) * next_v

    @property
    def discount(self) -> float:
        """``gamma ** n_step``: the discount of the bootstrap term."""
        return self.cfg.gamma ** self.cfg.n_step

    # ALGO LOGIC: one gradient step on the TD error -----------------------------------------
    def update(self, batch: Batch) -> float:
        """One gradient step on ``L = mean loss(Q(s, a) - y)``, y held constant; returns the loss."""
        y = self.targets(batch)
        q = self.q.forward(batch.obs)
        rows = np.arange(len(batch.actions))
        q_sa = q[rows, batch.actions]
        loss, g = self.loss_fn(q_sa, y, weights=batch.weights)  # g = dL/dQ(s, a)
        grad_q = np.zeros_like(q)
        grad_q[rows, batch.actions] = g  # the actions not taken get no gradient
        self.opt.zero_grad()
        self.q.backward(grad_q)
        if self.cfg.max_grad_norm is not None:
            clip_grad_norm(self.opt.grads, self.cfg.max_grad_norm)
        self.opt.step()
        if self.cfg.prioritized:
            self.buffer.update_priorities(batch.indices, y - q_sa)
        self.updates += 1
        return loss

    def update_target(self) -> None:
        """theta^- <- theta (tau = 1, every C steps) or theta^- <- tau theta + (1 - tau) theta^-."""
        target, online = params_of(self.q_target), params_of(self.q)
        if self.cfg.tau >= 1.0:
            hard_update(target, online)
        else:
            polyak_update(target, online, self.cfg.tau)

    # SPEED PATH (rlf.agents.fast; tests/py/test_agents_speed_paths.py: equal to act) -----
    def act1(self, obs: np.ndarray, epsilon: float) -> int:
        """:meth:`act` for one observation ``(1, obs_dim)``: the same draws, a Python int."""
        return act1(self.q, self.rng, self.n_actions, obs, epsilon)


def _add_n_step(
    buffer: ReplayBuffer, pending: list, sar: tuple, next_obs: np.ndarray,
    terminal: bool, episode_over: bool, n: int, gamma: float,
) -> None:
    """Queue ``(s, a, r)``; store each n-step transition once its n rewards (or the end) are known.

    Example (gamma 0.5, n 2; the episode terminates after three steps):
        >>> buf = ReplayBuffer(8, obs_dim=1); q = []
        >>> for t in range(3):
        ...     _add_n_step(buf, q, (np.array([t]), 0, 1.0), np.array([t + 1]), t == 2, t == 2, 2, 0.5)
        >>> buf.obs[:3, 0].tolist(), buf.rewards[:3].tolist(), buf.next_obs[:3, 0].tolist(), buf.terminated[:3].tolist()
        ([0.0, 1.0, 2.0], [1.5, 1.5, 1.0], [2.0, 3.0, 3.0], [0.0, 1.0, 1.0])
    """
    pending.append(sar)
    if episode_over and terminal:  # every queued start sees the end: no bootstrap
        for j in range(len(pending)):
            ret = sum(r * gamma**k for k, (_, _, r) in enumerate(pending[j:]))
            buffer.add(pending[j][0], pending[j][1], ret, next_obs, True)
        pending.clear()
        return
    if len(pending) == n:
        ret = sum(r * gamma**k for k, (_, _, r) in enumerate(pending))
        buffer.add(pending[0][0], pending[0][1], ret, next_obs, False)
        pending.pop(0)
    if episode_over:  # truncated: the shorter tails would need gamma^k < gamma^n; not stored
        pending.clear()


def train_dqn(
    cfg: DQNConfig | None = None,
    *,
    env_fn: Callable[[], Any] | None = None,
    callback: Callback | None = None,
    stop: StopFlag | None = None,
) -> TrainResult:
    """Train DQN (or a variant) and return a :class:`TrainResult`.

    Example:
        >>> res = train_dqn(DQNConfig(total_steps=300, learning_starts=100, threshold=None))
        >>> res.steps, res.updates > 0, res.stopped_by
        (300, True, 'budget')
    """
    cfg = cfg or DQNConfig()
    name = "dqn" + ("-double" if cfg.double else "") + ("-dueling" if cfg.dueling else "") + (
        "-per" if cfg.prioritized else "") + (f"-bug[{cfg.bug}]" if cfg.bug else "")
    run = Run.start(cfg, DQNAgent, name, env_fn=env_fn, callback=callback, stop=stop)
    rng, pool, agent, result, mon = run.rng, run.pool, run.agent, run.result, run.monitor
    anneal_steps = cfg.lr_anneal_steps or cfg.total_steps
    n_step = cfg.n_step
    if n_step < 1:
        raise ValueError(f"n_step must be >= 1, got {n_step}")
    pending: list[tuple[np.ndarray, int, float]] = []  # the last n-1 (s, a, r) not yet stored
    obs = pool.reset()
    step = 0
    while not mon.check(step):
        epsilon = linear_schedule(cfg.start_epsilon, cfg.end_epsilon, cfg.exploration_steps, step)
        action = agent.act1(obs, epsilon)
        next_obs, reward, term, trunc, final_obs = pool.step1(action)
        step += 1
        # ALGO LOGIC: store s' = the true final observation; flag only real terminations.
        done_flag = term if cfg.bootstrap_on_truncation else (term or trunc)
        if n_step == 1:
            agent.buffer.add(obs[0], action, reward, final_obs[0], done_flag)
        else:
            _add_n_step(agent.buffer, pending, (obs[0], action, reward), final_obs[0],
                        done_flag, term or trunc, n_step, cfg.gamma)
        obs = next_obs

        if step > cfg.learning_starts and step % cfg.train_every == 0:
            if cfg.anneal_lr:
                agent.opt.lr = cfg.learning_rate * linear_schedule(1.0, cfg.lr_end_fraction, anneal_steps, step)
            for _ in range(cfg.gradient_steps):
                if cfg.prioritized:
                    beta = linear_schedule(cfg.per_beta0, 1.0, cfg.total_steps, step)
                    batch = agent.buffer.sample(cfg.batch_size, rng, beta=beta)
                else:
                    batch = agent.buffer.sample(cfg.batch_size, rng)
                result.losses.append(agent.update(batch))
        if step % cfg.target_update_every == 0:  # tau < 1 with every=1: Polyak each step
            agent.update_target()
        for _, ret, length in pool.finished:
            mon.episode(ret, length, step, epsilon=epsilon)
    result.extra["epsilon"] = epsilon if step else cfg.start_epsilon
    return run.finish(step)
