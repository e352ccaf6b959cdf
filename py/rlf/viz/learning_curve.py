"""Payload builders for learning curves (``rlf.viz.learning-curve/1``) and their streaming
deltas (``rlf.viz.learning-curve-delta/1``).

>>> p = learning_curve_payload({"return": [0, 1, 2, 3], "epsilon": [1.0, 0.5, 0.25, 0.125]},
...                            window=2)
>>> [s["name"] for s in p["streams"]], p["streams"][0]["running_mean"]
(['return', 'epsilon'], [0.0, 0.5, 1.5, 2.5])
>>> rec = LearningCurveRecorder(window=2)
>>> rec.append(**{"return": 1.0}); rec.append(**{"return": 3.0})
>>> rec.delta()["streams"]["return"]["running_mean"]
[1.0, 2.0]
>>> rec.delta()["streams"]["return"]["y"]
[]
"""

from __future__ import annotations

from typing import Mapping, Sequence

import numpy as np

from ._common import SCHEMAS, num, nums

#: Known stream names -> (panel, label). Unknown streams get a panel of their own.
KNOWN_STREAMS = {
    "return": ("return", "Episode return"),
    "length": ("length", "Episode length"),
    "epsilon": ("schedule", "\u03b5 (exploration)"),
    "temperature": ("schedule", "Temperature \u03c4"),
    "lr": ("schedule", "Learning rate"),
    "loss": ("loss", "Loss"),
}
PANEL_TITLES = {"return": "Return", "length": "Episode length", "schedule": "Schedule",
                "loss": "Loss"}


def running_mean(y: Sequence[float], window: int) -> np.ndarray:
    """Trailing mean over the last ``window`` values (fewer at the start).

    >>> running_mean([2, 4, 6, 8], 3).tolist()
    [2.0, 3.0, 4.0, 6.0]
    """
    if window < 1:
        raise ValueError(f"window must be >= 1, got {window}")
    y = np.asarray(y, dtype=float)
    c = np.concatenate([[0.0], np.cumsum(y)])
    i = np.arange(1, y.size + 1)
    lo = np.maximum(0, i - window)
    return (c[i] - c[lo]) / (i - lo)


def _meta(name: str) -> tuple[str, str]:
    return KNOWN_STREAMS.get(name, (name, name))


def _x_for(name: str, n: int, x) -> np.ndarray:
    if x is None:
        return np.arange(1, n + 1)
    xs = x[name] if isinstance(x, Mapping) else x
    xs = np.asarray(xs)
    if xs.shape != (n,):
        raise ValueError(f"x for stream {name!r} has shape {xs.shape}, expected ({n},)")
    return xs


def _x_list(xs: np.ndarray) -> list:
    if np.issubdtype(xs.dtype, np.integer):
        return [int(v) for v in xs]
    return nums(xs)


def learning_curve_payload(
    streams: Mapping[str, Sequence[float]],
    window: int = 20,
    x=None,
    smooth: Sequence[str] = ("return", "length"),
    title: str = "Learning curves",
    x_label: str = "episode",
) -> dict:
    """Build a ``rlf.viz.learning-curve/1`` payload.

    streams: name -> values, e.g. {"return": [...], "epsilon": [...], "loss": [...]};
    window: running-mean window for the streams named in ``smooth``; x: None (1..n), one
    shared sequence, or name -> sequence (e.g. loss logged per update step).
    """
    if not streams:
        raise ValueError("learning_curve_payload needs at least one stream")
    out, panels = [], []
    for name, ys in streams.items():
        y = np.asarray(ys, dtype=float)
        if y.ndim != 1:
            raise ValueError(f"stream {name!r} must be 1-D, got shape {y.shape}")
        panel, label = _meta(name)
        if panel not in panels:
            panels.append(panel)
        xs = _x_for(name, y.size, x)
        out.append({
            "name": str(name),
            "label": label,
            "panel": panel,
            "x": _x_list(xs),
            "y": nums(y) if y.size else [],
            "running_mean": (nums(running_mean(y, window)) if y.size else [])
            if name in smooth else None,
        })
    return {
        "schema": SCHEMAS["learning-curve"],
        "title": str(title),
        "x_label": str(x_label),
        "window": int(window),
        "panels": [{"id": p, "title": PANEL_TITLES.get(p, p)} for p in panels],
        "streams": out,
    }


def learning_curve_delta(
    streams: Mapping[str, Sequence[float]],
    start: int | Mapping[str, int],
    window: int = 20,
    x=None,
    smooth: Sequence[str] = ("return", "length"),
) -> dict:
    """Delta for streaming: the points of each full stream from index ``start`` on.

    The running mean of the new points uses the whole history, so a renderer that appends the
    delta to a payload built with the same window shows exactly what a fresh payload would.
    """
    out = {}
    for name, ys in streams.items():
        y = np.asarray(ys, dtype=float)
        i0 = int(start[name] if isinstance(start, Mapping) else start)
        xs = _x_for(name, y.size, x)[i0:]
        out[str(name)] = {
            "x": _x_list(xs),
            "y": nums(y[i0:]) if y.size > i0 else [],
            "running_mean": (nums(running_mean(y, window)[i0:]) if y.size > i0 else [])
            if name in smooth else None,
        }
    return {"schema": SCHEMAS["learning-curve-delta"], "window": int(window), "streams": out}


class LearningCurveRecorder:
    """Accumulates per-episode values and hands out full payloads or incremental deltas."""

    def __init__(self, window: int = 20, smooth: Sequence[str] = ("return", "length"),
                 title: str = "Learning curves", x_label: str = "episode"):
        self.window, self.smooth, self.title, self.x_label = window, tuple(smooth), title, x_label
        self.streams: dict[str, list[float]] = {}
        self.xs: dict[str, list[int]] = {}
        self._sent: dict[str, int] = {}

    def append(self, x: int | None = None, **values: float) -> None:
        """Record one value per named stream (x defaults to that stream's 1-based count)."""
        for name, val in values.items():
            ys = self.streams.setdefault(name, [])
            xs = self.xs.setdefault(name, [])
            ys.append(float(val))
            xs.append(len(ys) if x is None else int(x))

    def payload(self) -> dict:
        """Full payload of everything recorded; marks it all as sent."""
        self._sent = {k: len(v) for k, v in self.streams.items()}
        return learning_curve_payload(self.streams, window=self.window, x=self.xs,
                                      smooth=self.smooth, title=self.title, x_label=self.x_label)

    def delta(self) -> dict:
        """Delta of the points recorded since the last payload()/delta()."""
        d = learning_curve_delta(self.streams, {k: self._sent.get(k, 0) for k in self.streams},
                                 window=self.window, x=self.xs, smooth=self.smooth)
        self._sent = {k: len(v) for k, v in self.streams.items()}
        return d
