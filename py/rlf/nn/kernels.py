"""The few numeric kernels every layer spends its time in, chosen per runtime.

A linear layer costs three matrix products per update (``x W`` forward; ``x^T g`` and
``g W^T`` backward) and a tanh layer one transcendental per element. Which numpy spelling of
these is fastest depends on the runtime:

* **CPython** (``"blas"``): numpy's ``@`` calls an optimised BLAS; ``np.tanh`` is vectorised.
* **Pyodide** (``"portable"``): numpy is built without BLAS, so ``@`` falls back to a naive
  loop that accumulates through memory and walks ``x^T`` with a large stride. ``np.einsum``'s
  sum-of-products loops are faster for every shape our agents use (measured in Pyodide 0.27.7,
  batch 128-256, widths 4-64: forward 1.1-1.4x, ``x^T g`` 2.3-2.7x, ``g W^T`` 1.1-1.2x), and
  ``np.tanh`` compiled to WebAssembly costs ~47 ns per element where
  ``2 / (1 + exp(-2x)) - 1`` costs ~25 ns (same value to within 4e-16).

  Two exceptions where ``@`` stays faster, so the portable backend uses it there too: a handful
  of rows (acting on one observation: einsum's set-up costs more than the arithmetic), and a
  short output axis of 2-8 units (a Q-head over two actions, a two-logit policy head: einsum's
  inner loop runs along that axis; batch 256, 64 -> 2: forward 18 us with ``@`` against 128 us,
  ``x^T g`` 36 against 113, ``g W^T`` 44 against 102). A single output (a value head) is fine
  with einsum, which has a contiguous kernel for it.

The choice is automatic (``"portable"`` when ``sys.platform == "emscripten"``) and can be forced
with the environment variable ``RLF_KERNELS`` or :func:`use` -- the tests run both backends in
CPython and check that they agree.

Example:
    >>> import numpy as np
    >>> x, W, b = np.ones((2, 3)), np.arange(6.0).reshape(3, 2), np.zeros(2)
    >>> previous = use("portable")
    >>> affine(x, W, b).tolist(), grad_weight(x, np.ones((2, 2))).shape
    ([[6.0, 9.0], [6.0, 9.0]], (3, 2))
    >>> _ = use(previous)
"""

from __future__ import annotations

import os
import sys

import numpy as np

__all__ = ["BACKENDS", "backend", "use", "affine", "grad_weight", "grad_input", "tanh"]

BACKENDS = ("blas", "portable")
"""``"blas"``: numpy ``@`` and ``np.tanh``; ``"portable"``: ``einsum`` and an exp-based tanh."""

_backend = os.environ.get("RLF_KERNELS") or ("portable" if sys.platform == "emscripten" else "blas")
if _backend not in BACKENDS:
    raise ValueError(f"RLF_KERNELS={_backend!r}: choose one of {BACKENDS}")


def backend() -> str:
    """The active backend name."""
    return _backend


def use(name: str) -> str:
    """Switch backend (``"blas"`` or ``"portable"``); returns the previous one."""
    global _backend
    if name not in BACKENDS:
        raise ValueError(f"unknown kernel backend {name!r}; choose one of {BACKENDS}")
    previous, _backend = _backend, name
    return previous


SMALL_BATCH = 16
"""Up to this many rows the portable backend uses ``@`` too (einsum's set-up dominates)."""

SHORT_OUTPUT = range(2, 9)
"""Output widths for which the portable backend uses ``@`` too (einsum's inner loop is short)."""


def _matmul_wins(rows: int, out: int) -> bool:
    return rows <= SMALL_BATCH or out in SHORT_OUTPUT


def _as2d(a: np.ndarray) -> np.ndarray:
    return a if a.ndim == 2 else a.reshape(-1, a.shape[-1])


def affine(x: np.ndarray, W: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``x @ W + b`` for ``x`` of shape ``(..., in)``."""
    if _backend == "blas" or x.ndim == 1 or (x.ndim == 2 and _matmul_wins(len(x), W.shape[1])):
        return x @ W + b
    y = np.einsum("bi,io->bo", _as2d(x), W)
    y += b
    return y if x.ndim == 2 else y.reshape(*x.shape[:-1], W.shape[1])


def grad_weight(x: np.ndarray, g: np.ndarray) -> np.ndarray:
    """``x^T @ g`` summed over every leading axis: the gradient of ``x @ W`` w.r.t. ``W``."""
    x2, g2 = _as2d(x), _as2d(g)
    if _backend == "blas" or _matmul_wins(len(x2), g2.shape[1]):
        return x2.T @ g2
    return np.einsum("bi,bo->io", x2, g2)


def grad_input(g: np.ndarray, W: np.ndarray) -> np.ndarray:
    """``g @ W^T``: the gradient of ``x @ W`` w.r.t. ``x``."""
    if _backend == "blas" or g.ndim == 1 or (g.ndim == 2 and _matmul_wins(len(g), W.shape[1])):
        return g @ W.T
    out = np.einsum("bo,io->bi", _as2d(g), W)
    return out if g.ndim == 2 else out.reshape(*g.shape[:-1], W.shape[0])


def tanh(x: np.ndarray) -> np.ndarray:
    """Hyperbolic tangent; ``2 / (1 + exp(-2x)) - 1`` on the portable backend.

    Exact at the extremes (``exp`` overflows to inf, giving -1; underflows to 0, giving 1).

    Example:
        >>> previous = use("portable")
        >>> tanh(np.array([-800.0, 0.0, 800.0])).tolist()
        [-1.0, 0.0, 1.0]
        >>> _ = use(previous)
    """
    if _backend == "blas":
        return np.tanh(x)
    with np.errstate(over="ignore"):
        e = np.exp(-2.0 * np.asarray(x))
    e += 1.0
    np.divide(2.0, e, out=e)
    e -= 1.0
    return e
