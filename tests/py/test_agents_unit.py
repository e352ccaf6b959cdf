"""Fast unit tests of the agents' building blocks on hand-built transitions and nets."""

import gymnasium as gym
import numpy as np
import pytest

from rlf.agents import (
    A2CConfig,
    DQNAgent,
    DQNConfig,
    DuelingQNet,
    EnvPool,
    PPOConfig,
    PrioritizedReplayBuffer,
    ReinforceAgent,
    ReinforceConfig,
    ReplayBuffer,
    StopFlag,
    SumTree,
    clipped_surrogate,
    collect_rollout,
    compute_gae,
    train,
    train_a2c,
    train_dqn,
    train_ppo,
    train_reinforce,
)
from rlf.agents.a2c import A2CAgent
from rlf.agents.common import Monitor, TrainResult
from rlf.agents.reinforce import Episode
from rlf.agents.replay import Batch
from rlf.nn import Categorical, Linear, gradcheck, gradcheck_module


class CounterEnv(gym.Env):
    """obs = [t]; reward 1 per step; terminates when t reaches `terminate_at` (if any)."""

    observation_space = gym.spaces.Box(-np.inf, np.inf, (1,), np.float64)
    action_space = gym.spaces.Discrete(2)

    def __init__(self, terminate_at=None):
        self.terminate_at = terminate_at

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.t = 0
        return np.array([0.0]), {}

    def step(self, action):
        self.t += 1
        term = self.terminate_at is not None and self.t >= self.terminate_at
        return np.array([float(self.t)]), 1.0, term, False, {}


def counter_env(max_steps=3, terminate_at=None):
    return lambda: gym.wrappers.TimeLimit(CounterEnv(terminate_at), max_episode_steps=max_steps)


def const_linear(values):
    """A Linear layer on 1-D input whose output is the constant vector `values`."""
    lin = Linear(1, len(values), rng=np.random.default_rng(0))
    lin.params["W"][:] = 0.0
    lin.params["b"][:] = values
    return lin


# --- DQN ---------------------------------------------------------------------------------------


def test_double_dqn_online_chooses_target_evaluates():
    cfg = DQNConfig(double=True, gamma=0.5)
    agent = DQNAgent(cfg, 1, 2, np.random.default_rng(0))
    agent.q = const_linear([2.0, 0.0])  # online prefers action 0 in s'
    agent.q_target = const_linear([1.0, 5.0])  # target would prefer action 1
    batch = Batch(np.zeros((2, 1)), np.zeros(2, int), np.ones(2), np.zeros((2, 1)), np.array([0.0, 1.0]), np.arange(2))
    assert agent.targets(batch).tolist() == [1.0 + 0.5 * 1.0, 1.0]  # Q^-(s', argmax Q) = 1
    agent.cfg = DQNConfig(double=False, gamma=0.5)
    assert agent.targets(batch).tolist() == [1.0 + 0.5 * 5.0, 1.0]  # vanilla: max Q^- = 5
    buggy = DQNAgent(DQNConfig(double=True, gamma=0.5, bug="online_target"), 1, 2, np.random.default_rng(0))
    buggy.q, buggy.q_target = agent.q, agent.q_target
    assert buggy.targets(batch).tolist() == [1.0 + 0.5 * 2.0, 1.0]  # chapter bug: max Q = 2


def test_dqn_targets_terminated_vs_truncated():
    agent = DQNAgent(DQNConfig(double=False, gamma=0.9), 1, 2, np.random.default_rng(0))
    agent.q_target = const_linear([3.0, 4.0])
    # row 0: truncated (stored terminated=0) -> bootstrap; row 1: terminated -> no bootstrap
    batch = Batch(np.zeros((2, 1)), np.zeros(2, int), np.ones(2), np.zeros((2, 1)), np.array([0.0, 1.0]), np.arange(2))
    assert agent.targets(batch).tolist() == pytest.approx([1.0 + 0.9 * 4.0, 1.0])


