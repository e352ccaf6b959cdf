"""rlf.playground: the playground pages' glue returns exactly what the rlf kernels compute."""

import json

import numpy as np
import pytest

from rlf import playground as pg
from rlf.bandits import UCB1, run_testbed
from rlf.envs import BanditTestbed, GridWorld, tabular_model
from rlf.tabular import policy_evaluation, q_from_v, value_iteration
from rlf.viz import SCHEMAS


def _preset(name):
    return next(p["spec"] for p in pg.grid_presets() if p["id"] == name)


@pytest.mark.parametrize("name", ["five_by_five", "frozen_lake", "cliff", "corridor", "b2_path"])
def test_value_iteration_in_chunks_equals_one_run(name):
    spec = _preset(name)
    pg.grid_new(spec)
    out = None
    for _ in range(1000):
        out = pg.grid_plan("value_iteration", 7)
        if out["converged"]:
            break
    env = pg._make_grid(spec)
    ref = value_iteration(tabular_model(env), spec["gamma"])
    assert out["converged"] and out["sweeps"] == ref.sweeps
    assert out["v"] == ref.v.tolist()  # bit for bit: same sweeps in the same order
    # the heatmap shows max_a Q_k = V_k and the greedy arrows of Q_k
    p = out["payload"]
    assert p["schema"] == SCHEMAS["q-table"]
    assert p["value"] == [round(x, 6) + 0.0 for x in ref.v]


def test_value_iteration_first_sweep_shows_v1():
    spec = {"layout": ["S.G"], "gamma": 0.5, "step_cost": -1.0, "goal_reward": 10.0}
    pg.grid_new(spec)
    out = pg.grid_plan("value_iteration", 1)
    assert out["v"] == [-1.0, 10.0, 0.0]
    assert out["payload"]["value"] == [-1.0, 10.0, 0.0]
    assert out["payload"]["greedy"][1] == [2]  # right, into the goal


def test_policy_evaluation_matches_rlf():
    spec = _preset("five_by_five")
    pg.grid_new(spec)
    out = pg.grid_plan("policy_evaluation", 100_000)
    m = tabular_model(pg._make_grid(spec))
    pi = np.full((m.n_states, m.n_actions), 0.25)
    ref = policy_evaluation(m, pi, spec["gamma"], theta=pg.THETA)
    assert out["converged"] and out["v"] == ref.v.tolist()
    assert out["payload"]["value"] == [round(x, 6) + 0.0 for x in ref.v]
    # switching method starts from zero again
    assert pg.grid_plan("value_iteration", 1)["sweeps"] == 1


def test_editing_walls_changes_the_model():
    spec = dict(_preset("corridor"), layout=["S.#.G"])
    info = pg.grid_new(spec)
    assert info["labels"] == ["S", "", "#", "", "G"]
    out = pg.grid_plan("value_iteration", 1000)
    assert out["v"][0] == 0.0 or out["v"][0] < 0  # the goal is cut off: only step costs


def test_q_learning_chunks_are_reproducible():
    spec = _preset("five_by_five")
    pg.grid_new(spec)
    a = [pg.grid_learn(episodes=5, alpha=0.5, epsilon=0.2, seed=3) for _ in range(4)]
    pg.grid_new(spec)
    b = [pg.grid_learn(episodes=5, alpha=0.5, epsilon=0.2, seed=3) for _ in range(4)]
    assert a[-1]["payload"]["q"] == b[-1]["payload"]["q"] and a[-1]["episodes"] == 20
    assert a[0]["curve"]["schema"] == SCHEMAS["learning-curve"]
    assert a[1]["curve"]["schema"] == SCHEMAS["learning-curve-delta"]
    assert len(a[1]["curve"]["streams"]["return"]["y"]) == 5


def test_q_learning_learns_the_corridor():
    spec = _preset("corridor")
    pg.grid_new(spec)
    for _ in range(20):
        out = pg.grid_learn(episodes=50, alpha=0.5, epsilon=0.2, seed=0)
    ref = value_iteration(tabular_model(pg._make_grid(spec)), spec["gamma"])
    assert np.allclose(out["payload"]["value"], ref.v, atol=1e-3)


