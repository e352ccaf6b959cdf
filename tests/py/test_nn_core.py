"""Behaviour of the rlf.nn core: optimisers, clipping, target updates, serialisation."""

import numpy as np
import pytest

from rlf.nn import (
    SGD,
    Adam,
    Categorical,
    Linear,
    clip_grad_norm,
    global_grad_norm,
    hard_update,
    load_npz_bytes,
    load_state_dict,
    log_softmax,
    mlp,
    mse_loss,
    polyak_update,
    save_npz_bytes,
    softmax,
    state_dict,
)


def test_softmax_stable_and_normalised():
    x = np.array([[1e4, 0.0, -1e4], [1.0, 2.0, 3.0]])
    s = softmax(x)
    assert np.all(np.isfinite(s)) and np.allclose(s.sum(1), 1.0)
    assert np.allclose(np.exp(log_softmax(x)), s)
    assert np.isfinite(log_softmax(x)).all()


def test_adam_matches_reference_formula():
    lin = Linear(2, 1, rng=np.random.default_rng(0))
    opt = Adam(lin, lr=0.01, eps=1e-8)
    p0 = lin.params["W"].copy()
    m = v = 0.0
    p = p0.copy()
    for t in range(1, 6):
        g = np.full_like(p, float(t))
        lin.grads["W"][:] = g
        lin.grads["b"][:] = 0.0
        opt.step()
        m = 0.9 * m + 0.1 * g
        v = 0.999 * v + 0.001 * g * g
        p = p - 0.01 * (m / (1 - 0.9**t)) / (np.sqrt(v / (1 - 0.999**t)) + 1e-8)
    assert np.allclose(lin.params["W"], p, atol=1e-12)


def test_sgd_momentum():
    lin = Linear(1, 1, rng=np.random.default_rng(0))
    opt = SGD(lin, lr=0.1, momentum=0.9)
    w0 = lin.params["W"].copy()
    for _ in range(2):
        lin.grads["W"][:] = 1.0
        opt.step()
    assert np.allclose(w0 - lin.params["W"], 0.1 * (1 + 1.9))


def test_optimisers_fit_regression():
    rng = np.random.default_rng(0)
    x = rng.normal(size=(64, 3))
    y = x @ np.array([[1.0], [-2.0], [0.5]]) + 0.3
    for make in (lambda n: Adam(n, lr=0.05), lambda n: SGD(n, lr=0.05, momentum=0.9)):
        net = mlp([3, 1], rng=np.random.default_rng(1))
        opt = make(net)
        for _ in range(300):
            opt.zero_grad()
            loss, g = mse_loss(net(x), y)
            net.backward(g)
            opt.step()
        assert loss < 1e-4


def test_gradients_accumulate_until_zeroed():
    net = mlp([2, 3, 1], rng=np.random.default_rng(0))
    x = np.ones((4, 2))
    net(x)
    net.backward(np.ones((4, 1)))
    g1 = [g.copy() for g in net.gradients()]
    net(x)
    net.backward(np.ones((4, 1)))
    assert all(np.allclose(g, 2 * a) for g, a in zip(net.gradients(), g1))
    net.zero_grad()
    assert global_grad_norm(net.gradients()) == 0.0


def test_clip_grad_norm():
    gs = [np.full(4, 3.0), np.full(2, 4.0)]
    before = clip_grad_norm(gs, 2.0)
    assert before == pytest.approx(np.sqrt(36 + 32))
    assert global_grad_norm(gs) == pytest.approx(2.0, rel=1e-5)
    small = [np.array([0.1])]
    clip_grad_norm(small, 2.0)
    assert small[0][0] == 0.1


def test_hard_and_polyak_updates_do_not_alias():
    a = mlp([3, 4, 2], rng=np.random.default_rng(0))
    b = mlp([3, 4, 2], rng=np.random.default_rng(1))
    pa0 = [p.copy() for p in a.parameters()]
    pb0 = [p.copy() for p in b.parameters()]
    polyak_update(b, a, 0.25)
    for pa, pb, p0 in zip(a.parameters(), b.parameters(), pb0):
        assert np.allclose(pb, 0.25 * pa + 0.75 * p0)
    hard_update(b, a)
    a.parameters()[0][...] += 1.0  # changing the source afterwards must not move the copy
    assert np.allclose(b.parameters()[0], pa0[0])


def test_state_dict_and_npz_roundtrip():
    a = mlp([3, 4, 2], rng=np.random.default_rng(0))
    b = mlp([3, 4, 2], rng=np.random.default_rng(1))
    sd = state_dict(a)
    assert set(sd) == {"0.W", "0.b", "2.W", "2.b"}
    load_state_dict(b, sd)
    x = np.ones((2, 3))
    assert np.array_equal(a(x), b(x))
    c = mlp([3, 4, 2], rng=np.random.default_rng(2))
    data = save_npz_bytes(a)
    assert isinstance(data, bytes) and data[:2] == b"PK"
    load_npz_bytes(c, data)
    assert np.array_equal(a(x), c(x))
    with pytest.raises(KeyError):
        load_state_dict(c, {"0.W": sd["0.W"]})
    bad = dict(sd, **{"0.W": np.zeros((2, 2))})
    with pytest.raises(ValueError):
        load_state_dict(c, bad)


def test_categorical_sampling_frequencies():
    rng = np.random.default_rng(0)
    p = np.array([0.1, 0.6, 0.3])
    d = Categorical(np.log(np.tile(p, (20000, 1))))
    a = d.sample(rng)
    freq = np.bincount(a, minlength=3) / len(a)
    assert np.allclose(freq, p, atol=0.015)
    assert d.mode()[0] == 1


def test_float32_parameters_stay_float32():
    net = mlp([4, 8, 2], rng=np.random.default_rng(0), dtype=np.float32)
    y = net(np.zeros((3, 4), np.float32))
    assert y.dtype == np.float32
    net.backward(np.ones_like(y))
    Adam(net).step()
    assert all(p.dtype == np.float32 for p in net.parameters())