def test_dqn_stores_true_final_obs_and_only_terminations():
    # TimeLimit truncates at 3 steps; CounterEnv never terminates
    res = train_dqn(DQNConfig(total_steps=7, learning_starts=100, threshold=None), env_fn=counter_env(3))
    buf = res.model.buffer
    assert buf.next_obs[:7, 0].tolist() == [1, 2, 3, 1, 2, 3, 1]  # s' at truncation is the final obs
    assert buf.obs[:7, 0].tolist() == [0, 1, 2, 0, 1, 2, 0]
    assert buf.terminated[:7].sum() == 0  # truncation is not termination
    res = train_dqn(DQNConfig(total_steps=7, learning_starts=100, threshold=None), env_fn=counter_env(10, terminate_at=2))
    assert res.model.buffer.terminated[:7].tolist() == [0, 1, 0, 1, 0, 1, 0]
    res = train_dqn(DQNConfig(total_steps=4, learning_starts=100, threshold=None, bootstrap_on_truncation=False),
                    env_fn=counter_env(3))
    assert res.model.buffer.terminated[:4].tolist() == [0, 0, 1, 0]  # the chapter's done flag


def test_dueling_head_gradients_and_identifiability():
    net = DuelingQNet(3, 4, (5,), rng=np.random.default_rng(0))
    x = np.random.default_rng(1).normal(size=(6, 3))
    assert max(gradcheck_module(net, x).values()) < 1e-6
    q = net(x)
    v = net.value(net.trunk(x))
    assert np.allclose(q.mean(axis=1, keepdims=True), v)  # mean_a Q = V


def test_dqn_update_reduces_td_error_and_bug_parsing():
    cfg = DQNConfig(batch_size=32, max_grad_norm=None)
    rng = np.random.default_rng(0)
    agent = DQNAgent(cfg, 2, 2, rng)
    obs = rng.normal(size=(32, 2))
    batch = Batch(obs, rng.integers(0, 2, 32), np.ones(32), obs, np.ones(32), np.arange(32))
    losses = [agent.update(batch) for _ in range(200)]
    assert losses[-1] < 0.05 * losses[0]
    assert DQNConfig(bug="chapter").bugs() == {"online_target", "grad_through_target", "no_zero_grad"}
    with pytest.raises(ValueError):
        DQNConfig(bug="typo").bugs()


def test_grad_through_target_is_the_full_gradient():
    """With the bug the update follows d/dtheta of (Q(s,a) - r - gamma max Q(s'))^2 entirely."""
    cfg = DQNConfig(bug="online_target,grad_through_target", loss="mse", max_grad_norm=None, gamma=0.9)
    rng = np.random.default_rng(0)
    agent = DQNAgent(cfg, 2, 2, rng)
    obs, nxt = rng.normal(size=(8, 2)), rng.normal(size=(8, 2))
    acts = rng.integers(0, 2, 8)
    term = np.array([0, 1, 0, 0, 1, 0, 0, 0.0])
    batch = Batch(obs, acts, np.ones(8), nxt, term, np.arange(8))
    agent.opt.lr = 0.0
    agent.update(batch)
    w = agent.q.layers[0].params["W"]

    def full_loss():
        q, qn = agent.q(obs)[np.arange(8), acts], agent.q(nxt).max(axis=1)
        return float(np.mean((q - 1.0 - 0.9 * (1 - term) * qn) ** 2))

    from rlf.nn import numerical_gradient, rel_error
    assert rel_error(agent.q.layers[0].grads["W"], numerical_gradient(full_loss, w)) < 1e-6


def test_broadcast_bug_pulls_to_mean_target():
    rng = np.random.default_rng(0)
    good, bad = (DQNAgent(DQNConfig(loss="mse", bug=b, learning_rate=0.01), 1, 1, np.random.default_rng(0)) for b in ("", "broadcast"))
    obs = rng.normal(size=(64, 1))
    batch = Batch(obs, np.zeros(64, int), obs[:, 0] * 3, obs, np.ones(64), np.arange(64))
    for _ in range(500):
        good.update(batch)
        bad.update(batch)
    assert np.corrcoef(good.q(obs)[:, 0], obs[:, 0] * 3)[0, 1] > 0.99
    assert np.std(bad.q(obs)[:, 0]) < 0.2 * np.std(obs[:, 0] * 3)  # collapsed toward the mean


