"""n-step DQN targets and the one-env fast path of train_dqn (issue #14)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from rlf.agents.common import EnvPool, make_env_fn
from rlf.agents.dqn import DQN_CARTPOLE, DQNAgent, DQNConfig, _add_n_step, train_dqn
from rlf.agents.replay import ReplayBuffer


def _stored(buf):
    n = len(buf)
    return buf.obs[:n, 0].tolist(), buf.rewards[:n].tolist(), buf.next_obs[:n, 0].tolist(), buf.terminated[:n].tolist()


def test_n_step_sums_n_rewards_and_bootstraps_from_n_steps_ahead():
    buf, q, g = ReplayBuffer(16, 1), [], 0.9
    for t in range(5):  # no episode end: the first transition appears once 3 rewards are known
        _add_n_step(buf, q, (np.array([t]), 0, float(t + 1)), np.array([t + 1]), False, False, 3, g)
    obs, rew, nxt, term = _stored(buf)
    assert obs == [0.0, 1.0, 2.0]
    assert rew == pytest.approx([1 + 2 * g + 3 * g * g, 2 + 3 * g + 4 * g * g, 3 + 4 * g + 5 * g * g])
    assert nxt == [3.0, 4.0, 5.0] and term == [0.0, 0.0, 0.0]


def test_n_step_termination_flushes_every_start_and_truncation_drops_short_tails():
    buf, q = ReplayBuffer(16, 1), []
    for t in range(2):  # terminates after 2 steps with n = 3: both starts see the end
        _add_n_step(buf, q, (np.array([t]), 1, 1.0), np.array([t + 1]), t == 1, t == 1, 3, 0.5)
    assert _stored(buf) == ([0.0, 1.0], [1.5, 1.0], [2.0, 2.0], [1.0, 1.0]) and q == []
    buf, q = ReplayBuffer(16, 1), []
    for t in range(4):  # truncated (not terminal) after 4 steps: only full 3-step windows stored
        _add_n_step(buf, q, (np.array([t]), 1, 1.0), np.array([t + 1]), False, t == 3, 3, 0.5)
    assert _stored(buf) == ([0.0, 1.0], [1.75, 1.75], [3.0, 4.0], [0.0, 0.0]) and q == []


def test_agent_targets_use_gamma_to_the_n():
    cfg = DQNConfig(n_step=3, gamma=0.5, double=False)
    agent = DQNAgent(cfg, 1, 2, np.random.default_rng(0))
    buf = ReplayBuffer(4, 1)
    buf.add(np.array([0.0]), 0, 2.0, np.array([1.0]), False)
    batch = buf.sample(1, np.random.default_rng(0))
    q_next = agent.q_target.forward(batch.next_obs).max(axis=1)
    assert agent.targets(batch) == pytest.approx(2.0 + 0.125 * q_next)
    # a wrong exponent (one-step gamma) would give 2 + 0.5 q
    assert not np.allclose(agent.targets(batch), 2.0 + 0.5 * q_next)


@pytest.mark.parametrize("limit", [None, 20])
def test_step1_gives_the_values_of_step(limit):
    kw = {} if limit is None else {"max_episode_steps": limit}
    a, b = EnvPool(make_env_fn("CartPole-v1", **kw), 1, seed=7), EnvPool(make_env_fn("CartPole-v1", **kw), 1, seed=7)
    a.reset(), b.reset()
    ends = truncs = 0
    for t in range(300):
        act = t % 2 if t < 150 else 0
        o1, r1, te1, tr1, f1 = a.step1(act)
        o2, r2, te2, tr2, f2 = b.step(np.array([act]))
        assert np.array_equal(o1, o2) and np.array_equal(f1, f2)
        assert (r1, te1, tr1) == (r2[0], te2[0], tr2[0]) and a.finished == b.finished
        ends += bool(a.finished)
        truncs += tr1
    assert ends > 0 and a._fast  # gym.make's wrappers only: the fast path was taken
    assert (truncs > 0) == (limit is not None)  # the 20-step limit is honoured by step1's own count


def test_step1_keeps_any_other_wrapper():
    import gymnasium as gym

    class Double(gym.RewardWrapper):
        def reward(self, r):
            return 2 * r

    pool = EnvPool(lambda: Double(gym.make("CartPole-v1")), 1, seed=0)
    pool.reset()
    _, r, *_ = pool.step1(0)
    assert r == 2.0 and pool._fast is False


def test_train_dqn_with_n_step_runs_and_rejects_n_below_1():
    res = train_dqn(replace(DQN_CARTPOLE, n_step=3, total_steps=1500, learning_starts=500, threshold=None))
    assert res.steps == 1500 and res.updates > 0 and np.isfinite(res.losses).all()
    with pytest.raises(ValueError, match="n_step"):
        train_dqn(DQNConfig(n_step=0, total_steps=10))