def test_bandit_compare_uses_run_testbed():
    pg.bandit_compare_new("bernoulli", k=4, n_runs=30, n_steps=200, seed=5)
    for sid in ("eps", "ucb", "boltzmann", "thompson"):
        out = pg.bandit_compare_run(sid)
    names = [s["name"] for s in out["payload"]["streams"]]
    assert names == ["regret-eps", "optimal-eps", "regret-ucb", "optimal-ucb",
                     "regret-boltzmann", "optimal-boltzmann", "regret-thompson",
                     "optimal-thompson"]
    assert {s["panel"] for s in out["payload"]["streams"]} == {"regret", "optimal"}
    seed = int(np.random.SeedSequence([5, 1]).generate_state(1)[0])
    ref = run_testbed(UCB1(), BanditTestbed.bernoulli_testbed(k=4, n_runs=30, seed=5), 200, seed=seed)
    ucb = next(s for s in out["payload"]["streams"] if s["name"] == "regret-ucb")
    assert ucb["y"] == [round(x, 6) + 0.0 for x in ref.regret]
    assert out["summary"][1]["final_regret"] == round(float(ref.regret[-1]), 3)


def test_bandit_hand_pulls_update_counts_and_posterior():
    pg.bandit_hand_new("thompson", "bernoulli", k=3, seed=2)
    for arm in (0, 0, 2):
        out = pg.bandit_hand_pull(arm)
    p = out["payload"]
    assert p["counts"] == [2, 0, 1] and p["t"] == 3 and p["last_arm"] == 2
    post = p["posterior"]
    assert [a + b for a, b in zip(post["alpha"], post["beta"])] == [4.0, 2.0, 3.0]
    assert len(p["curves"]["regret"]) == 3
    auto = pg.bandit_hand_pull(None)
    assert auto["payload"]["t"] == 4


def test_bandit_hand_ucb_bonus():
    pg.bandit_hand_new("ucb", "gaussian", k=2, seed=0, param=2.0)
    pg.bandit_hand_pull(0)
    out = pg.bandit_hand_pull(1)
    p = out["payload"]
    assert p["ucb_c"] == 2.0
    assert p["ucb_bonus"] == [round(2.0 * np.sqrt(np.log(3) / 1), 6)] * 2
    assert p["true_means"] is None
    assert pg.bandit_hand_pull(0, reveal=True)["payload"]["true_means"] is not None


def test_backup_frozen_lake_hand_checked():
    pg.backup_new("frozen_lake")
    p = pg.backup_view(14)["payload"]
    # V = 0: each of down/right/up reaches the goal with p = 1/3 (r = 1), left never does.
    assert p["variants"]["expectation"]["result"] == 0.25
    assert p["variants"]["optimality"]["result"] == 0.333333
    q = pg.backup_view(14, kind="q", action=2)["payload"]
    # q(14, right) on Q = lookahead of V = 0: 1/3 * 1 (goal) + 1/3 * 0.9 * max_a Q(14, a) (= 1/3)
    assert q["variants"]["optimality"]["result"] == 0.433333


def test_backup_two_by_two_and_sweeps():
    pg.backup_new("two_by_two")
    p = pg.backup_view(0)["payload"]
    assert p["variants"]["expectation"]["result"] == -0.52  # (-0.04 + -1) / 2
    assert p["variants"]["optimality"]["result"] == -0.04
    for _ in range(50):
        out = pg.backup_sweep(1)
    m = pg._SESSION["backup"].model
    assert out["v"] == [round(x, 6) + 0.0 for x in value_iteration(m, 0.9).v]
    greedy = pg.backup_view(0, policy="greedy")["payload"]
    assert greedy["policy"] == "given"
    assert greedy["variants"]["expectation"]["result"] == greedy["variants"]["optimality"]["result"]


def test_backup_sweep_payload_matches_value_iteration():
    pg.backup_new("frozen_lake")
    pg.backup_sweep(3)
    sync = pg.backup_sweep_payload(False)["payload"]
    m = pg._SESSION["backup"].model
    v3 = value_iteration(m, 0.9, max_sweeps=3).v
    v4 = q_from_v(m, v3, 0.9).max(axis=1)
    assert sync["v_after"] == [round(x, 6) + 0.0 for x in v4]
    assert pg.backup_sweep_payload(True)["payload"]["in_place"] is True


def test_call_is_json_and_guards_names():
    out = json.loads(pg.call("grid_presets"))
    assert out[0]["id"] == "five_by_five"
    with pytest.raises(ValueError):
        pg.call("_make_grid", "{}")
    with pytest.raises(ValueError):
        pg.call("grid_presets", "[1]")
    with pytest.raises(TypeError):
        pg.call("grid_plan", '{"nope": 1}')


def test_gridworld_spec_roundtrip():
    spec = _preset("frozen_lake")
    env = pg._make_grid(spec)
    assert isinstance(env, GridWorld) and env.slip == pytest.approx(2 / 3)
