"""Layers and the :class:`Sequential` container, with explicit forward/backward.

Every module caches what its backward pass needs during ``forward`` and, in ``backward``,
*accumulates* (``+=``) parameter gradients and returns the gradient with respect to its input.
Accumulation mirrors PyTorch: gradients keep adding up until ``zero_grad`` is called, which is
what lets :mod:`rlf.agents.dqn` reproduce the "forgot ``zero_grad``" bug faithfully.

All work is batched: inputs are ``(batch, features)`` arrays, so one forward/backward is a few
matrix products and no per-sample Python loop (important in Pyodide, where every Python-level
operation costs about twice as much as in CPython and matmul has no optimised BLAS).

The three products of a linear layer go through :func:`rlf.nn.kernels.affine`,
:func:`~rlf.nn.kernels.grad_weight` and :func:`~rlf.nn.kernels.grad_input`, which pick the
fastest numpy formulation for the runtime (BLAS ``@`` in CPython, ``einsum`` in Pyodide).
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence

import numpy as np

from . import kernels
from .functional import log_softmax, softmax

__all__ = ["Module", "Linear", "ReLU", "Tanh", "Softmax", "LogSoftmax", "Sequential", "mlp"]


class Module:
    """Base class: a differentiable function with optional parameters.

    Subclasses set ``self.params`` and ``self.grads`` (dicts name -> array of equal shapes)
    and implement :meth:`forward` and :meth:`backward`.
    """

    def __init__(self) -> None:
        self.params: dict[str, np.ndarray] = {}
        self.grads: dict[str, np.ndarray] = {}

    def forward(self, x: np.ndarray) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    def backward(self, grad_out: np.ndarray) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    def __call__(self, x: np.ndarray) -> np.ndarray:
        return self.forward(x)

    def named_parameters(self, prefix: str = "") -> Iterator[tuple[str, np.ndarray, np.ndarray]]:
        """Yield ``(name, param, grad)`` triples, recursing into children."""
        for name, p in self.params.items():
            yield prefix + name, p, self.grads[name]
        for cname, child in self.children():
            yield from child.named_parameters(f"{prefix}{cname}.")

    def children(self) -> Iterator[tuple[str, Module]]:
        """Yield ``(name, module)`` of direct sub-modules (none by default)."""
        return iter(())

    def parameters(self) -> list[np.ndarray]:
        """All parameter arrays (the live arrays, updated in place by optimisers)."""
        return [p for _, p, _ in self.named_parameters()]

    def gradients(self) -> list[np.ndarray]:
        """All gradient arrays, in the same order as :meth:`parameters`."""
        return [g for _, _, g in self.named_parameters()]

    def zero_grad(self) -> None:
        """Set every accumulated gradient to zero (in place)."""
        for _, _, g in self.named_parameters():
            g.fill(0.0)

    def num_parameters(self) -> int:
        """Total number of scalar parameters."""
        return int(sum(p.size for p in self.parameters()))


class Linear(Module):
    """Affine layer ``y = x @ W + b`` with ``W`` of shape ``(in_features, out_features)``.

    Args:
        in_features: input width.
        out_features: output width.
        rng: generator used for the initial weights.
        init: ``"uniform"`` (PyTorch's default, U(-1/sqrt(fan_in), 1/sqrt(fan_in)) for W and b)
            or ``"orthogonal"`` (orthogonal W scaled by ``gain``, zero bias; the choice of
            CleanRL's PPO, after Engstrom et al. 2020, "Implementation Matters").
        gain: scale of the orthogonal init.
        dtype: parameter dtype.
        input_grad: if False, :meth:`backward` only accumulates parameter gradients and returns
            None (the first layer of a network never needs ``dL/dx``; skipping it saves a
            matrix product per update).

    Example:
        >>> lin = Linear(3, 2, rng=np.random.default_rng(0))
        >>> lin(np.ones((5, 3))).shape
        (5, 2)
        >>> lin.backward(np.ones((5, 2))).shape, lin.grads["b"].tolist()
        ((5, 3), [5.0, 5.0])
    """

    def __init__(
        self,
        in_features: int,
        out_features: int,
        *,
        rng: np.random.Generator,
        init: str = "uniform",
        gain: float = 1.0,
        dtype: type = np.float64,
        input_grad: bool = True,
    ) -> None:
        super().__init__()
        self.input_grad = input_grad
        if init == "uniform":
            bound = 1.0 / np.sqrt(in_features)
            w = rng.uniform(-bound, bound, size=(in_features, out_features))
            b = rng.uniform(-bound, bound, size=out_features)
        elif init == "orthogonal":
            a = rng.standard_normal((max(in_features, out_features), min(in_features, out_features)))
            q, r = np.linalg.qr(a)
            q = q * np.sign(np.diag(r))  # make the decomposition unique (Mezzadri 2007)
            w = gain * (q if in_features >= out_features else q.T)
            b = np.zeros(out_features)
        else:
            raise ValueError(f"unknown init {init!r}")
        self.params = {"W": w.astype(dtype), "b": b.astype(dtype)}
        self.grads = {k: np.zeros_like(v) for k, v in self.params.items()}
        self._x: np.ndarray | None = None

    def forward(self, x: np.ndarray) -> np.ndarray:
        self._x = x
        return kernels.affine(x, self.params["W"], self.params["b"])

    def backward(self, grad_out: np.ndarray) -> np.ndarray | None:
        self.grads["W"] += kernels.grad_weight(self._x, grad_out)
        self.grads["b"] += grad_out.sum(axis=0)
        return kernels.grad_input(grad_out, self.params["W"]) if self.input_grad else None


class ReLU(Module):
    """Elementwise ``max(x, 0)``.

    Example:
        >>> r = ReLU(); r(np.array([[-1.0, 2.0]])).tolist(), r.backward(np.ones((1, 2))).tolist()
        ([[0.0, 2.0]], [[0.0, 1.0]])
    """

    def forward(self, x: np.ndarray) -> np.ndarray:
        # The mask y > 0 (same as x > 0) is made in backward: most forward passes of an agent
        # (acting, target values) never go backward, and each numpy call counts in Pyodide.
        self._y = np.maximum(x, 0.0)
        return self._y

    def backward(self, grad_out: np.ndarray) -> np.ndarray:
        return grad_out * (self._y > 0)


class Tanh(Module):
    """Elementwise ``tanh``; derivative ``1 - tanh(x)**2``.

    Example:
        >>> t = Tanh(); float(t(np.zeros((1, 1)))[0, 0]), float(t.backward(np.ones((1, 1)))[0, 0])
        (0.0, 1.0)
    """

    def forward(self, x: np.ndarray) -> np.ndarray:
        self._y = kernels.tanh(x)
        return self._y

    def backward(self, grad_out: np.ndarray) -> np.ndarray:
        return grad_out * (1.0 - self._y * self._y)


class Softmax(Module):
    """Softmax over the last axis. Backward: ``s * (g - sum(g * s))``.

    Example:
        >>> Softmax()(np.zeros((1, 4))).tolist()
        [[0.25, 0.25, 0.25, 0.25]]
    """

    def forward(self, x: np.ndarray) -> np.ndarray:
        self._s = softmax(x)
        return self._s

    def backward(self, grad_out: np.ndarray) -> np.ndarray:
        s = self._s
        return s * (grad_out - (grad_out * s).sum(axis=-1, keepdims=True))


class LogSoftmax(Module):
    """Log-softmax over the last axis. Backward: ``g - softmax(x) * sum(g)``.

    Prefer it to ``log(Softmax(x))``: it never takes the log of an underflowed zero.

    Example:
        >>> np.round(np.exp(LogSoftmax()(np.array([[0.0, np.log(3.0)]]))), 6).tolist()
        [[0.25, 0.75]]
    """

    def forward(self, x: np.ndarray) -> np.ndarray:
        y = log_softmax(x)
        self._s = np.exp(y)
        return y

    def backward(self, grad_out: np.ndarray) -> np.ndarray:
        return grad_out - self._s * grad_out.sum(axis=-1, keepdims=True)


class Sequential(Module):
    """Chain of modules; ``forward`` runs them in order, ``backward`` in reverse.

    Parameter names are ``"<index>.<name>"`` (e.g. ``"0.W"``), like PyTorch's state dicts.

    Example:
        >>> net = Sequential([Linear(2, 3, rng=np.random.default_rng(0)), ReLU()])
        >>> [name for name, _, _ in net.named_parameters()]
        ['0.W', '0.b']
    """

    def __init__(self, layers: Sequence[Module]) -> None:
        super().__init__()
        self.layers = list(layers)

    def children(self) -> Iterator[tuple[str, Module]]:
        return ((str(i), m) for i, m in enumerate(self.layers))

    def forward(self, x: np.ndarray) -> np.ndarray:
        for layer in self.layers:
            x = layer.forward(x)
        return x

    def backward(self, grad_out: np.ndarray) -> np.ndarray | None:
        for layer in reversed(self.layers):
            grad_out = layer.backward(grad_out)
            if grad_out is None:  # a layer with input_grad=False: nothing flows further back
                break
        return grad_out


_ACTIVATIONS = {"relu": ReLU, "tanh": Tanh}


def mlp(
    sizes: Sequence[int],
    *,
    rng: np.random.Generator,
    activation: str = "relu",
    init: str = "uniform",
    hidden_gain: float = float(np.sqrt(2.0)),
    out_gain: float = 1.0,
    dtype: type = np.float64,
    input_grad: bool = True,
) -> Sequential:
    """Multi-layer perceptron ``sizes[0] -> ... -> sizes[-1]``, no activation on the output.

    Args:
        sizes: layer widths including input and output, e.g. ``[4, 64, 2]``.
        rng: generator for the initial weights.
        activation: ``"relu"`` or ``"tanh"`` between the linear layers.
        init: ``"uniform"`` or ``"orthogonal"`` (see :class:`Linear`).
        hidden_gain: orthogonal gain of the hidden layers.
        out_gain: orthogonal gain of the last layer (CleanRL: 0.01 for a policy head, 1 for a
            value head, so the initial policy is near uniform).
        dtype: parameter dtype.
        input_grad: False makes ``backward`` return None instead of ``dL/dx`` (agents never
            need the gradient with respect to the observations).

    Example:
        >>> net = mlp([4, 8, 2], rng=np.random.default_rng(0))
        >>> net(np.zeros((3, 4))).shape, net.num_parameters()
        ((3, 2), 58)
    """
    layers: list[Module] = []
    for i, (n_in, n_out) in enumerate(zip(sizes[:-1], sizes[1:])):
        last = i == len(sizes) - 2
        gain = out_gain if last else hidden_gain
        layers.append(Linear(n_in, n_out, rng=rng, init=init, gain=gain, dtype=dtype,
                             input_grad=input_grad or i > 0))
        if not last:
            layers.append(_ACTIVATIONS[activation]())
    return Sequential(layers)
