"""Schedules and exploration strategies for tabular control (S&B 2nd ed. 2.2-2.7, 6.4-6.6).

Schedules map the episode index (0, 1, 2, ...) to a number -- an epsilon, a
temperature or a step size.  They are tiny frozen dataclasses, so they print
nicely in a notebook and can be compared and reused::

    >>> ExponentialDecay(1.0, 0.995, 0.01)(0), ExponentialDecay(1.0, 0.995, 0.01)(10_000)
    (1.0, 0.01)

Exploration strategies only *describe* how to pick actions; the TD kernels in
:mod:`rlf.tabular.td` implement them inline (one Python branch per step) for speed.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

__all__ = [
    "UCB",
    "Boltzmann",
    "Constant",
    "EpsilonGreedy",
    "Explorer",
    "ExponentialDecay",
    "LinearDecay",
    "Schedule",
    "VisitCountDecay",
    "as_schedule",
    "softmax_probs",
]


# ── Schedules: episode index -> value ────────────────────────────────────────
@dataclass(frozen=True)
class Constant:
    """Always the same value.

    Example:
        >>> Constant(0.1)(123)
        0.1
    """

    value: float

    def __call__(self, episode: int) -> float:
        return float(self.value)


@dataclass(frozen=True)
class LinearDecay:
    """Straight line from ``start`` to ``end`` over ``duration`` episodes, then flat.

    Example:
        >>> s = LinearDecay(1.0, 0.0, 10)
        >>> s(0), s(5), s(10), s(99)
        (1.0, 0.5, 0.0, 0.0)
    """

    start: float
    end: float
    duration: int

    def __call__(self, episode: int) -> float:
        frac = min(1.0, episode / self.duration) if self.duration > 0 else 1.0
        return float(self.start + (self.end - self.start) * frac)


@dataclass(frozen=True)
class ExponentialDecay:
    """``max(minimum, start * decay ** episode)`` -- the chapter's ``epsilon *= 0.995``.

    Example:
        >>> s = ExponentialDecay(1.0, 0.5, 0.1)
        >>> s(0), s(1), s(2), s(10)
        (1.0, 0.5, 0.25, 0.1)
    """

    start: float
    decay: float
    minimum: float = 0.0

    def __call__(self, episode: int) -> float:
        return float(max(self.minimum, self.start * self.decay**episode))


@dataclass(frozen=True)
class VisitCountDecay:
    """A *per state-action* step size ``max(minimum, scale / n(s, a) ** power)``.

    ``n(s, a)`` counts the updates of that entry (1 for the first).  With
    ``0.5 < power <= 1`` and ``minimum = 0`` the sequence satisfies the
    Robbins-Monro conditions sum(alpha) = inf, sum(alpha^2) < inf of S&B eq. (2.7),
    under which Q-learning converges to q* (chapter exercise B8).  ``power=1`` gives
    the sample average.  Only meaningful as the ``alpha`` of the TD kernels.

    Example:
        >>> VisitCountDecay(1.0, 1.0).at(4), VisitCountDecay(1.0, 0.5, 0.3).at(100)
        (0.25, 0.3)
    """

    scale: float = 1.0
    power: float = 0.8
    minimum: float = 0.0

    def at(self, n: int) -> float:
        """Step size for the n-th update (n >= 1) of an entry."""
        return float(max(self.minimum, self.scale / n**self.power))


Schedule = Constant | LinearDecay | ExponentialDecay | Callable[[int], float]


def as_schedule(value: float | Schedule) -> Callable[[int], float]:
    """Wrap a plain number as :class:`Constant`; pass schedules through.

    Example:
        >>> as_schedule(0.5)(7), as_schedule(LinearDecay(1, 0, 2))(1)
        (0.5, 0.5)
    """
    if isinstance(value, (int, float)):
        return Constant(float(value))
    if callable(value):
        return value
    raise TypeError(f"expected a number or a schedule, got {value!r}")


# ── Exploration strategies ───────────────────────────────────────────────────
@dataclass(frozen=True)
class EpsilonGreedy:
    """Random action with probability epsilon, else greedy (S&B section 2.2).

    Args:
        epsilon: a number or a schedule over episodes.
        tie_break: ``"random"`` picks uniformly among maximal actions (recommended:
            with an all-zero initial table ``"first"`` always picks action 0);
            ``"first"`` mimics ``np.argmax``.

    Example:
        >>> EpsilonGreedy(ExponentialDecay(1.0, 0.995, 0.01)).value(1000)
        0.01
    """

    epsilon: float | Schedule = 0.1
    tie_break: str = "random"

    def value(self, episode: int) -> float:
        """Epsilon in this episode."""
        return as_schedule(self.epsilon)(episode)


@dataclass(frozen=True)
class Boltzmann:
    """Softmax exploration ``pi(a|s) ~ exp(q(s,a) / tau)`` (S&B section 2.8, chapter 19.7).

    Args:
        temperature: tau, a number or a schedule over episodes (> 0).

    Example:
        >>> Boltzmann(LinearDecay(1.0, 0.1, 100)).value(50)
        0.55
    """

    temperature: float | Schedule = 1.0

    def value(self, episode: int) -> float:
        """Temperature in this episode."""
        return as_schedule(self.temperature)(episode)


@dataclass(frozen=True)
class UCB:
    """Count-based upper confidence bound ``q(s,a) + c * sqrt(ln N(s) / N(s,a))`` (S&B 2.7).

    Untried actions of a state are taken first (lowest index first).  Counts are
    per state and grow with every selection.

    Example:
        >>> UCB(c=0.5).value(0)
        0.5
    """

    c: float = 1.0

    def value(self, episode: int) -> float:
        """The exploration constant c (constant over episodes)."""
        return float(self.c)


Explorer = EpsilonGreedy | Boltzmann | UCB


def softmax_probs(row: list[float], tau: float) -> list[float]:
    """Numerically stable softmax of a Python list with temperature ``tau``.

    Example:
        >>> [round(p, 4) for p in softmax_probs([0.0, math.log(3.0)], 1.0)]
        [0.25, 0.75]
    """
    m = max(row)
    ex = [math.exp((x - m) / tau) for x in row]
    z = sum(ex)
    return [e / z for e in ex]
