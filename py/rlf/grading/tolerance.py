"""Numeric comparison in the sense of PrairieLearn's ``pl-number-input``.

Three comparison modes, with PrairieLearn's defaults:

``relabs`` (default)  correct iff ``|sub - true| <= atol + rtol * |true|``
                      (``rtol=1e-2``, ``atol=1e-8``; this is ``numpy.isclose``).
``sigfig``            correct iff ``|sub - true| < 0.51 * 10**-n`` with
                      ``n = digits - 1 - floor(log10|true|)`` (``digits=2``), i.e.
                      the answer agrees with the truth to ``digits`` significant figures.
``decimal``           correct iff ``|sub - true| < 0.51 * 10**-digits`` (``digits=2``),
                      i.e. agrees to ``digits`` digits after the decimal point.
``exact``             correct iff equal (integers, counts, indices).

Infinite truths require an identical infinity; a NaN truth requires a NaN answer.
A NaN or infinite *answer* to a finite truth is always wrong.

>>> Tolerance().ok(0.995, 1.0), Tolerance().ok(0.98, 1.0)
(True, False)
>>> t = Tolerance("sigfig", digits=3)
>>> t.ok(3.14, 3.14159), t.ok(3.15, 3.14159)
(True, False)
>>> Tolerance("decimal", digits=1).ok(2.04, 2.0)
True
>>> Tolerance("relabs", rtol=1e-3).describe()
'within a relative error of 0.1%'
>>> Tolerance.from_spec({"comparison": "sigfig", "digits": 4}).to_spec()
{'comparison': 'sigfig', 'digits': 4}
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

COMPARISONS = ("relabs", "sigfig", "decimal", "exact")

__all__ = ["Tolerance", "COMPARISONS"]


@dataclass(frozen=True)
class Tolerance:
    comparison: str = "relabs"
    rtol: float = 1e-2
    atol: float = 1e-8
    digits: int = 2

    def __post_init__(self):
        if self.comparison not in COMPARISONS:
            raise ValueError(f"comparison must be one of {COMPARISONS}, got {self.comparison!r}")
        if not (self.rtol >= 0 and self.atol >= 0):
            raise ValueError("rtol and atol must be >= 0")
        if int(self.digits) != self.digits or self.digits < 0:
            raise ValueError("digits must be a non-negative integer")
        if self.comparison == "sigfig" and self.digits < 1:
            raise ValueError("sigfig needs digits >= 1")

    # ------------------------------------------------------------------ spec I/O
    @classmethod
    def from_spec(cls, spec: dict | None) -> "Tolerance":
        spec = spec or {}
        kw = {}
        for k in ("comparison", "rtol", "atol", "digits"):
            if k in spec and spec[k] is not None:
                kw[k] = spec[k]
        if "digits" in kw:
            kw["digits"] = int(kw["digits"])
        for k in ("rtol", "atol"):
            if k in kw:
                kw[k] = float(kw[k])
        return cls(**kw)

    def to_spec(self) -> dict:
        if self.comparison == "relabs":
            return {"comparison": "relabs", "rtol": self.rtol, "atol": self.atol}
        if self.comparison in ("sigfig", "decimal"):
            return {"comparison": self.comparison, "digits": int(self.digits)}
        return {"comparison": "exact"}

    # ------------------------------------------------------------------ checks
    def ok_array(self, sub, true) -> np.ndarray:
        """Element-wise correctness of float arrays of equal shape."""
        sub = np.asarray(sub, dtype=np.float64)
        true = np.asarray(true, dtype=np.float64)
        out = np.zeros(np.broadcast_shapes(sub.shape, true.shape), dtype=bool)
        sub, true = np.broadcast_to(sub, out.shape), np.broadcast_to(true, out.shape)
        t_nan, t_inf = np.isnan(true), np.isinf(true)
        finite_t = ~(t_nan | t_inf)
        out[t_nan] = np.isnan(sub[t_nan])
        out[t_inf] = sub[t_inf] == true[t_inf]
        s, t = sub[finite_t], true[finite_t]
        good = np.isfinite(s)
        with np.errstate(invalid="ignore", over="ignore"):
            err = np.abs(s - t)
            if self.comparison == "relabs":
                res = err <= self.atol + self.rtol * np.abs(t)
            elif self.comparison == "exact":
                res = s == t
            else:
                res = err < self._eps(t)
        out[finite_t] = good & res
        return out

    def ok(self, sub, true) -> bool:
        return bool(np.all(self.ok_array(sub, true)))

    def _eps(self, t: np.ndarray) -> np.ndarray:
        if self.comparison == "decimal":
            return np.full(t.shape, 0.51 * 10.0 ** (-int(self.digits)))
        at = np.abs(t)
        with np.errstate(divide="ignore"):
            mag = np.where(at > 0, np.floor(np.log10(np.where(at > 0, at, 1.0))), 0.0)
        n = (int(self.digits) - 1) - mag
        return 0.51 * np.power(10.0, -n)

    def describe(self) -> str:
        if self.comparison == "relabs":
            pct = self.rtol * 100
            txt = f"{pct:.3g}%"
            return f"within a relative error of {txt}"
        if self.comparison == "sigfig":
            return f"correct to {self.digits} significant figure{'s' if self.digits != 1 else ''}"
        if self.comparison == "decimal":
            return f"correct to {self.digits} decimal place{'s' if self.digits != 1 else ''}"
        return "exactly equal"

    # ------------------------------------------------------------------ hashing support
    def bucket(self, x: float):
        """Quantise a truth ``t`` into a hashable bucket.  :meth:`candidates` of any
        value the comparison accepts for ``t`` contains ``bucket(t)``.  Used by hashed
        (formative) numeric keys; see :mod:`rlf.judge.keys`."""
        x = float(x)
        if math.isnan(x):
            return "nan"
        if math.isinf(x):
            return "+inf" if x > 0 else "-inf"
        if self.comparison == "exact":
            return ("=", repr(0.0 if x == 0 else x))
        if self.comparison == "decimal":
            return ("lin", math.floor(x / (0.51 * 10.0 ** (-int(self.digits)))))
        if self.comparison == "relabs" and self.atol > 0 and abs(x) <= self._lin_limit():
            return ("lin", math.floor(x / self._lin_step()))
        if x == 0:
            return ("0", 0)
        return ("+" if x > 0 else "-", math.floor(math.log(abs(x)) / self._log_step()))

    def candidates(self, x: float) -> list:
        """Buckets to try for a submitted value ``x`` (its bucket and the neighbours)."""
        x = float(x)
        if not math.isfinite(x):
            return [self.bucket(x)]
        if self.comparison == "exact":
            return [self.bucket(x)]
        out = []
        if self.comparison == "decimal":
            k = math.floor(x / (0.51 * 10.0 ** (-int(self.digits))))
            return [("lin", k - 1), ("lin", k), ("lin", k + 1)]
        if self.comparison == "relabs" and self.atol > 0:
            k = math.floor(x / self._lin_step())
            out += [("lin", k - 1), ("lin", k), ("lin", k + 1)]
        if self.comparison == "sigfig" and abs(x) < 0.51 * 10.0 ** (1 - int(self.digits)):
            out.append(("0", 0))
        if x == 0:
            out.append(("0", 0))
        else:
            k = math.floor(math.log(abs(x)) / self._log_step())
            sign = "+" if x > 0 else "-"
            out += [(sign, k - 1), (sign, k), (sign, k + 1)]
        return out

    # relabs: below |t| <= L = 10 atol / rtol buckets are linear with width atol + rtol L
    # (= 11 atol); above, logarithmic with relative width rtol + atol / L (= 1.1 rtol).
    def _lin_limit(self) -> float:
        return 10 * self.atol / self.rtol if self.rtol > 0 else math.inf

    def _lin_step(self) -> float:
        lim = self._lin_limit()
        return self.atol + (self.rtol * lim if math.isfinite(lim) else 0.0)

    def _log_step(self) -> float:
        if self.comparison == "sigfig":
            r = 0.51 * 10.0 ** (1 - int(self.digits))
        else:
            r = max(self.rtol, 1e-12) * (1.1 if self.atol > 0 else 1.0)
        return -math.log1p(-min(r, 0.9))
