"""The teaching bugs of DQN (rlf.agents.dqn_bugs): each produces the symptom BUGS documents, and
the correct rule (rlf.agents.dqn.DQNAgent) does not mention them.

Structural checks only (targets and gradients against what the bug means), so they hold on
every CPU: no test here follows one seed's training trajectory.
"""

from __future__ import annotations

import inspect

import numpy as np
import pytest

from rlf.agents import BUGS, Batch, DQNAgent, DQNConfig
from rlf.agents.dqn_bugs import BuggyDQNAgent
from rlf.nn import numerical_gradient, rel_error


def _batch(rng, b=8, obs_dim=2, n_actions=2):
    obs, nxt = rng.normal(size=(b, obs_dim)), rng.normal(size=(b, obs_dim))
    term = (rng.random(b) < 0.3).astype(float)
    return Batch(obs, rng.integers(0, n_actions, b), rng.normal(size=b), nxt, term, np.arange(b))


def _grads(agent):
    return np.concatenate([g.ravel() for g in agent.q.gradients()])


def _pair(bug, **kw):
    """A correct and a buggy agent with the same initial weights."""
    cfg = dict(loss="mse", max_grad_norm=None, **kw)
    good = DQNAgent(DQNConfig(**cfg), 2, 2, np.random.default_rng(0))
    bad = DQNAgent(DQNConfig(bug=bug, **cfg), 2, 2, np.random.default_rng(0))
    good.opt.lr = bad.opt.lr = 0.0  # look at the gradients, keep the weights
    return good, bad


def test_a_bug_flag_builds_the_buggy_agent_and_the_correct_rule_never_meets_them():
    assert type(DQNAgent(DQNConfig(), 2, 2, np.random.default_rng(0))) is DQNAgent
    assert type(DQNAgent(DQNConfig(bug="broadcast"), 2, 2, np.random.default_rng(0))) is BuggyDQNAgent
    for method in (DQNAgent.targets, DQNAgent.update):
        src = inspect.getsource(method)
        assert "bug" not in src.lower(), method.__name__
        assert len(src.splitlines()) <= 25, f"{method.__name__} no longer fits one screen"


def test_grad_through_target_alone_is_refused_with_the_reason():
    with pytest.raises(ValueError, match="needs 'online_target'"):
        DQNConfig(bug="grad_through_target").bugs()
    assert "online_target" in BUGS["grad_through_target"]  # BUGS says so too
    assert DQNConfig(bug="chapter").bugs() >= {"online_target", "grad_through_target"}


@pytest.mark.parametrize("double", [False, True])
def test_online_target_reads_next_values_from_the_online_net(double):
    good, bad = _pair("online_target", double=double, n_step=2, gamma=0.9)
    batch = _batch(np.random.default_rng(1))
    # let the two nets differ, as they do between target copies
    bad.q_target.layers[0].params["W"][...] += 1.0
    online_max = bad.q.forward(batch.next_obs).max(axis=1)
    expected = batch.rewards + 0.81 * (1 - batch.terminated) * online_max
    assert np.allclose(bad.targets(batch), expected)
    good.q_target.layers[0].params["W"][...] += 1.0
    assert not np.allclose(good.targets(batch), expected)  # the correct agent reads theta^-


@pytest.mark.parametrize("n_step", [1, 3])
def test_grad_through_target_follows_the_full_gradient_with_gamma_to_the_n(n_step):
    _, bad = _pair("online_target,grad_through_target", gamma=0.9, n_step=n_step)
    batch = _batch(np.random.default_rng(2))
    bad.update(batch)
    w = bad.q.layers[0].params["W"]
    rows = np.arange(len(batch.actions))

    def full_loss():  # y is differentiated too, and bootstraps with gamma^n like the targets
        q, qn = bad.q(batch.obs)[rows, batch.actions], bad.q(batch.next_obs).max(axis=1)
        return float(np.mean((q - batch.rewards - 0.9**n_step * (1 - batch.terminated) * qn) ** 2))

    assert rel_error(bad.q.layers[0].grads["W"], numerical_gradient(full_loss, w)) < 1e-6


def test_no_zero_grad_sums_the_gradients_of_every_update():
    good, bad = _pair("no_zero_grad")
    rng = np.random.default_rng(3)
    batches = [_batch(rng) for _ in range(3)]
    total = 0.0
    for b in batches:
        good.update(b)
        total = total + _grads(good)  # each of the correct agent's gradients, alone
        bad.update(b)
    assert np.allclose(_grads(bad), total)
    assert not np.allclose(_grads(good), total)


def test_broadcast_pulls_every_q_value_to_the_mean_target():
    good, bad = _pair("broadcast")
    batch = _batch(np.random.default_rng(4), b=16)
    bad.update(batch)
    # the (B, B) loss has the gradient of regressing each Q(s, a) on the mean of all targets
    y = good.targets(batch)
    mean_y = Batch(batch.obs, batch.actions, np.full_like(y, y.mean()), batch.next_obs,
                   np.ones_like(batch.terminated), batch.indices)  # terminated: y = r exactly
    good.update(mean_y)
    assert np.allclose(_grads(bad), _grads(good))
    good.opt.zero_grad()
    good.update(batch)
    assert not np.allclose(_grads(bad), _grads(good))
