"""Stateless functions: softmax family, losses, categorical distributions.

Losses return ``(value, grad)`` where ``grad`` is d(value)/d(prediction): the caller feeds it
straight into ``net.backward``. That keeps every gradient visible in the agent code, which is
the point of a from-scratch course.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "softmax",
    "log_softmax",
    "mse_loss",
    "huber_loss",
    "Categorical",
]


def softmax(x: np.ndarray) -> np.ndarray:
    """Numerically stable softmax over the last axis.

    Example:
        >>> softmax(np.array([[1000.0, 1000.0]])).tolist()
        [[0.5, 0.5]]
    """
    z = x - x.max(axis=-1, keepdims=True)
    e = np.exp(z)
    return e / e.sum(axis=-1, keepdims=True)


def log_softmax(x: np.ndarray) -> np.ndarray:
    """Numerically stable ``log(softmax(x))`` over the last axis (log-sum-exp trick).

    Example:
        >>> np.round(log_softmax(np.array([[0.0, 0.0]])), 4).tolist()
        [[-0.6931, -0.6931]]
    """
    z = x - x.max(axis=-1, keepdims=True)
    return z - np.log(np.exp(z).sum(axis=-1, keepdims=True))


def mse_loss(
    pred: np.ndarray, target: np.ndarray, weights: np.ndarray | None = None
) -> tuple[float, np.ndarray]:
    """Mean squared error ``mean(w * (pred - target)**2)`` and its gradient w.r.t. ``pred``.

    ``pred`` and ``target`` must have the same shape: silent broadcasting of a ``(B, 1)``
    prediction against a ``(B,)`` target (a classic DQN bug) is refused.

    Args:
        pred: predictions.
        target: regression targets (treated as constants).
        weights: optional per-element importance weights (prioritized replay).

    Returns:
        ``(loss, dloss/dpred)``.

    Example:
        >>> loss, g = mse_loss(np.array([1.0, 3.0]), np.array([0.0, 0.0]))
        >>> loss, g.tolist()
        (5.0, [1.0, 3.0])
    """
    if pred.shape != target.shape:
        raise ValueError(f"shape mismatch {pred.shape} vs {target.shape}")
    d = pred - target
    w = 1.0 if weights is None else weights
    n = d.size
    return float(np.sum(w * d * d) / n), (2.0 / n) * w * d


def huber_loss(
    pred: np.ndarray,
    target: np.ndarray,
    delta: float = 1.0,
    weights: np.ndarray | None = None,
) -> tuple[float, np.ndarray]:
    """Huber loss (quadratic inside ``|d| <= delta``, linear outside), mean over elements.

    With ``delta=1`` this is PyTorch's ``SmoothL1Loss``/``HuberLoss``; DQN's "error clipping"
    (Mnih et al. 2015) is exactly its gradient ``clip(d, -delta, delta)``.

    Returns:
        ``(loss, dloss/dpred)``.

    Example:
        >>> loss, g = huber_loss(np.array([0.5, 3.0]), np.zeros(2))
        >>> loss, g.tolist()
        (1.3125, [0.25, 0.5])
    """
    if pred.shape != target.shape:
        raise ValueError(f"shape mismatch {pred.shape} vs {target.shape}")
    d = pred - target
    a = np.abs(d)
    quad = a <= delta
    per = np.where(quad, 0.5 * d * d, delta * (a - 0.5 * delta))
    g = np.clip(d, -delta, delta)
    n = d.size
    if weights is not None:
        per = per * weights
        g = g * weights
    return float(per.sum() / n), g / n


class Categorical:
    """Batch of categorical distributions given by unnormalised ``logits`` ``(B, A)``.

    Besides values it gives the gradients, w.r.t. the logits, of a weighted sum of
    log-probabilities or entropies -- the two pieces of every policy-gradient loss:

    * d log pi(a) / d logits = onehot(a) - pi
    * d H / d logits = -pi * (log pi + H)

    Example:
        >>> d = Categorical(np.log(np.array([[0.25, 0.75]])))
        >>> np.round(d.log_prob(np.array([1])), 4).tolist(), np.round(d.entropy(), 4).tolist()
        ([-0.2877], [0.5623])
        >>> np.round(d.log_prob_grad(np.array([1]), np.ones(1)), 6).tolist()
        [[-0.25, 0.25]]
    """

    def __init__(self, logits: np.ndarray) -> None:
        self.logits = logits
        self.log_probs = log_softmax(logits)
        self.probs = np.exp(self.log_probs)

    def sample(self, rng: np.random.Generator) -> np.ndarray:
        """One action per row by inverse-CDF sampling (vectorised, no Python loop)."""
        cdf = np.cumsum(self.probs, axis=-1)
        u = rng.random(cdf.shape[:-1] + (1,)) * cdf[..., -1:]
        return np.minimum((cdf < u).sum(axis=-1), cdf.shape[-1] - 1)

    def mode(self) -> np.ndarray:
        """Most likely action per row."""
        return self.logits.argmax(axis=-1)

    def log_prob(self, actions: np.ndarray) -> np.ndarray:
        """``log pi(a_i)`` for each row ``i``."""
        return np.take_along_axis(self.log_probs, actions[:, None].astype(np.intp), axis=1)[:, 0]

    def entropy(self) -> np.ndarray:
        """Entropy ``-sum pi log pi`` of each row."""
        return -(self.probs * self.log_probs).sum(axis=-1)

    def log_prob_grad(self, actions: np.ndarray, weights: np.ndarray) -> np.ndarray:
        """Gradient of ``sum_i weights_i * log pi(a_i)`` w.r.t. the logits."""
        g = -self.probs * weights[:, None]
        g[np.arange(len(actions)), actions.astype(np.intp)] += weights
        return g

    def entropy_grad(self, weights: np.ndarray) -> np.ndarray:
        """Gradient of ``sum_i weights_i * H_i`` w.r.t. the logits."""
        h = self.entropy()
        return -weights[:, None] * self.probs * (self.log_probs + h[:, None])
