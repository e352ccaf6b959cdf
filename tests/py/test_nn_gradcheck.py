"""Finite-difference gradient checks for every layer, loss and distribution in rlf.nn."""

import numpy as np
import pytest

from rlf.nn import (
    Categorical,
    Linear,
    LogSoftmax,
    ReLU,
    Sequential,
    Softmax,
    Tanh,
    gradcheck,
    gradcheck_module,
    huber_loss,
    mlp,
    mse_loss,
)

TOL = 1e-6


def _x(shape, seed=0):
    x = np.random.default_rng(seed).normal(size=shape)
    # keep ReLU inputs away from the kink at 0, where finite differences are meaningless
    return np.where(np.abs(x) < 0.05, 0.1, x)


@pytest.mark.parametrize(
    "make",
    [
        lambda: Linear(4, 3, rng=np.random.default_rng(0)),
        lambda: Linear(4, 3, rng=np.random.default_rng(0), init="orthogonal", gain=2.0),
        lambda: ReLU(),
        lambda: Tanh(),
        lambda: Softmax(),
        lambda: LogSoftmax(),
        lambda: mlp([4, 8, 8, 3], rng=np.random.default_rng(1), activation="tanh"),
        lambda: Sequential([Linear(4, 5, rng=np.random.default_rng(2)), ReLU(), Linear(5, 3, rng=np.random.default_rng(3)), LogSoftmax()]),
    ],
    ids=["linear", "linear-orth", "relu", "tanh", "softmax", "logsoftmax", "mlp-tanh", "mlp-relu-logsoftmax"],
)
def test_module_gradients(make):
    module = make()
    x = _x((6, 4) if not isinstance(module, (ReLU, Tanh, Softmax, LogSoftmax)) else (6, 3))
    errors = gradcheck_module(module, x)
    assert max(errors.values()) < TOL, errors


def test_relu_mlp_gradients_avoiding_kinks():
    net = mlp([3, 6, 2], rng=np.random.default_rng(4))
    x = _x((5, 3), seed=5)
    h = net.layers[0](x)
    assert np.abs(h).min() > 1e-3  # no pre-activation sits on the kink
    assert max(gradcheck_module(net, x).values()) < TOL


@pytest.mark.parametrize("weights", [None, np.linspace(0.5, 2.0, 7)])
def test_mse_gradient(weights):
    t = _x((7,), 1)
    assert gradcheck(lambda p: mse_loss(p, t, weights), _x((7,), 2)) < TOL


@pytest.mark.parametrize("weights", [None, np.linspace(0.5, 2.0, 7)])
def test_huber_gradient_both_regions(weights):
    t = np.zeros(7)
    p = np.array([-3.0, -1.5, -0.4, 0.2, 0.7, 1.6, 4.0])  # both sides of |d| = delta = 1
    assert gradcheck(lambda q: huber_loss(q, t, 1.0, weights), p) < TOL
    assert gradcheck(lambda q: huber_loss(q, t, 2.0, weights), p) < TOL


def test_categorical_log_prob_and_entropy_gradients():
    logits = _x((5, 4), 3)
    actions = np.array([0, 3, 1, 1, 2])
    w = _x((5,), 4)

    def logp(z):
        d = Categorical(z)
        return float((w * d.log_prob(actions)).sum()), d.log_prob_grad(actions, w)

    def ent(z):
        d = Categorical(z)
        return float((w * d.entropy()).sum()), d.entropy_grad(w)

    assert gradcheck(logp, logits) < TOL
    assert gradcheck(ent, logits) < TOL


def test_loss_refuses_broadcasting():
    with pytest.raises(ValueError):
        mse_loss(np.zeros((4, 1)), np.zeros(4))
    with pytest.raises(ValueError):
        huber_loss(np.zeros((4, 1)), np.zeros(4))