def test_replay_ring_and_prioritized_sampling():
    buf = ReplayBuffer(4, 1)
    for i in range(6):
        buf.add(np.array([i]), i % 2, float(i), np.array([i + 1]), i == 5)
    assert len(buf) == 4 and sorted(buf.rewards.tolist()) == [2, 3, 4, 5]
    tree = SumTree(5)
    assert tree.capacity == 8
    tree.update(np.array([0, 3, 3, 4]), np.array([1.0, 2.0, 2.0, 1.0]))
    assert tree.total == 4.0
    per = PrioritizedReplayBuffer(16, 1, alpha=1.0)
    for i in range(4):
        per.add(np.array([i]), 0, 0.0, np.array([i]), False)
    per.update_priorities(np.arange(4), np.array([1.0, 2.0, 3.0, 4.0]) - per.eps)
    b = per.sample(4000, np.random.default_rng(0), beta=1.0)
    freq = np.bincount(b.indices, minlength=4) / 4000
    assert np.allclose(freq, [0.1, 0.2, 0.3, 0.4], atol=0.02)
    # IS weights (N P(i))^-beta / max: proportional to 1/p with beta = 1
    assert np.allclose(b.weights[b.indices == 3][0], 0.25)


# --- returns, GAE, rollouts -----------------------------------------------------------------------


def test_gae_truncation_vs_termination():
    # two envs, 3 steps; env 0 truncated at t=1 (final obs value 10), env 1 terminated at t=1
    r = np.ones((3, 2))
    v = np.zeros((3, 2))
    nv = np.array([[0.0, 0.0], [10.0, 10.0], [2.0, 2.0]])
    term = np.array([[0, 0], [0, 1], [0, 0.0]])
    dones = np.array([[0, 0], [1, 1], [0, 0.0]])
    adv, ret = compute_gae(r, v, nv, term, dones, gamma=0.5, lam=1.0)
    assert adv[:, 0].tolist() == [1 + 0.5 * (1 + 0.5 * 10), 1 + 0.5 * 10, 1 + 0.5 * 2]
    assert adv[:, 1].tolist() == [1 + 0.5 * 1, 1.0, 1 + 0.5 * 2]
    adv0, _ = compute_gae(r, v, nv, term, dones, gamma=0.5, lam=0.0)
    assert adv0[:, 0].tolist() == [1.0, 6.0, 2.0]  # lam = 0: the one-step TD error
    assert np.array_equal(ret, adv + v)


def test_rollout_bootstraps_final_obs_not_reset_obs():
    pool = EnvPool(counter_env(3), 2, seed=0)
    obs = pool.reset()
    actor = const_linear([0.0, 0.0])
    critic = Linear(1, 1, rng=np.random.default_rng(0))
    critic.params["W"][:] = 1.0  # V(s) = t
    critic.params["b"][:] = 0.0
    mon = Monitor(TrainResult("x", 0), total_steps=100, threshold=None)
    ro, obs, step = collect_rollout(pool, obs, actor, critic, 4, np.random.default_rng(0), mon, 0)
    assert step == 8
    assert ro.values[:, 0].tolist() == [0, 1, 2, 0]
    assert ro.next_values[:, 0].tolist() == [1, 2, 3, 1]  # V(final obs) = 3 at truncation
    assert ro.terminated.sum() == 0 and ro.dones[:, 0].tolist() == [0, 0, 1, 0]
    assert mon.r.episode_lengths == [3, 3]
    ro2, *_ = collect_rollout(pool, pool.reset(), actor, critic, 4, np.random.default_rng(0), mon, 0,
                              bootstrap_on_truncation=False)
    assert ro2.terminated[:, 0].tolist() == [0, 0, 1, 0]


def test_reinforce_bootstraps_truncated_only_with_baseline():
    ep_tr = Episode(np.zeros((2, 1)), np.zeros(2, int), np.ones(2), np.array([5.0]), truncated=True)
    ep_te = Episode(np.zeros((2, 1)), np.zeros(2, int), np.ones(2), np.array([5.0]), truncated=False)
    plain = ReinforceAgent(ReinforceConfig(gamma=0.5), 1, 2, np.random.default_rng(0))
    assert plain.returns([ep_tr]).tolist() == [1.5, 1.0]  # no critic: cut
    base = ReinforceAgent(ReinforceConfig(gamma=0.5, baseline=True), 1, 2, np.random.default_rng(0))
    base.value = Linear(1, 1, rng=np.random.default_rng(0))
    base.value.params["W"][:] = 2.0
    base.value.params["b"][:] = 0.0  # V(final) = 10
    assert base.returns([ep_tr]).tolist() == [1.5 + 0.25 * 10, 1.0 + 0.5 * 10]
    assert base.returns([ep_te]).tolist() == [1.5, 1.0]


