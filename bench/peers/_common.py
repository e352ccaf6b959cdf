"""What the PyTorch peers of ``bench/deep_bench.py`` share: the solved criterion and the row.

No torch import here, so the bookkeeping is unit-tested without torch
(``tests/py/test_bench_peers.py``).

"Solved" is the one of ``rlf.agents.common.Monitor``: the mean of the last 100 finished
*training* episode returns first reaches 475, counted only once 100 episodes have finished; the
step is the number of environment steps taken so far, summed over parallel environments.
"""

from __future__ import annotations

import os
import platform
import time
from collections import deque
from typing import Any

THRESHOLD = 475.0
WINDOW = 100


class Mean100:
    """Running mean of the last ``window`` episode returns and the first time it crosses ``threshold``.

    Example:
        >>> m = Mean100(threshold=2.0, window=2, t0=0.0)
        >>> [m.episode(r, step=s, now=s / 10) for r, s in [(1.0, 10), (3.0, 20), (1.0, 30)]]
        [False, True, False]
        >>> m.steps_to_threshold, m.seconds_to_threshold, m.mean, m.best_mean
        (20, 2.0, 2.0, 2.0)
    """

    def __init__(self, threshold: float = THRESHOLD, window: int = WINDOW, t0: float | None = None) -> None:
        self.threshold = threshold
        self.window = window
        self.t0 = time.perf_counter() if t0 is None else t0
        self.returns: deque[float] = deque(maxlen=window)
        self.episodes = 0
        self.steps_to_threshold: int | None = None
        self.seconds_to_threshold: float | None = None
        self.best_mean: float | None = None

    @property
    def mean(self) -> float | None:
        return sum(self.returns) / len(self.returns) if self.returns else None

    @property
    def solved(self) -> bool:
        return self.steps_to_threshold is not None

    def episode(self, ret: float, *, step: int, now: float | None = None) -> bool:
        """Record one finished episode at environment step ``step``; True on the first crossing."""
        self.returns.append(float(ret))
        self.episodes += 1
        if len(self.returns) < self.window:
            return False
        mean = self.mean
        self.best_mean = mean if self.best_mean is None else max(self.best_mean, mean)
        if self.solved or mean < self.threshold:
            return False
        self.steps_to_threshold = int(step)
        self.seconds_to_threshold = (time.perf_counter() if now is None else now) - self.t0
        return True


def load_average() -> list[float] | None:
    """The 1, 5 and 15 minute load averages (the machine is shared), or None where unknown."""
    try:
        return [round(x, 2) for x in os.getloadavg()]
    except (AttributeError, OSError):
        return None


def peer_row(
    agent: str,
    seed: int,
    tracker: Mean100,
    *,
    total_steps: int,
    seconds: float,
    ours: str,
    torch_threads: int,
    load_start: list[float] | None,
    versions: dict[str, str],
    **extra: Any,
) -> dict[str, Any]:
    """One result row: the keys of ``bench/deep_bench.py`` rows plus the peer's own.

    ``ours`` names the ``rlf.agents`` agent it is compared with (``"dqn"``, ``"ppo"``).

    Example:
        >>> m = Mean100(threshold=1.0, window=1, t0=0.0); _ = m.episode(1.0, step=5, now=0.5)
        >>> r = peer_row("x", 0, m, total_steps=5, seconds=0.61, ours="dqn", torch_threads=1,
        ...              load_start=None, versions={})
        >>> {k: r[k] for k in ("agent", "steps_to_475", "seconds_to_475", "peer", "runtime", "ours")}
        {'agent': 'x', 'steps_to_475': 5, 'seconds_to_475': 0.5, 'peer': True, 'runtime': 'cpython-torch', 'ours': 'dqn'}
    """
    return {
        "agent": agent,
        "seed": seed,
        "steps_to_475": tracker.steps_to_threshold,
        "seconds_to_475": None if tracker.seconds_to_threshold is None else round(tracker.seconds_to_threshold, 2),
        "total_steps": int(total_steps),
        "seconds": round(seconds, 2),
        "peer": True,
        "runtime": "cpython-torch",
        "ours": ours,
        "episodes": tracker.episodes,
        "best_mean100": None if tracker.best_mean is None else round(tracker.best_mean, 1),
        "torch_threads": torch_threads,
        "load_start": load_start,
        "load_end": load_average(),
        "python": platform.python_version(),
        **versions,
        **extra,
    }
