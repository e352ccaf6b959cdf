"""Shared helpers for the viz payload builders: schema ids, number rounding, JSON.

Payloads are plain JSON-able dicts (str, int, float, bool, None, list, dict). Every float is
rounded to :data:`DIGITS` decimals so that CPython, Pyodide and the JS tests see the same text.

>>> num(0.1 + 0.2)
0.3
>>> num(-0.0)
0.0
>>> SCHEMAS["q-table"]
'rlf.viz.q-table/1'
"""

from __future__ import annotations

import json
import math
from typing import Any, Iterable

import numpy as np

#: Decimals kept for every float in a payload.
DIGITS = 6

#: MIME type of the display bundle that carries a payload (see :mod:`rlf.viz.display`).
MIME_TYPE = "application/vnd.rlf.viz+json"

#: One versioned schema id per visual; the JS side validates the exact same strings.
SCHEMAS = {
    "q-table": "rlf.viz.q-table/1",
    "backup": "rlf.viz.backup/1",
    "value-iteration-sweep": "rlf.viz.value-iteration-sweep/1",
    "bandit": "rlf.viz.bandit/1",
    "learning-curve": "rlf.viz.learning-curve/1",
    "learning-curve-delta": "rlf.viz.learning-curve-delta/1",
}

#: FrozenLake action order: 0=left, 1=down, 2=right, 3=up.
GRID_ACTIONS = (
    {"name": "left", "arrow": "\u2190", "dr": 0, "dc": -1},
    {"name": "down", "arrow": "\u2193", "dr": 1, "dc": 0},
    {"name": "right", "arrow": "\u2192", "dr": 0, "dc": 1},
    {"name": "up", "arrow": "\u2191", "dr": -1, "dc": 0},
)


def num(x: Any, digits: int = DIGITS) -> float:
    """Round one finite number to ``digits`` decimals as a Python float (never ``-0.0``)."""
    v = float(x)
    if not math.isfinite(v):
        raise ValueError(f"payload numbers must be finite, got {v!r}")
    v = round(v, digits)
    return 0.0 if v == 0 else v


def nums(xs: Iterable[Any], digits: int = DIGITS) -> list:
    """Round a (possibly nested) sequence / array of numbers to nested lists of floats."""
    arr = np.asarray(xs, dtype=float)
    if arr.ndim == 0:
        return num(arr, digits)  # type: ignore[return-value]
    if not np.all(np.isfinite(arr)):
        bad = np.argwhere(~np.isfinite(arr))[0].tolist()
        raise ValueError(f"payload numbers must be finite, got {arr[tuple(bad)]!r} at index {bad}")
    return [nums(row, digits) if arr.ndim > 1 else num(row, digits) for row in arr]


def fmt(x: float, digits: int = 3) -> str:
    """Format a number for the term-by-term arithmetic strings shipped in payloads.

    >>> fmt(0.3333333), fmt(2.0), fmt(-0.0), fmt(1e-9)
    ('0.333', '2', '0', '0')
    """
    s = f"{float(x):.{digits}f}".rstrip("0").rstrip(".")
    return "0" if s in ("-0", "") else s


def to_json(payload: dict) -> str:
    """Canonical JSON text of a payload (sorted keys, 2-space indent, trailing newline)."""
    return json.dumps(payload, sort_keys=True, indent=2, ensure_ascii=False, allow_nan=False) + "\n"


def schema_kind(payload: dict) -> str:
    """Return the visual kind (``"q-table"`` ...) of a payload, or raise ``ValueError``.

    >>> schema_kind({"schema": "rlf.viz.bandit/1"})
    'bandit'
    >>> schema_kind({"schema": "rlf.viz.bandit/9"})
    Traceback (most recent call last):
    ...
    ValueError: unsupported payload schema 'rlf.viz.bandit/9' (known: ...)
    """
    if not isinstance(payload, dict) or "schema" not in payload:
        raise ValueError("not an rlf.viz payload: expected a dict with a 'schema' field")
    for kind, sid in SCHEMAS.items():
        if payload["schema"] == sid:
            return kind
    raise ValueError(
        f"unsupported payload schema {payload['schema']!r} (known: {', '.join(SCHEMAS.values())})"
    )
