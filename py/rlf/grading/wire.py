"""Plain data across the grading boundary (schema ``rlf.run/1``).

The grader runs a submission in the student's runtime (the *untrusted* side) and judges
what came back in a process that never runs student code (the *trusted* side, see
:mod:`rlf.judge.judge`).  Everything that crosses is this kind of data and nothing else:
``None``, bools, ints, floats (NaN and infinities included), strings, lists, string-keyed
dicts and numeric NumPy arrays (bool, int and float dtypes).  :func:`encode` turns a value
into JSON text; :func:`decode` reads it back and *validates* it on the way (types, depth,
sizes), so a crafted result can at most be a wrong answer: it cannot carry an object, a
callable or a gigabyte.

>>> import numpy as np
>>> text = encode({"q": np.arange(4.0).reshape(2, 2), "d": 1.5, "ok": True})
>>> back = decode(text)
>>> back["q"].shape, back["q"].dtype.name, back["d"], back["ok"]
((2, 2), 'float64', 1.5, True)
>>> decode('{"__nd__": "f8", "shape": [3], "data": [1, 2]}')
Traceback (most recent call last):
...
rlf.grading.wire.WireError: an array's data does not fit its shape [3]
>>> decode('{"__class__": "os.system"}')
Traceback (most recent call last):
...
rlf.grading.wire.WireError: unknown tagged value '__class__'
"""

from __future__ import annotations

import json
import math

import numpy as np

__all__ = ["RUN_SCHEMA", "WireError", "Limits", "to_wire", "from_wire", "encode", "decode"]

RUN_SCHEMA = "rlf.run/1"

_DTYPES = {"b1": np.bool_, "i8": np.int64, "f8": np.float64}


class WireError(ValueError):
    """The data is not plain data, or is larger than the limits allow."""


class Limits:
    """Caps on what one value may hold (the defaults suit one submission's answers)."""

    def __init__(self, depth: int = 24, items: int = 2_000_000, text: int = 100_000):
        self.depth, self.items, self.text = depth, items, text


def _kind(arr: np.ndarray) -> str | None:
    return {"b": "b1", "i": "i8", "u": "i8", "f": "f8"}.get(arr.dtype.kind)


def to_wire(x, _depth: int = 0):
    """A JSON-able copy of ``x``; anything that is not plain data raises :class:`WireError`.

    Subclasses of the plain types are read through their base type's own methods, so an
    answer object cannot run code of its own while it is being copied."""
    if _depth > 40:
        raise WireError("the value is nested too deeply")
    if x is None or type(x) is bool:
        return x
    if isinstance(x, np.ndarray):
        k = _kind(x)
        if k is None:
            if x.dtype.kind in "OU" and x.size <= 100_000:
                return to_wire(x.tolist(), _depth + 1)
            raise WireError(f"an array of dtype {x.dtype} is not plain data")
        flat = np.array(x, dtype=_DTYPES[k], copy=True).reshape(-1)
        return {"__nd__": k, "shape": [int(s) for s in x.shape], "data": flat.tolist()}
    if isinstance(x, np.generic):
        return to_wire(x.item(), _depth + 1)
    if isinstance(x, bool):
        return bool(x)
    if isinstance(x, int):
        return int.__index__(x)
    if isinstance(x, float):
        return float.__float__(x)
    if isinstance(x, complex):
        raise WireError("complex numbers are not plain data")
    if isinstance(x, str):
        return str.__str__(x)
    if isinstance(x, (list, tuple)):
        return [to_wire(v, _depth + 1) for v in (list.copy(x) if isinstance(x, list) else tuple.__iter__(x))]
    if isinstance(x, dict):
        out = {}
        for k, v in dict.items(x):
            if not isinstance(k, str):
                k = str(to_wire(k, _depth + 1))
            if k.startswith("__") and k.endswith("__"):
                raise WireError(f"the key {k!r} is reserved")
            out[str.__str__(k)] = to_wire(v, _depth + 1)
        return out
    if isinstance(x, (set, frozenset)):
        return sorted((to_wire(v, _depth + 1) for v in x), key=repr)
    raise WireError(f"a {type(x).__name__} is not plain data")


def from_wire(x, limits: Limits | None = None):
    """Validate decoded JSON and rebuild arrays; raises :class:`WireError`."""
    lim = limits or Limits()
    budget = [lim.items]

    def spend(n):
        budget[0] -= n
        if budget[0] < 0:
            raise WireError(f"more than {lim.items} values")

    def walk(v, depth):
        if depth > lim.depth:
            raise WireError("the value is nested too deeply")
        spend(1)
        if v is None or type(v) in (bool, int, float):
            return v
        if type(v) is str:
            if len(v) > lim.text:
                raise WireError(f"a text longer than {lim.text} characters")
            return v
        if type(v) is list:
            return [walk(e, depth + 1) for e in v]
        if type(v) is dict:
            tags = [k for k in v if k.startswith("__") and k.endswith("__")]
            if tags:
                if tags != ["__nd__"]:
                    raise WireError(f"unknown tagged value {tags[0]!r}")
                return array(v)
            return {k: walk(e, depth + 1) for k, e in v.items()}
        raise WireError(f"a {type(v).__name__} is not plain data")

    def array(v):
        if set(v) != {"__nd__", "shape", "data"} or type(v["__nd__"]) is not str or v["__nd__"] not in _DTYPES:
            raise WireError("a malformed array")
        shape, data = v["shape"], v["data"]
        if (type(shape) is not list or len(shape) > 8
                or not all(type(s) is int and 0 <= s <= 10**7 for s in shape)):
            raise WireError("an array's shape is not a list of sizes")
        n = math.prod(shape)
        if type(data) is not list or len(data) != n:
            raise WireError(f"an array's data does not fit its shape {shape}")
        spend(n)
        ok = {"b1": (bool,), "i8": (int,), "f8": (int, float)}[v["__nd__"]]
        if not all(type(e) in ok for e in data):
            raise WireError(f"an array of kind {v['__nd__']} holds other values")
        try:
            return np.array(data, dtype=_DTYPES[v["__nd__"]]).reshape(shape)
        except OverflowError as e:
            raise WireError(f"an array's values do not fit: {e}") from None

    return walk(x, 0)


def encode(x) -> str:
    """``x`` as ``rlf.run/1`` JSON text (NaN and infinities kept)."""
    return json.dumps(to_wire(x), allow_nan=True, separators=(",", ":"))


def decode(text, limits: Limits | None = None):
    """Parse and validate JSON text made by :func:`encode`."""
    lim = limits or Limits()
    if not isinstance(text, str):
        raise WireError("the result is not text")
    if len(text) > 16 * lim.items + 1_000_000:
        raise WireError("the result is too large")
    try:
        raw = json.loads(text)
    except (ValueError, RecursionError) as e:  # JSONDecodeError, an int of more than 4300 digits
        raise WireError(f"the result is not JSON ({type(e).__name__})") from None
    try:
        return from_wire(raw, lim)
    except RecursionError:
        raise WireError("the value is nested too deeply") from None
