"""k-armed bandit problems (Sutton & Barto 2nd ed., chapter 2).

Two views of the same thing:

* :class:`BanditTestbed` -- ``n_runs`` independent bandit problems stepped *together*
  with numpy (one row per run).  This is what the 10-armed testbed experiments of
  section 2.3 need: 2000 runs x 1000 steps is a 1000-iteration Python loop over
  arrays, not two million Python steps.
* :class:`KArmedBandit` -- a single problem as a ``gymnasium.Env`` (one dummy state,
  ``k`` actions), for code written against the Gymnasium API.

Arms are Gaussian (reward ~ N(mean, reward_std^2)) or Bernoulli (reward 1 with
probability ``mean``).  With ``drift_std > 0`` the means take an independent
Gaussian random-walk step after every pull (the non-stationary problem of
Exercise 2.5); Bernoulli means are clipped to [0, 1].
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, ClassVar, Literal

import gymnasium as gym
import numpy as np
from gymnasium import spaces

__all__ = ["BanditTestbed", "KArmedBandit"]

ArmKind = Literal["gaussian", "bernoulli"]


class BanditTestbed:
    """``n_runs`` independent k-armed bandits, pulled in lock-step.

    Args:
        means: arm means, shape (k,) (the same problem in every run) or (n_runs, k).
        kind: ``"gaussian"`` or ``"bernoulli"``.
        n_runs: number of independent runs (rows); inferred from a 2-D ``means``.
        reward_std: standard deviation of Gaussian rewards.
        drift_std: std of the random-walk step applied to every mean after each pull.
        seed: seed of the reward/drift generator (or pass ``rng``).
        rng: a ``numpy.random.Generator`` to use instead of ``seed``.

    Example:
        >>> tb = BanditTestbed([0.1, 0.9], kind="bernoulli", n_runs=3, seed=0)
        >>> tb.optimal_action().tolist(), tb.pull(np.array([1, 1, 0])).shape
        ([1, 1, 1], (3,))
    """

    def __init__(
        self,
        means: Sequence[float] | np.ndarray,
        kind: ArmKind = "gaussian",
        n_runs: int | None = None,
        reward_std: float = 1.0,
        drift_std: float = 0.0,
        seed: int | None = None,
        rng: np.random.Generator | None = None,
    ) -> None:
        if kind not in ("gaussian", "bernoulli"):
            raise ValueError("kind must be 'gaussian' or 'bernoulli'")
        m = np.asarray(means, dtype=float)
        if m.ndim == 1:
            m = np.tile(m, (1 if n_runs is None else int(n_runs), 1))
        elif n_runs is not None and m.shape[0] != n_runs:
            raise ValueError("means has a different number of rows than n_runs")
        if kind == "bernoulli" and (m.min() < 0 or m.max() > 1):
            raise ValueError("Bernoulli means must be probabilities in [0, 1]")
        self.kind: ArmKind = kind
        self.means = m.copy()
        self.n_runs, self.k = m.shape
        self.reward_std = float(reward_std)
        self.drift_std = float(drift_std)
        self.rng = rng if rng is not None else np.random.default_rng(seed)
        self._rows = np.arange(self.n_runs)

    @classmethod
    def gaussian_testbed(
        cls,
        k: int = 10,
        n_runs: int = 2000,
        seed: int | None = None,
        drift_std: float = 0.0,
        reward_std: float = 1.0,
    ) -> BanditTestbed:
        """The 10-armed testbed of S&B section 2.3: means ~ N(0, 1), rewards ~ N(mean, 1).

        With ``drift_std > 0`` all means start equal (at 0) and then random-walk, as in
        S&B Exercise 2.5.

        Example:
            >>> BanditTestbed.gaussian_testbed(n_runs=4, seed=1).means.shape
            (4, 10)
        """
        rng = np.random.default_rng(seed)
        means = np.zeros((n_runs, k)) if drift_std > 0 else rng.normal(0.0, 1.0, (n_runs, k))
        return cls(means, "gaussian", reward_std=reward_std, drift_std=drift_std, rng=rng)

    @classmethod
    def bernoulli_testbed(
        cls, k: int = 10, n_runs: int = 2000, seed: int | None = None, drift_std: float = 0.0
    ) -> BanditTestbed:
        """Bernoulli arms with success probabilities ~ Uniform(0, 1), one set per run.

        Example:
            >>> tb = BanditTestbed.bernoulli_testbed(k=3, n_runs=2, seed=0)
            >>> bool(((tb.means >= 0) & (tb.means <= 1)).all())
            True
        """
        rng = np.random.default_rng(seed)
        return cls(rng.random((n_runs, k)), "bernoulli", drift_std=drift_std, rng=rng)

    def optimal_action(self) -> np.ndarray:
        """(n_runs,) index of the best arm of every run (first one on ties)."""
        return self.means.argmax(axis=1)

    def regret(self, actions: np.ndarray) -> np.ndarray:
        """(n_runs,) expected regret ``max_a mean(a) - mean(action)`` of a pull."""
        return self.means.max(axis=1) - self.means[self._rows, actions]

    def pull(self, actions: np.ndarray) -> np.ndarray:
        """Pull one arm in every run; returns the (n_runs,) rewards, then drifts the means.

        Args:
            actions: (n_runs,) integer arm indices.

        Returns:
            (n_runs,) float rewards.
        """
        mu = self.means[self._rows, actions]
        if self.kind == "gaussian":
            rewards = mu + self.reward_std * self.rng.standard_normal(self.n_runs)
        else:
            rewards = (self.rng.random(self.n_runs) < mu).astype(float)
        if self.drift_std > 0:
            self.means += self.drift_std * self.rng.standard_normal(self.means.shape)
            if self.kind == "bernoulli":
                np.clip(self.means, 0.0, 1.0, out=self.means)
        return rewards


class KArmedBandit(gym.Env):
    """One k-armed bandit as a Gymnasium env (a single state 0; ``k`` actions).

    ``step`` never terminates; use ``max_episode_steps`` for truncation.  ``info``
    holds ``"optimal"`` (was the pulled arm a best one?) and ``"regret"``.

    Args:
        means: the arm means (fixed at construction; ``reset`` restores them).
        kind: ``"gaussian"`` or ``"bernoulli"``.
        reward_std: std of Gaussian rewards.
        drift_std: random-walk std of the means after every pull (non-stationary).
        max_episode_steps: truncate after this many pulls (None: never).

    Example:
        >>> env = KArmedBandit([0.0, 1.0], kind="bernoulli")
        >>> env.reset(seed=0)
        (0, {})
        >>> obs, r, term, trunc, info = env.step(1)
        >>> r, term, info["optimal"]
        (1.0, False, True)
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": []}

    def __init__(
        self,
        means: Sequence[float],
        kind: ArmKind = "gaussian",
        reward_std: float = 1.0,
        drift_std: float = 0.0,
        max_episode_steps: int | None = None,
    ) -> None:
        if kind not in ("gaussian", "bernoulli"):
            raise ValueError("kind must be 'gaussian' or 'bernoulli'")
        self.kind: ArmKind = kind
        self.initial_means = np.asarray(means, dtype=float).copy()
        self.means = self.initial_means.copy()
        self.k = len(self.initial_means)
        self.reward_std = float(reward_std)
        self.drift_std = float(drift_std)
        self.max_episode_steps = max_episode_steps
        self.observation_space = spaces.Discrete(1)
        self.action_space = spaces.Discrete(self.k)
        self._t = 0

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[int, dict[str, Any]]:
        super().reset(seed=seed)
        self.means = self.initial_means.copy()
        self._t = 0
        return 0, {}

    def step(self, action: int) -> tuple[int, float, bool, bool, dict[str, Any]]:
        a = int(action)
        mu = self.means[a]
        best = self.means.max()
        info = {"optimal": bool(mu >= best), "regret": float(best - mu)}
        if self.kind == "gaussian":
            reward = float(mu + self.reward_std * self.np_random.standard_normal())
        else:
            reward = float(self.np_random.random() < mu)
        if self.drift_std > 0:
            self.means += self.drift_std * self.np_random.standard_normal(self.k)
            if self.kind == "bernoulli":
                np.clip(self.means, 0.0, 1.0, out=self.means)
        self._t += 1
        truncated = self.max_episode_steps is not None and self._t >= self.max_episode_steps
        return 0, reward, False, truncated, info
