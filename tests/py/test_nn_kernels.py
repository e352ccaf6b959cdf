"""Both kernel backends compute the same layers: values and gradients agree to rounding."""

import numpy as np
import pytest

from rlf.nn import kernels, mlp


@pytest.fixture(params=kernels.BACKENDS)
def backend(request):
    previous = kernels.use(request.param)
    yield request.param
    kernels.use(previous)


def _reference_products(x, W, b, g):
    return x @ W + b, x.reshape(-1, x.shape[-1]).T @ g.reshape(-1, g.shape[-1]), g @ W.T


@pytest.mark.parametrize("out", [1, 2, 12])  # every branch: einsum, short output, wide output
@pytest.mark.parametrize("shape", [(7, 5), (40, 5), (3, 9, 5), (5,)])  # few rows, many, 3-d, 1-d
def test_products_match_plain_numpy(backend, shape, out):
    rng = np.random.default_rng(0)
    x = rng.normal(size=shape)
    W, b = rng.normal(size=(5, out)), rng.normal(size=out)
    g = rng.normal(size=shape[:-1] + (out,))
    y, gw, gx = _reference_products(x, W, b, g)
    np.testing.assert_allclose(kernels.affine(x, W, b), y, rtol=1e-12, atol=1e-12)
    assert kernels.affine(x, W, b).shape == y.shape
    np.testing.assert_allclose(kernels.grad_weight(x, g), gw, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(kernels.grad_input(g, W), gx, rtol=1e-12, atol=1e-12)


def test_tanh_matches_numpy_everywhere(backend):
    x = np.concatenate([np.linspace(-30, 30, 10001), [-1e300, -800.0, 0.0, 800.0, 1e300]])
    out = kernels.tanh(x)
    np.testing.assert_allclose(out, np.tanh(x), rtol=0, atol=5e-16)
    assert np.all(np.abs(out) <= 1.0)


def test_portable_backend_wrong_formula_would_be_caught():
    # the agreement tests can fail: a tanh off by one ulp-scale bias is far above 5e-16
    x = np.linspace(-3, 3, 101)
    assert np.max(np.abs((2 / (1 + np.exp(-2 * x)) - 1 + 1e-12) - np.tanh(x))) > 5e-16


def test_network_forward_backward_identical_across_backends():
    results = {}
    for name in kernels.BACKENDS:
        previous = kernels.use(name)
        try:
            net = mlp([4, 16, 16, 2], rng=np.random.default_rng(1), activation="tanh")
            x = np.random.default_rng(2).normal(size=(32, 4))
            y = net.forward(x)
            net.zero_grad()
            net.backward(np.ones_like(y))
            results[name] = (y, [g.copy() for _, _, g in net.named_parameters()])
        finally:
            kernels.use(previous)
    (ya, ga), (yb, gb) = results.values()
    np.testing.assert_allclose(ya, yb, rtol=1e-12, atol=1e-13)
    assert len(ga) == len(gb) > 0
    for a, b in zip(ga, gb):
        np.testing.assert_allclose(a, b, rtol=1e-10, atol=1e-12)


def test_unknown_backend_is_refused():
    with pytest.raises(ValueError, match="unknown kernel backend"):
        kernels.use("cuda")
