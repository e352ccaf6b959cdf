"""Deep RL agents in numpy: DQN family, REINFORCE, A2C and PPO, for CPython and Pyodide.

Every algorithm has a ``@dataclass`` config, an agent class whose update rule can be unit
tested on hand-built batches, and a ``train_*`` function returning a :class:`TrainResult`.
All training loops take ``callback(info) -> bool | None`` (return True to stop), a
:class:`StopFlag` and a step budget, since kernel interrupts do not work in the browser.

Example:
    >>> from rlf.agents import train
    >>> res = train("a2c", total_steps=400, threshold=None, seed=0)
    >>> res.steps, res.stopped_by
    (400, 'budget')
"""

from __future__ import annotations

from typing import Any

from .a2c import A2CAgent, A2CConfig, train_a2c
from .advantages import compute_gae, td_errors
from .common import EnvPool, Monitor, StopFlag, TrainResult, linear_schedule, make_env_fn
from .dqn import BUGS, DQNAgent, DQNConfig, DuelingQNet, train_dqn
from .ppo import PPOAgent, PPOConfig, clipped_surrogate, train_ppo
from .reinforce import ReinforceAgent, ReinforceConfig, train_reinforce
from .replay import Batch, PrioritizedReplayBuffer, ReplayBuffer, SumTree
from .rollout import ActorCritic, Rollout, collect_rollout

ALGORITHMS = {
    "dqn": (DQNConfig, train_dqn),
    "reinforce": (ReinforceConfig, train_reinforce),
    "a2c": (A2CConfig, train_a2c),
    "ppo": (PPOConfig, train_ppo),
}
"""Name -> (config class, train function)."""


def train(algo: str, config: Any = None, *, env_fn=None, callback=None, stop=None, **overrides: Any) -> TrainResult:
    """Train ``algo`` (``"dqn"``, ``"reinforce"``, ``"a2c"``, ``"ppo"``) with optional overrides.

    Args:
        algo: algorithm name (see :data:`ALGORITHMS`).
        config: a config instance; if None the defaults are used. ``overrides`` replace fields.
        env_fn: optional environment factory (default: ``gymnasium.make(config.env_id)``).
        callback: ``callback(info) -> bool | None``, called after every finished episode.
        stop: a :class:`StopFlag` the caller can set to stop.
    """
    if algo not in ALGORITHMS:
        raise ValueError(f"unknown algorithm {algo!r}; choose from {sorted(ALGORITHMS)}")
    cfg_cls, fn = ALGORITHMS[algo]
    cfg = config if config is not None else cfg_cls()
    if overrides:
        from dataclasses import replace

        cfg = replace(cfg, **overrides)
    return fn(cfg, env_fn=env_fn, callback=callback, stop=stop)


__all__ = [
    "train",
    "ALGORITHMS",
    "TrainResult",
    "StopFlag",
    "EnvPool",
    "Monitor",
    "make_env_fn",
    "linear_schedule",
    "DQNConfig",
    "DQNAgent",
    "DuelingQNet",
    "train_dqn",
    "BUGS",
    "ReplayBuffer",
    "PrioritizedReplayBuffer",
    "SumTree",
    "Batch",
    "ReinforceConfig",
    "ReinforceAgent",
    "train_reinforce",
    "A2CConfig",
    "A2CAgent",
    "train_a2c",
    "PPOConfig",
    "PPOAgent",
    "clipped_surrogate",
    "train_ppo",
    "ActorCritic",
    "Rollout",
    "collect_rollout",
    "compute_gae",
    "td_errors",
]
