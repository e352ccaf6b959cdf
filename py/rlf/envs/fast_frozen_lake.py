"""FastFrozenLake: gymnasium's FrozenLake-v1, step for step, without the wrapper overhead.

``gymnasium.make("FrozenLake-v1")`` costs ~10 microseconds a step: three wrappers
(TimeLimit, OrderEnforcing, PassiveEnvChecker), then ``categorical_sample`` builds a
numpy array, takes its cumsum and an argmax.  In the browser (Pyodide) that is
the bottleneck of tabular Q-learning.  This class takes the *same* transition
lists from gymnasium's own ``FrozenLakeEnv`` (nothing is re-implemented) and
replays gymnasium's sampling rule with plain Python floats:

* the random stream is ``gymnasium.utils.seeding.np_random(seed)`` -- the generator
  gymnasium's ``Env.reset(seed=...)`` creates;
* ``reset`` consumes one uniform, ``step`` consumes one uniform, exactly like
  ``categorical_sample``: the outcome is the first index whose cumulative
  probability (``np.cumsum``, same float rounding) exceeds the uniform, or 0 if none;
* ``truncated`` follows the ``TimeLimit`` wrapper (``max_episode_steps=100`` for 4x4).

Uniforms are drawn from the generator in blocks (``Generator.random(n)`` yields the
same doubles as ``n`` single calls), so do not draw from ``env.np_random`` yourself
if you want the streams to stay in lock-step.  ``tests/py/test_envs_fast_frozen_lake.py``
checks equality with gymnasium over tens of thousands of steps.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium.envs.toy_text.frozen_lake import FrozenLakeEnv

__all__ = ["FastFrozenLake"]

_BLOCK = 512  # uniforms drawn per refill


class FastFrozenLake(gym.Env):
    """Drop-in, faster ``gymnasium.make("FrozenLake-v1", ...)`` (same outputs, same seeds).

    Args:
        desc: custom map (list of strings), as for FrozenLake.
        map_name: ``"4x4"`` or ``"8x8"`` (ignored if ``desc`` is given).
        is_slippery: slippery ice (the default, like gymnasium).
        success_rate: probability of moving in the intended direction when slippery.
        reward_schedule: rewards for reaching (goal, hole, frozen).
        max_episode_steps: TimeLimit; 100 like ``gymnasium.make("FrozenLake-v1", ...)``
            (whatever the map).  Pass 200 to mirror ``"FrozenLake8x8-v1"``; None disables it.

    Example:
        >>> import gymnasium as gym
        >>> fast, ref = FastFrozenLake(), gym.make("FrozenLake-v1")
        >>> fast.reset(seed=3) == ref.reset(seed=3)
        True
        >>> all(fast.step(a) == ref.step(a) for a in [1, 2, 2, 1, 0, 3, 1])
        True
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["ansi"], "render_fps": 4}

    def __init__(
        self,
        desc: Sequence[str] | None = None,
        map_name: str = "4x4",
        is_slippery: bool = True,
        success_rate: float = 1.0 / 3.0,
        reward_schedule: tuple[int, int, int] = (1, 0, 0),
        max_episode_steps: int | None = 100,
        render_mode: str | None = None,
    ) -> None:
        # The reference env supplies the dynamics: we never re-derive them.
        ref = FrozenLakeEnv(
            desc=desc,
            map_name=map_name,
            is_slippery=is_slippery,
            success_rate=success_rate,
            reward_schedule=reward_schedule,
        )
        self.desc = ref.desc
        self.nrow, self.ncol = ref.nrow, ref.ncol
        self.P = ref.P
        self.initial_state_distrib = ref.initial_state_distrib
        self.observation_space = ref.observation_space
        self.action_space = ref.action_space
        self.render_mode = render_mode
        self.max_episode_steps = max_episode_steps

        # Per (s, a): cumulative probabilities exactly as categorical_sample computes them.
        self._cum = [
            [np.cumsum([t[0] for t in self.P[s][a]]).tolist() for a in range(ref.action_space.n)]
            for s in range(ref.observation_space.n)
        ]
        self._out = [
            [
                [(int(t[1]), t[2], bool(t[3]), {"prob": t[0]}) for t in self.P[s][a]]
                for a in range(ref.action_space.n)
            ]
            for s in range(ref.observation_space.n)
        ]
        self._init_cum = np.cumsum(self.initial_state_distrib).tolist()
        self._buf: list[float] = []
        self._pos = 0
        self._elapsed = 0
        self.s = 0
        self.lastaction: int | None = None

    # ── random stream ────────────────────────────────────────────────────
    def _uniform(self) -> float:
        if self._pos >= len(self._buf):
            self._buf = self.np_random.random(_BLOCK).tolist()
            self._pos = 0
        u = self._buf[self._pos]
        self._pos += 1
        return u

    @staticmethod
    def _first_above(cum: list[float], u: float) -> int:
        # np.argmax(cum > u): first True, or 0 when all are False.
        for i, c in enumerate(cum):
            if c > u:
                return i
        return 0

    # ── Gymnasium API ────────────────────────────────────────────────────
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[int, dict[str, Any]]:
        super().reset(seed=seed)  # seeds self.np_random exactly like gymnasium's envs
        if seed is not None:
            self._buf, self._pos = [], 0
        self.s = self._first_above(self._init_cum, self._uniform())
        self.lastaction = None
        self._elapsed = 0
        return int(self.s), {"prob": 1}

    def step(self, action: int) -> tuple[int, Any, bool, bool, dict[str, Any]]:
        cum = self._cum[self.s][action]
        if len(cum) == 1:
            self._uniform()  # gymnasium draws a uniform even for a sure outcome
            i = 0
        else:
            i = self._first_above(cum, self._uniform())
        s2, reward, terminated, info = self._out[self.s][action][i]
        self.s, self.lastaction = s2, action
        self._elapsed += 1
        truncated = self.max_episode_steps is not None and self._elapsed >= self.max_episode_steps
        return s2, reward, terminated, truncated, dict(info)

    def render(self) -> str | None:
        """Text rendering like FrozenLake's ``ansi`` mode (agent shown as ``@``)."""
        if self.render_mode != "ansi":
            gym.logger.warn("FastFrozenLake.render() needs render_mode='ansi'")
            return None
        rows = [[c.decode("utf-8") for c in line] for line in self.desc.tolist()]
        row, col = divmod(self.s, self.ncol)
        rows[row][col] = "@"
        return "\n".join("".join(line) for line in rows)