def test_a2c_actor_gradient_treats_advantage_as_constant():
    pool = EnvPool(counter_env(4), 2, seed=0)
    agent = A2CAgent(A2CConfig(max_grad_norm=1e9, learning_rate=0.0), 1, 2, np.random.default_rng(0))
    mon = Monitor(TrainResult("x", 0), total_steps=100, threshold=None)
    ro, *_ = collect_rollout(pool, pool.reset(), agent.ac.actor, agent.ac.critic, 5, np.random.default_rng(1), mon, 0)
    adv, ret = agent.advantages(ro)
    agent.update(ro)
    obs, acts = ro.obs.reshape(-1, 1), ro.actions.reshape(-1)
    w = agent.ac.actor.layers[0].params["W"]

    from rlf.nn import numerical_gradient, rel_error
    actor_loss = lambda: -float(np.mean(adv * Categorical(agent.ac.actor(obs)).log_prob(acts)))  # noqa: E731
    assert rel_error(agent.ac.actor.layers[0].grads["W"], numerical_gradient(actor_loss, w)) < 1e-6
    wc = agent.ac.critic.layers[0].params["W"]
    critic_loss = lambda: 0.5 * 0.5 * float(np.mean((agent.ac.critic(obs)[:, 0] - ret) ** 2))  # noqa: E731
    assert rel_error(agent.ac.critic.layers[0].grads["W"], numerical_gradient(critic_loss, wc)) < 1e-6


def test_clipped_surrogate_gradient():
    rng = np.random.default_rng(0)
    old = np.log(rng.uniform(0.2, 0.8, 50))
    adv = rng.normal(size=50)
    new = old + rng.uniform(-0.5, 0.5, 50)
    ratio = np.exp(new - old)
    keep = np.abs(np.abs(ratio - 1) - 0.2) > 1e-3  # stay off the clip boundary
    new, old, adv = new[keep], old[keep], adv[keep]
    assert gradcheck(lambda x: clipped_surrogate(x, old, adv, 0.2)[:2], new) < 1e-6
    _, g, frac = clipped_surrogate(old, old, adv, 0.2)
    assert frac == 0.0 and np.allclose(g, -adv / len(adv))  # rho = 1: vanilla policy gradient


# --- training loop plumbing -----------------------------------------------------------------------


@pytest.mark.parametrize("fn,cfg", [
    (train_dqn, DQNConfig(learning_starts=50)),
    (train_reinforce, ReinforceConfig(episodes_per_update=1)),
    (train_a2c, A2CConfig()),
    (train_ppo, PPOConfig(n_steps=16)),
])
def test_callback_stop_flag_and_budget(fn, cfg):
    seen = []
    res = fn(cfg, callback=lambda info: seen.append(info) or len(seen) >= 3)
    assert res.stopped_by == "callback" and len(seen) == 3 and res.steps < 2000
    assert {"step", "episode", "return", "length", "mean100", "loss", "elapsed"} <= set(seen[0])
    flag = StopFlag()
    res = fn(cfg, callback=lambda info: flag.set() if info["episode"] == 2 else None, stop=flag)
    assert res.stopped_by == "stop_flag" and len(res.episode_returns) >= 2
    cfg.total_steps, cfg.threshold = 256, None
    res = fn(cfg)
    assert res.stopped_by == "budget" and 256 <= res.steps < 256 + 300
    d = res.to_dict()
    assert "model" not in d or d["model"] is None
    assert d["steps_to_threshold"] is None and isinstance(d["episode_returns"], list)


def test_steps_to_threshold_uses_last_100_mean():
    r = TrainResult("x", 0)
    mon = Monitor(r, total_steps=10**9, threshold=475.0, stop_at_threshold=False)
    for i in range(99):
        mon.episode(500.0, 500, (i + 1) * 500)
    assert r.steps_to_threshold is None  # fewer than 100 episodes
    mon.episode(500.0, 500, 50_000)
    assert r.steps_to_threshold == 50_000
    r2 = TrainResult("x", 0)
    mon2 = Monitor(r2, total_steps=10**9, threshold=475.0)
    for i in range(150):
        mon2.episode(400.0 if i < 50 else 500.0, 1, i + 1)
    assert r2.steps_to_threshold == 125  # 25 x 400 + 75 x 500 = 475 x 100
    assert r2.stopped_by == "threshold"


def test_train_dispatcher():
    res = train("ppo", total_steps=256, threshold=None, seed=3)
    assert res.agent == "ppo" and res.seed == 3
    with pytest.raises(ValueError):
        train("sarsa")
