"""Optimisers (SGD with momentum, Adam) and global gradient-norm clipping.

Optimisers hold references to a module's live parameter and gradient arrays and update the
parameters in place, so target networks and saved copies never alias them by accident.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .layers import Module

__all__ = ["SGD", "Adam", "clip_grad_norm", "global_grad_norm"]


def _collect(modules: Module | Sequence[Module]) -> tuple[list[np.ndarray], list[np.ndarray]]:
    mods = [modules] if isinstance(modules, Module) else list(modules)
    params, grads = [], []
    for m in mods:
        params += m.parameters()
        grads += m.gradients()
    return params, grads


class _Optimizer:
    def __init__(self, modules: Module | Sequence[Module], lr: float) -> None:
        self.params, self.grads = _collect(modules)
        self.lr = lr

    def zero_grad(self) -> None:
        """Reset all gradients to zero."""
        for g in self.grads:
            g.fill(0.0)


class SGD(_Optimizer):
    """Stochastic gradient descent, optionally with (heavy-ball) momentum.

    Example:
        >>> from rlf.nn import Linear
        >>> lin = Linear(1, 1, rng=np.random.default_rng(0)); opt = SGD(lin, lr=0.5)
        >>> w0 = lin.params["W"].copy(); lin.grads["W"][:] = 1.0; opt.step()
        >>> float((w0 - lin.params["W"])[0, 0])
        0.5
    """

    def __init__(self, modules: Module | Sequence[Module], lr: float, momentum: float = 0.0) -> None:
        super().__init__(modules, lr)
        self.momentum = momentum
        self._v = [np.zeros_like(p) for p in self.params]

    def step(self) -> None:
        """Apply one update ``p -= lr * (momentum * v + g)``."""
        for p, g, v in zip(self.params, self.grads, self._v):
            if self.momentum:
                v *= self.momentum
                v += g
                p -= self.lr * v
            else:
                p -= self.lr * g


class Adam(_Optimizer):
    """Adam (Kingma & Ba 2015) with bias correction, as in ``torch.optim.Adam``.

    Args:
        modules: module(s) whose parameters to optimise.
        lr: step size (may be changed between steps for annealing).
        betas: decay rates of the first and second moment estimates.
        eps: added to the root second moment (PyTorch 1e-8; CleanRL's PPO uses 1e-5).

    Example:
        >>> from rlf.nn import Linear
        >>> lin = Linear(1, 1, rng=np.random.default_rng(0)); opt = Adam(lin, lr=0.1)
        >>> w0 = lin.params["W"].copy(); lin.grads["W"][:] = 123.0; opt.step()
        >>> round(float((w0 - lin.params["W"])[0, 0]), 6)  # first step has size ~lr
        0.1
    """

    def __init__(
        self,
        modules: Module | Sequence[Module],
        lr: float = 1e-3,
        betas: tuple[float, float] = (0.9, 0.999),
        eps: float = 1e-8,
    ) -> None:
        super().__init__(modules, lr)
        self.b1, self.b2 = betas
        self.eps = eps
        self.t = 0
        self._m = [np.zeros_like(p) for p in self.params]
        self._v = [np.zeros_like(p) for p in self.params]

    def step(self) -> None:
        """Apply one Adam update with the current gradients."""
        self.t += 1
        b1, b2 = self.b1, self.b2
        step = self.lr * np.sqrt(1.0 - b2**self.t) / (1.0 - b1**self.t)
        eps_hat = self.eps * np.sqrt(1.0 - b2**self.t)  # same as eps added to sqrt(v_hat)
        for p, g, m, v in zip(self.params, self.grads, self._m, self._v):
            m *= b1
            m += (1.0 - b1) * g
            v *= b2
            v += (1.0 - b2) * (g * g)
            p -= step * m / (np.sqrt(v) + eps_hat)


def global_grad_norm(grads: Sequence[np.ndarray]) -> float:
    """L2 norm of all gradients taken together."""
    return float(np.sqrt(sum(float(np.vdot(g, g)) for g in grads)))


def clip_grad_norm(grads: Sequence[np.ndarray] | Module, max_norm: float) -> float:
    """Rescale gradients in place so their global L2 norm is at most ``max_norm``.

    Same rule as ``torch.nn.utils.clip_grad_norm_`` (scale by ``max_norm / (norm + 1e-6)``
    when the norm is larger).

    Returns:
        The norm before clipping.

    Example:
        >>> gs = [np.array([3.0]), np.array([4.0])]
        >>> clip_grad_norm(gs, 1.0), [round(float(g[0]), 4) for g in gs]
        (5.0, [0.6, 0.8])
    """
    if isinstance(grads, Module):
        grads = grads.gradients()
    norm = global_grad_norm(grads)
    if norm > max_norm:
        scale = max_norm / (norm + 1e-6)
        for g in grads:
            g *= scale
    return norm
