"""Shared plumbing for the deep-RL agents: environments, stopping, results, schedules.

Nothing here is algorithm-specific. The agents' own modules (``dqn.py``, ``reinforce.py``,
``a2c.py``, ``ppo.py``) import these helpers and keep the algorithm in view.

Gymnasium's episode-end semantics (the heart of correct bootstrapping):

* ``terminated``: the MDP reached a terminal state (the pole fell). The value of the next state
  is 0 by definition: **never bootstrap**.
* ``truncated``: the episode was cut by a time limit (CartPole-v1: 500 steps). The next state is
  an ordinary state whose value is *not* 0: **bootstrap** from ``V(s')`` / ``max Q(s', .)``.

:class:`EnvPool` therefore hands back the true final observation of an episode separately
from the first observation of the next one.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from .fast import gym_make_step

__all__ = [
    "StopFlag",
    "TrainResult",
    "EnvPool",
    "Monitor",
    "Run",
    "linear_schedule",
    "make_env_fn",
    "Callback",
]

Callback = Callable[[dict[str, Any]], "bool | None"]


class StopFlag:
    """A flag a UI (button, widget) can set to stop training cooperatively.

    Kernel interrupts do not reach Pyodide workers, so every training loop polls this flag
    (and its step budget) instead.

    Example:
        >>> flag = StopFlag(); bool(flag)
        False
        >>> flag.set(); bool(flag)
        True
    """

    def __init__(self) -> None:
        self.stopped = False

    def set(self) -> None:
        """Ask the running loop to stop at its next check."""
        self.stopped = True

    def clear(self) -> None:
        """Reset the flag so it can be reused."""
        self.stopped = False

    def __bool__(self) -> bool:
        return self.stopped


@dataclass
class TrainResult:
    """What every ``train_*`` function returns.

    ``steps_to_threshold`` is the environment step (summed over parallel envs) at which the
    mean of the last 100 finished training episodes first reached the threshold (475 for
    CartPole-v1), or ``None``.
    """

    agent: str
    """Algorithm name."""
    seed: int
    """Seed of the run."""
    episode_returns: list[float] = field(default_factory=list)
    """Undiscounted return of every finished training episode, in order of completion."""
    episode_lengths: list[int] = field(default_factory=list)
    """Length of every finished training episode."""
    episode_end_steps: list[int] = field(default_factory=list)
    """Global step count at which each episode finished."""
    losses: list[float] = field(default_factory=list)
    """One loss value per update."""
    steps: int = 0
    """Environment steps taken (all envs)."""
    updates: int = 0
    """Gradient updates made."""
    wall_time: float = 0.0
    """Seconds spent in ``train``."""
    steps_to_threshold: int | None = None
    """First step with mean of the last 100 returns >= threshold."""
    seconds_to_threshold: float | None = None
    """Wall time at that step."""
    stopped_by: str = "budget"
    """``"budget"``, ``"threshold"``, ``"callback"`` or ``"stop_flag"``."""
    extra: dict[str, Any] = field(default_factory=dict)
    """Algorithm-specific diagnostics."""
    model: Any = field(default=None, repr=False, compare=False)
    """The trained agent object (networks); not part of :meth:`to_dict`."""

    def mean_last(self, n: int = 100) -> float:
        """Mean return of the last ``n`` finished episodes (nan if none)."""
        return float(np.mean(self.episode_returns[-n:])) if self.episode_returns else float("nan")

    def to_dict(self) -> dict[str, Any]:
        """Plain-Python dict (JSON-serialisable) of the result."""
        model, self.model = self.model, None
        try:
            return asdict(self)
        finally:
            self.model = model


def make_env_fn(env_id: str = "CartPole-v1", **kwargs: Any) -> Callable[[], Any]:
    """Factory ``() -> gymnasium.make(env_id, **kwargs)`` (imports gymnasium lazily)."""

    def _make() -> Any:
        import gymnasium as gym

        return gym.make(env_id, **kwargs)

    return _make


class EnvPool:
    """``n`` independent Gymnasium environments stepped in lockstep, with same-step autoreset.

    Each sub-environment is a genuine ``gymnasium.make`` instance, so dynamics, time limits and
    RNG streams are exactly Gymnasium's; env ``i`` is seeded once with ``seed + i``.

    :meth:`step` returns ``(obs, rewards, terminated, truncated, final_obs)`` where ``obs`` holds
    the first observation of a new episode for envs that just finished and ``final_obs`` the
    true last observation ``s'`` of the finished episode (for the others it equals ``obs``).

    Example:
        >>> pool = EnvPool(make_env_fn("CartPole-v1"), 2, seed=0)
        >>> obs = pool.reset(); obs.shape
        (2, 4)
        >>> obs, r, term, trunc, final = pool.step(np.array([0, 1])); r.tolist()
        [1.0, 1.0]
    """

    def __init__(self, env_fn: Callable[[], Any], num_envs: int = 1, *, seed: int = 0) -> None:
        self.envs = [env_fn() for _ in range(num_envs)]
        self.num_envs = num_envs
        self.seed = seed
        space = self.envs[0].observation_space
        self.obs_dim = int(np.prod(space.shape))
        self.n_actions = int(self.envs[0].action_space.n)
        # Python lists, not numpy arrays: per-step bookkeeping of one env is a few scalar
        # updates, and a numpy scalar update costs ~4 us in Pyodide against ~0.1 us for a float.
        self.ep_returns = [0.0] * num_envs
        self.ep_lengths = [0] * num_envs
        self.finished: list[tuple[int, float, int]] = []
        self._fast: tuple | bool | None = None  # step1's speed path: see fast.gym_make_step

    def reset(self) -> np.ndarray:
        """Reset all envs with their seeds; returns stacked observations ``(n, obs_dim)``."""
        obs = [env.reset(seed=self.seed + i)[0] for i, env in enumerate(self.envs)]
        self.ep_returns = [0.0] * self.num_envs
        self.ep_lengths = [0] * self.num_envs
        return np.asarray(obs, dtype=np.float64).reshape(self.num_envs, -1)

    def step(self, actions: Sequence[int] | np.ndarray):
        """Step every env; finished envs are reset immediately (see class doc)."""
        obs, final, rew, term, trunc = [], [], [], [], []
        self.finished = []
        returns, lengths = self.ep_returns, self.ep_lengths
        for i, (env, a) in enumerate(zip(self.envs, actions.tolist() if isinstance(actions, np.ndarray) else actions)):
            o, r, te, tr, _ = env.step(int(a))
            rew.append(r)
            term.append(te)
            trunc.append(tr)
            final.append(o)
            returns[i] += r
            lengths[i] += 1
            if te or tr:
                self.finished.append((i, float(returns[i]), lengths[i]))
                returns[i] = 0.0
                lengths[i] = 0
                o, _ = env.reset()
            obs.append(o)
        n = self.num_envs
        return (np.asarray(obs, dtype=np.float64).reshape(n, -1), np.asarray(rew, dtype=np.float64),
                np.asarray(term, dtype=bool), np.asarray(trunc, dtype=bool),
                np.asarray(final, dtype=np.float64).reshape(n, -1))

    def step1(self, action: int) -> tuple[np.ndarray, float, bool, bool, np.ndarray]:
        """:meth:`step` for a pool of one env, with Python scalars: ``(obs, r, term, trunc, final_obs)``.

        Same env calls, same values (``obs``/``final_obs`` of shape ``(1, obs_dim)``), without
        the four small arrays :meth:`step` builds per step: each costs microseconds in Pyodide,
        which DQN's one-env loop pays at every step. When only ``gymnasium.make``'s own wrappers
        wrap the env, it steps the env itself and counts the time limit here
        (:func:`rlf.agents.fast.gym_make_step`).

        Example:
            >>> pool = EnvPool(make_env_fn("CartPole-v1"), 1, seed=0); _ = pool.reset()
            >>> obs, r, term, trunc, final = pool.step1(1); obs.shape, r, term, final is obs
            ((1, 4), 1.0, False, True)
        """
        env = self.envs[0]
        if self._fast is None:
            self._fast = fast = gym_make_step(env)
        else:
            fast = self._fast
        if fast:  # gym.make's own three wrappers only: their bookkeeping here, the same values
            o, r, te, tr, _ = fast[0](action)
            tr = tr or self.ep_lengths[0] + 1 >= fast[1]
        else:
            o, r, te, tr, _ = env.step(action)
        self.ep_returns[0] += r
        self.ep_lengths[0] += 1
        final = np.asarray(o, dtype=np.float64).reshape(1, -1)
        if te or tr:
            self.finished = [(0, float(self.ep_returns[0]), self.ep_lengths[0])]
            self.ep_returns[0] = 0.0
            self.ep_lengths[0] = 0
            o, _ = env.reset()
            return np.asarray(o, dtype=np.float64).reshape(1, -1), float(r), bool(te), bool(tr), final
        if self.finished:
            self.finished = []
        return final, float(r), bool(te), bool(tr), final

    def close(self) -> None:
        """Close all envs."""
        for env in self.envs:
            env.close()


def linear_schedule(start: float, end: float, duration: float, t: float) -> float:
    """Linear interpolation from ``start`` to ``end`` over ``duration``, then constant.

    Example:
        >>> [linear_schedule(1.0, 0.1, 10, t) for t in (0, 5, 10, 20)]
        [1.0, 0.55, 0.1, 0.1]
    """
    if duration <= 0:
        return end
    frac = min(max(t / duration, 0.0), 1.0)
    return end if frac >= 1.0 else start + frac * (end - start)


class Monitor:
    """Bookkeeping shared by all training loops: episodes, threshold, callback, stopping.

    Args:
        result: the :class:`TrainResult` being filled.
        total_steps: step budget.
        threshold: mean-of-last-100 return that counts as solved.
        stop_at_threshold: end training as soon as the threshold is reached.
        callback: ``callback(info) -> bool | None`` called after every finished episode; return
            ``True`` to stop. ``info`` has ``step``, ``episode``, ``return``, ``length``,
            ``mean100``, ``loss`` (last), ``elapsed`` plus agent-specific keys.
        stop: a :class:`StopFlag` polled at every check.
        window: episodes in the moving mean (100 for Gymnasium's CartPole criterion).
    """

    def __init__(
        self,
        result: TrainResult,
        *,
        total_steps: int,
        threshold: float | None = 475.0,
        stop_at_threshold: bool = True,
        callback: Callback | None = None,
        stop: StopFlag | None = None,
        window: int = 100,
    ) -> None:
        self.r = result
        self.total_steps = total_steps
        self.threshold = threshold
        self.stop_at_threshold = stop_at_threshold
        self.callback = callback
        self.stop = stop
        self.window = window
        self.t0 = time.perf_counter()
        self._sum = 0.0  # running sum of the last `window` returns
        self.done = False

    @property
    def elapsed(self) -> float:
        return time.perf_counter() - self.t0

    def episode(self, ret: float, length: int, step: int, **info: Any) -> None:
        """Record one finished episode at global ``step``; may set :attr:`done`."""
        r = self.r
        r.episode_returns.append(ret)
        r.episode_lengths.append(length)
        r.episode_end_steps.append(step)
        self._sum += ret
        if len(r.episode_returns) > self.window:
            self._sum -= r.episode_returns[-self.window - 1]
        n = min(len(r.episode_returns), self.window)
        mean = self._sum / n
        if (
            self.threshold is not None
            and r.steps_to_threshold is None
            and n == self.window
            and mean >= self.threshold
        ):
            r.steps_to_threshold = step
            r.seconds_to_threshold = self.elapsed
            if self.stop_at_threshold:
                self._finish("threshold")
        if self.callback is not None:
            payload = {
                "step": step,
                "episode": len(r.episode_returns),
                "return": ret,
                "length": length,
                "mean100": mean,
                "loss": r.losses[-1] if r.losses else None,
                "elapsed": self.elapsed,
                **info,
            }
            if self.callback(payload):
                self._finish("callback")

    def check(self, step: int) -> bool:
        """True when the loop must stop now (budget, flag, callback or threshold)."""
        if not self.done:
            if self.stop is not None and self.stop:
                self._finish("stop_flag")
            elif step >= self.total_steps:
                self._finish("budget")
        return self.done

    def _finish(self, reason: str) -> None:
        if not self.done:
            self.done = True
            self.r.stopped_by = reason

    def close(self, step: int) -> TrainResult:
        """Stamp steps and wall time on the result and return it."""
        self.r.steps = step
        self.r.wall_time = self.elapsed
        return self.r


@dataclass
class Run:
    """What every ``train_*`` function sets up before its loop and hands back after it.

    Example:
        >>> from rlf.agents.a2c import A2CAgent, A2CConfig
        >>> run = Run.start(A2CConfig(total_steps=0), A2CAgent, "a2c", num_envs=2)
        >>> run.pool.num_envs, run.result.agent, run.finish(0).stopped_by
        (2, 'a2c', 'budget')
    """

    rng: np.random.Generator
    """The run's one RNG (``default_rng(cfg.seed)``): networks, actions, minibatches."""
    pool: EnvPool
    """The environments, env ``i`` seeded with ``cfg.seed + i``."""
    agent: Any
    """The algorithm's agent, built as ``agent_cls(cfg, obs_dim, n_actions, rng)``."""
    result: TrainResult
    """What the run returns."""
    monitor: Monitor
    """Episodes, threshold, callback and stopping."""

    @classmethod
    def start(
        cls,
        cfg: Any,
        agent_cls: Callable[..., Any],
        name: str,
        *,
        num_envs: int = 1,
        env_fn: Callable[[], Any] | None = None,
        callback: Callback | None = None,
        stop: StopFlag | None = None,
    ) -> Run:
        """Seed the RNG, make the envs and the agent, in that order; start the clock."""
        rng = np.random.default_rng(cfg.seed)
        pool = EnvPool(env_fn or make_env_fn(cfg.env_id), num_envs, seed=cfg.seed)
        agent = agent_cls(cfg, pool.obs_dim, pool.n_actions, rng)
        result = TrainResult(agent=name, seed=cfg.seed)
        monitor = Monitor(result, total_steps=cfg.total_steps, threshold=cfg.threshold,
                          stop_at_threshold=cfg.stop_at_threshold, callback=callback, stop=stop)
        return cls(rng, pool, agent, result, monitor)

    def finish(self, step: int) -> TrainResult:
        """Put the agent and its update count on the result, close the envs; the result."""
        self.result.updates = self.agent.updates
        self.result.model = self.agent
        self.pool.close()
        return self.monitor.close(step)
