"""Target-network updates, weight (de)serialisation and finite-difference gradient checks."""

from __future__ import annotations

import io
from collections.abc import Callable

import numpy as np

from .layers import Module

__all__ = [
    "hard_update",
    "polyak_update",
    "state_dict",
    "load_state_dict",
    "save_npz_bytes",
    "load_npz_bytes",
    "numerical_gradient",
    "rel_error",
    "gradcheck",
    "gradcheck_module",
]


def hard_update(target: Module, source: Module) -> None:
    """Copy ``source``'s parameters into ``target`` in place (DQN's theta^- <- theta).

    Example:
        >>> from rlf.nn import mlp
        >>> a, b = (mlp([2, 3, 1], rng=np.random.default_rng(s)) for s in (0, 1))
        >>> hard_update(b, a); all(np.array_equal(p, q) for p, q in zip(a.parameters(), b.parameters()))
        True
    """
    for pt, ps in zip(target.parameters(), source.parameters(), strict=True):
        pt[...] = ps


def polyak_update(target: Module, source: Module, tau: float) -> None:
    """Soft update ``theta^- <- tau * theta + (1 - tau) * theta^-`` (Lillicrap et al. 2016).

    ``tau=1`` is a hard copy.

    Example:
        >>> from rlf.nn import Linear
        >>> a, b = Linear(1, 1, rng=np.random.default_rng(0)), Linear(1, 1, rng=np.random.default_rng(0))
        >>> a.params["b"][:] = 1.0; b.params["b"][:] = 0.0; polyak_update(b, a, 0.1)
        >>> round(float(b.params["b"][0]), 6)
        0.1
    """
    for pt, ps in zip(target.parameters(), source.parameters(), strict=True):
        pt *= 1.0 - tau
        pt += tau * ps


def state_dict(module: Module) -> dict[str, np.ndarray]:
    """Copies of all parameters keyed by name (``"0.W"``, ``"0.b"``, ...)."""
    return {name: p.copy() for name, p, _ in module.named_parameters()}


def load_state_dict(module: Module, state: dict[str, np.ndarray]) -> None:
    """Load parameters by name; names and shapes must match exactly.

    Raises:
        KeyError: on missing or unexpected names.
        ValueError: on a shape mismatch.
    """
    named = {name: p for name, p, _ in module.named_parameters()}
    if set(named) != set(state):
        raise KeyError(f"state keys {sorted(state)} != module keys {sorted(named)}")
    for name, p in named.items():
        v = np.asarray(state[name])
        if v.shape != p.shape:
            raise ValueError(f"{name}: shape {v.shape} != {p.shape}")
        p[...] = v


def save_npz_bytes(module: Module) -> bytes:
    """Serialise the parameters to the bytes of an ``.npz`` archive (in memory, no files).

    Example:
        >>> from rlf.nn import mlp
        >>> a, b = (mlp([2, 3, 1], rng=np.random.default_rng(s)) for s in (0, 1))
        >>> load_npz_bytes(b, save_npz_bytes(a))
        >>> bool(np.array_equal(a(np.ones((1, 2))), b(np.ones((1, 2)))))
        True
    """
    buf = io.BytesIO()
    np.savez(buf, **state_dict(module))
    return buf.getvalue()


def load_npz_bytes(module: Module, data: bytes) -> None:
    """Load parameters from bytes produced by :func:`save_npz_bytes`."""
    with np.load(io.BytesIO(data), allow_pickle=False) as z:
        load_state_dict(module, {k: z[k] for k in z.files})


# ---------------------------------------------------------------------------------------------
# Gradient checking
# ---------------------------------------------------------------------------------------------


def numerical_gradient(f: Callable[[], float], x: np.ndarray, eps: float = 1e-6) -> np.ndarray:
    """Central-difference gradient of the scalar ``f()`` w.r.t. the array ``x`` (perturbed in place).

    Example:
        >>> x = np.array([1.0, 2.0])
        >>> np.round(numerical_gradient(lambda: float((x ** 2).sum()), x), 6).tolist()
        [2.0, 4.0]
    """
    grad = np.zeros_like(x, dtype=np.float64)
    flat, gflat = x.reshape(-1), grad.reshape(-1)
    for i in range(flat.size):
        old = flat[i]
        flat[i] = old + eps
        fp = f()
        flat[i] = old - eps
        fm = f()
        flat[i] = old
        gflat[i] = (fp - fm) / (2.0 * eps)
    return grad


def rel_error(a: np.ndarray, b: np.ndarray) -> float:
    """Relative error ``|a - b| / max(|a| + |b|, 1e-12)`` in the L2 norm."""
    a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
    return float(np.linalg.norm(a - b) / max(np.linalg.norm(a) + np.linalg.norm(b), 1e-12))


def gradcheck(
    f: Callable[[np.ndarray], tuple[float, np.ndarray]], x: np.ndarray, eps: float = 1e-6
) -> float:
    """Compare the analytic gradient of ``f(x) -> (value, grad)`` with central differences.

    Returns:
        The relative error (float64 and smooth points: expect < 1e-8).

    Example:
        >>> from rlf.nn import mse_loss
        >>> t = np.array([0.5, -1.0])
        >>> gradcheck(lambda p: mse_loss(p, t), np.array([1.0, 2.0])) < 1e-8
        True
    """
    x = np.array(x, dtype=np.float64)
    _, analytic = f(x.copy())
    numeric = numerical_gradient(lambda: f(x)[0], x, eps)
    return rel_error(analytic, numeric)


def gradcheck_module(
    module: Module, x: np.ndarray, *, seed: int = 0, eps: float = 1e-6
) -> dict[str, float]:
    """Check a module's input and parameter gradients against finite differences.

    Uses the scalar loss ``L = sum(module(x) * R)`` for a fixed random ``R``, so
    ``backward(R)`` must return dL/dx and accumulate dL/dparam.

    Returns:
        Relative error per tensor: ``{"input": ..., "0.W": ..., ...}``.

    Example:
        >>> from rlf.nn import mlp
        >>> net = mlp([3, 4, 2], rng=np.random.default_rng(0), activation="tanh")
        >>> errs = gradcheck_module(net, np.random.default_rng(1).normal(size=(5, 3)))
        >>> max(errs.values()) < 1e-8
        True
    """
    x = np.array(x, dtype=np.float64)
    r = np.random.default_rng(seed).normal(size=module.forward(x).shape)
    module.zero_grad()
    module.forward(x)
    dx = module.backward(r)
    errors = {"input": rel_error(dx, numerical_gradient(lambda: float((module.forward(x) * r).sum()), x, eps))}
    for name, p, g in module.named_parameters():
        num = numerical_gradient(lambda: float((module.forward(x) * r).sum()), p, eps)
        errors[name] = rel_error(g, num)
    return errors
