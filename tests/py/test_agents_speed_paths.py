"""The speed paths of rlf.agents.fast give exactly what the plain code gives (same float ops)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from rlf.agents import Batch, DQNAgent, DQNConfig, EnvPool
from rlf.agents.fast import gym_make_step


def _params(agent):
    return [p.copy() for net in (agent.q, agent.q_target) for p in net.parameters()]


@pytest.mark.parametrize("cfg", [
    DQNConfig(max_grad_norm=None, double=True),
    DQNConfig(max_grad_norm=None, loss="mse", dueling=True, tau=0.1),
    DQNConfig(max_grad_norm=None, bug="chapter", tau=0.3),
], ids=["double-hard-copy", "dueling-polyak", "chapter-bugs"])
def test_flat_parameters_train_exactly_like_one_array_per_layer(cfg):
    flat, plain = (DQNAgent(cfg, 3, 2, np.random.default_rng(0), flat=f) for f in (True, False))
    assert hasattr(flat.q, "_flat") and not hasattr(plain.q, "_flat")
    rng = np.random.default_rng(1)
    for t in range(40):
        obs, nxt = rng.normal(size=(16, 3)), rng.normal(size=(16, 3))
        b = Batch(obs, rng.integers(0, 2, 16), rng.normal(size=16), nxt, (rng.random(16) < 0.2) * 1.0, np.arange(16))
        assert flat.update(b) == plain.update(b)
        if t % 5 == 4:
            flat.update_target(), plain.update_target()
    for a, b in zip(_params(flat), _params(plain), strict=True):
        assert np.array_equal(a, b)


def test_gradient_clipping_on_the_flat_vector_matches_to_rounding():
    # one norm over one vector vs the sum of per-layer norms: the same up to summation order
    cfg = DQNConfig(max_grad_norm=0.5)
    flat, plain = (DQNAgent(cfg, 3, 2, np.random.default_rng(0), flat=f) for f in (True, False))
    rng = np.random.default_rng(2)
    for _ in range(20):
        obs = rng.normal(size=(16, 3))
        b = Batch(obs, rng.integers(0, 2, 16), 10 * rng.normal(size=16), obs, np.zeros(16), np.arange(16))
        flat.update(b), plain.update(b)
    for a, b in zip(_params(flat), _params(plain), strict=True):
        assert np.allclose(a, b, rtol=1e-10, atol=1e-12)


def test_act1_is_act_for_one_observation():
    a, b = (DQNAgent(DQNConfig(), 4, 3, np.random.default_rng(5)) for _ in range(2))
    rng = np.random.default_rng(6)
    seen = set()
    for t in range(300):
        obs, eps = rng.normal(size=(1, 4)), (0.0, 0.3, 1.0)[t % 3]
        one, batch = a.act1(obs, eps), b.act(obs, eps)
        assert type(one) is int and batch.shape == (1,) and one == int(batch[0])
        seen.add(one)
    assert seen == {0, 1, 2}
    assert a.rng.random() == b.rng.random()  # the same number of draws


def _values(pool, actions, one):
    pool.reset()
    out = []
    for act in actions:
        o, r, te, tr, f = pool.step1(act) if one else pool.step(np.array([act]))
        out.append((o.tolist(), f.tolist(), float(np.asarray(r).ravel()[0]), bool(np.asarray(te).ravel()[0]),
                    bool(np.asarray(tr).ravel()[0]), list(pool.finished)))
    return out


@pytest.mark.parametrize("kwargs, fast", [({}, True), ({"max_episode_steps": 15}, True),
                                          ({"max_episode_steps": -1}, False)],
                         ids=["gym.make", "own-limit", "no-time-limit"])
def test_gym_make_step_takes_only_gym_makes_wrappers_and_steps_like_them(kwargs, fast):
    env = gym.make("CartPole-v1", **kwargs)
    env.reset(seed=0)
    before = gym_make_step(env)
    env.step(0)
    after = gym_make_step(env)
    if fast:
        assert before is None  # the checker's first step is still to come: ask again
        assert after[0] == env.unwrapped.step and after[1] == env.spec.max_episode_steps
    else:
        assert before is False and after is False
    actions = [t % 2 if t < 100 else 0 for t in range(220)]
    make = lambda: gym.make("CartPole-v1", **kwargs)  # noqa: E731
    fast_pool = EnvPool(make, 1, seed=3)
    assert _values(fast_pool, actions, True) == _values(EnvPool(make, 1, seed=3), actions, False)
    assert bool(fast_pool._fast) == fast
