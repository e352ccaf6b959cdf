"""A small numpy neural-network library for deep RL that runs unchanged in Pyodide.

Layers with explicit ``forward``/``backward`` (:class:`Linear`, :class:`ReLU`, :class:`Tanh`,
:class:`Softmax`, :class:`LogSoftmax`, :class:`Sequential`, :func:`mlp`), losses that return
``(value, grad)`` (:func:`mse_loss`, :func:`huber_loss`), the :class:`Categorical`
distribution with log-prob/entropy gradients, optimisers (:class:`SGD`, :class:`Adam`,
:func:`clip_grad_norm`), target-network helpers (:func:`hard_update`, :func:`polyak_update`),
weight (de)serialisation and finite-difference gradient checks (:func:`gradcheck`,
:func:`gradcheck_module`).

Example:
    >>> import numpy as np
    >>> from rlf.nn import mlp, Adam, mse_loss
    >>> rng = np.random.default_rng(0)
    >>> net, x = mlp([1, 16, 1], rng=rng), np.linspace(-1, 1, 32)[:, None]
    >>> opt = Adam(net, lr=0.01)
    >>> for _ in range(300):
    ...     opt.zero_grad(); loss, g = mse_loss(net(x), x ** 2); _ = net.backward(g); opt.step()
    >>> loss < 0.01
    True
"""

from .functional import Categorical, huber_loss, log_softmax, mse_loss, softmax
from .layers import Linear, LogSoftmax, Module, ReLU, Sequential, Softmax, Tanh, mlp
from .optim import SGD, Adam, clip_grad_norm, global_grad_norm
from .utils import (
    gradcheck,
    gradcheck_module,
    hard_update,
    load_npz_bytes,
    load_state_dict,
    numerical_gradient,
    polyak_update,
    rel_error,
    save_npz_bytes,
    state_dict,
)

__all__ = [
    "Module",
    "Linear",
    "ReLU",
    "Tanh",
    "Softmax",
    "LogSoftmax",
    "Sequential",
    "mlp",
    "softmax",
    "log_softmax",
    "mse_loss",
    "huber_loss",
    "Categorical",
    "SGD",
    "Adam",
    "clip_grad_norm",
    "global_grad_norm",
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
