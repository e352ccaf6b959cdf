"""Payload builders: numbers, structure and clear errors."""

import json
import math

import numpy as np
import pytest

from rlf.viz import (SCHEMAS, backup_payload, bandit_payload, learning_curve_delta,
                     learning_curve_payload, q_table_payload, running_mean, schema_kind,
                     to_json, value_iteration_sweep_payload)
from rlf.viz.examples import frozenlake_model


def _json_roundtrip(p):
    assert json.loads(to_json(p)) == p


# ---------------------------------------------------------------- q-table

def test_q_table_values_greedy_terminal():
    q = np.array([[0.1, 0.5, 0.2, 0.0], [0.3, 0.3, 0.1, 0.0], [9, 9, 9, 9], [0, 0, 0, 1.0]])
    p = q_table_payload(q, shape=(2, 2), terminal={2})
    assert p["schema"] == SCHEMAS["q-table"]
    assert p["value"] == [0.5, 0.3, 9.0, 1.0]
    assert p["greedy"] == [[1], [0, 1], [], [3]]
    assert p["terminal"] == [False, False, True, False]
    assert [a["name"] for a in p["actions"]] == ["left", "down", "right", "up"]
    assert [a["arrow"] for a in p["actions"]] == ["←", "↓", "→", "↑"]
    assert p["reference"] is None
    _json_roundtrip(p)


def test_q_table_rounds_and_rejects_bad_input():
    p = q_table_payload(np.array([[1 / 3, 0, 0, 0]]))
    assert p["q"][0][0] == 0.333333
    with pytest.raises(ValueError, match="does not match 3 states"):
        q_table_payload(np.zeros((3, 4)), shape=(2, 2))
    with pytest.raises(ValueError, match="finite"):
        q_table_payload(np.array([[np.nan, 0, 0, 0]]))
    with pytest.raises(ValueError, match="2-D"):
        q_table_payload(np.zeros(4))
    with pytest.raises(ValueError, match="reference_q shape"):
        q_table_payload(np.zeros((2, 4)), reference_q=np.zeros((3, 4)))


def test_q_table_diff_view():
    q = np.array([[1.0, 0.0], [0.0, 2.0]])
    ref = np.array([[0.5, 0.0], [3.0, 1.0]])
    p = q_table_payload(q, action_names=["a", "b"], reference_q=ref)
    r = p["reference"]
    assert r["diff"] == [[0.5, 0.0], [-3.0, 1.0]]
    assert r["value_diff"] == [0.5, -1.0]
    assert r["policy_agrees"] == [True, False]
    assert r["n_policy_disagreements"] == 1 and r["max_abs_diff"] == 3.0
    assert [a["arrow"] for a in p["actions"]] == [None, None]


# ---------------------------------------------------------------- backups

def _q_manual(P, v, s, a, gamma):
    return sum(p * (r + gamma * (0 if d else v[s2])) for p, s2, r, d in P[s][a])


def test_v_backup_matches_bellman_both_variants():
    P = frozenlake_model()
    rng = np.random.default_rng(0)
    v = rng.random(16)
    pi = rng.dirichlet(np.ones(4), size=16)
    b = backup_payload(P, state=9, v=v, pi=pi, gamma=0.95)
    qs = [_q_manual(P, v, 9, a, 0.95) for a in range(4)]
    assert b["variants"]["expectation"]["result"] == pytest.approx(pi[9] @ qs, abs=1e-6)
    assert b["variants"]["optimality"]["result"] == pytest.approx(max(qs), abs=1e-6)
    assert b["variants"]["optimality"]["argmax"] == [int(np.argmax(qs))]
    # tree: 1 state root, 4 action nodes, 3 transitions each
    kinds = [n["kind"] for n in b["nodes"]]
    assert kinds.count("action") == 4 and kinds.count("state") == 1 + 12
    assert b["nodes"][0]["id"] == b["root"] and b["nodes"][0]["depth"] == 0
    ids = {n["id"] for n in b["nodes"]}
    assert all(e["source"] in ids and e["target"] in ids for e in b["edges"])
    pol = [e for e in b["edges"] if e["kind"] == "policy"]
    assert [e["pi"] for e in pol] == pytest.approx(list(pi[9]), abs=1e-6)
    # each action line's terms add up to its value; the final line is the result
    for m in ("expectation", "optimality"):
        lines = b["variants"][m]["lines"]
        for ln in lines[:-1]:
            assert sum(t["value"] for t in ln["terms"]) == pytest.approx(ln["value"], abs=1e-5)
        assert lines[-1]["value"] == b["variants"][m]["result"]
        assert lines[-1]["op"] == ("sum" if m == "expectation" else "max")
    _json_roundtrip(b)


def test_terminal_transition_bootstraps_zero():
    P = {0: {0: [(1.0, 1, 1.0, True)]}, 1: {0: [(1.0, 1, 0.0, True)]}}
    b = backup_payload(P, state=0, v=[0.0, 100.0], gamma=0.9, action_names=["go"])
    assert b["variants"]["optimality"]["result"] == 1.0
    term = b["variants"]["optimality"]["lines"][0]["terms"][0]
    assert term["terminal"] is True and term["expr"] == "1·(1 + 0.9·0)"
    assert b["policy"] == "uniform"


def test_q_backup_expectation_and_max():
    P = frozenlake_model()
    q = np.arange(64, dtype=float).reshape(16, 4) / 64
    pi = np.full((16, 4), 0.25)
    b = backup_payload(P, state=10, q=q, pi=pi, gamma=0.9, kind="q", action=1)
    exp = sum(p * (r + 0.9 * (0 if d else pi[s2] @ q[s2])) for p, s2, r, d in P[10][1])
    opt = sum(p * (r + 0.9 * (0 if d else q[s2].max())) for p, s2, r, d in P[10][1])
    assert b["variants"]["expectation"]["result"] == pytest.approx(exp, abs=1e-6)
    assert b["variants"]["optimality"]["result"] == pytest.approx(opt, abs=1e-6)
    assert b["nodes"][0]["kind"] == "action" and b["action"] == 1
    assert b["old_value"] == pytest.approx(q[10, 1])


@pytest.mark.parametrize("kwargs,msg", [
    ({"kind": "x"}, "kind must be"),
    ({"mode": "mean"}, "mode must be"),
    ({"gamma": 1.5}, "gamma must be"),
    ({"state": 99}, "out of range"),
    ({"kind": "q"}, "needs q"),
    ({"v": np.zeros(3)}, "shape"),
    ({"pi": np.zeros((2, 2))}, "pi must have shape"),
])
def test_backup_errors(kwargs, msg):
    P = frozenlake_model()
    args = {"state": 0, "v": np.zeros(16), **kwargs}
    with pytest.raises(ValueError, match=msg):
        backup_payload(P, **args)


def test_sweep_in_place_vs_synchronous():
    P = frozenlake_model(slippery=False)
    v0 = np.zeros(16)
    terminal = [5, 7, 11, 12, 15]
    sync = value_iteration_sweep_payload(P, v0, gamma=0.9, terminal=terminal, in_place=False,
                                         order=[14, 13])
    inpl = value_iteration_sweep_payload(P, v0, gamma=0.9, terminal=terminal, in_place=True,
                                         order=[14, 13])
    assert [s["new"] for s in sync["steps"]] == [1.0, 0.0]
    assert [s["new"] for s in inpl["steps"]] == [1.0, 0.9]   # 13 sees the fresh v(14)
    assert inpl["v_after"][13] == 0.9 and sync["v_after"][13] == 0.0
    assert inpl["delta"] == 1.0
    full = value_iteration_sweep_payload(P, v0, terminal=terminal)
    assert [s["state"] for s in full["steps"]] == [s for s in range(16) if s not in terminal]
    assert all(s["backup"]["mode"] == "optimality" for s in full["steps"])


# ---------------------------------------------------------------- bandit

def test_bandit_payload_fields():
    p = bandit_payload([1, 2, 3], [0.1, 0.2, 0.3], ucb_bonus=[1, 0.5, 0.2],
                       true_means=[0.0, 0.5, 0.1], regret=np.arange(10.0),
                       pct_optimal=np.linspace(0, 100, 10), max_points=4)
    assert p["t"] == 6 and p["optimal_arm"] == 1 and p["greedy_arm"] == 2
    assert p["curves"]["x"] == [1, 4, 7, 10] and p["curves"]["regret"] == [0.0, 3.0, 6.0, 9.0]
    assert p["arm_names"] == ["arm 0", "arm 1", "arm 2"]
    _json_roundtrip(p)


def test_bandit_posteriors():
    p = bandit_payload([0, 0], [0, 0], posterior={"alpha": [1, 2], "beta": [1, 2]}, n_grid=11)
    post = p["posterior"]
    assert post["std"][0] == pytest.approx(math.sqrt(1 / 12), abs=1e-6)
    assert len(post["x"]) == 11 and len(post["density"]) == 2
    assert post["density"][0] == pytest.approx([1.0] * 11)     # Beta(1,1) is uniform
    dx = post["x"][1] - post["x"][0]
    assert sum(post["density"][1]) * dx == pytest.approx(1.0, abs=0.05)
    g = bandit_payload([1], [0.0], posterior=([0.0], [1.0]), posterior_family="gaussian")
    assert g["posterior"]["family"] == "gaussian"
    assert max(g["posterior"]["density"][0]) == pytest.approx(1 / math.sqrt(2 * math.pi), abs=1e-3)


@pytest.mark.parametrize("kwargs,msg", [
    ({"counts": [1, 2], "estimates": [0.0]}, "must be"),
    ({"counts": [-1], "estimates": [0.0]}, "non-negative"),
    ({"counts": [1], "estimates": [0.0], "posterior": {"alpha": [0], "beta": [1]}}, "alpha > 0"),
    ({"counts": [1], "estimates": [0.0], "pct_optimal": [150]}, "percentage"),
    ({"counts": [1], "estimates": [0.0], "regret": [1, 2], "pct_optimal": [1]}, "same length"),
    ({"counts": [1], "estimates": [0.0], "last_arm": 3}, "out of range"),
])
def test_bandit_errors(kwargs, msg):
    with pytest.raises(ValueError, match=msg):
        bandit_payload(**kwargs)


# ---------------------------------------------------------------- learning curves

def test_learning_curve_panels_and_running_mean():
    p = learning_curve_payload({"return": [1, 2, 3, 4], "epsilon": [1, .5, .2, .1],
                                "loss": [3, 2, 1, 0.5], "custom": [1, 1, 1, 1]}, window=3)
    assert [pn["id"] for pn in p["panels"]] == ["return", "schedule", "loss", "custom"]
    assert p["streams"][0]["running_mean"] == [1.0, 1.5, 2.0, 3.0]
    assert p["streams"][1]["running_mean"] is None
    assert p["streams"][2]["x"] == [1, 2, 3, 4]
    assert running_mean([5], 10).tolist() == [5.0]


def test_delta_equals_tail_of_full_payload():
    rng = np.random.default_rng(1)
    streams = {"return": rng.normal(size=50), "loss": rng.random(50)}
    full = learning_curve_payload(streams, window=7)
    d = learning_curve_delta(streams, start=40, window=7)
    assert d["schema"] == SCHEMAS["learning-curve-delta"]
    for s in full["streams"]:
        ds = d["streams"][s["name"]]
        assert ds["x"] == s["x"][40:] and ds["y"] == s["y"][40:]
        assert ds["running_mean"] == (None if s["running_mean"] is None
                                      else s["running_mean"][40:])


def test_learning_curve_errors():
    with pytest.raises(ValueError, match="at least one"):
        learning_curve_payload({})
    with pytest.raises(ValueError, match="1-D"):
        learning_curve_payload({"return": [[1, 2]]})
    with pytest.raises(ValueError, match="window"):
        learning_curve_payload({"return": [1]}, window=0)


def test_schema_kind_messages():
    with pytest.raises(ValueError, match="not an rlf.viz payload"):
        schema_kind([1, 2])
    with pytest.raises(ValueError, match="unsupported payload schema 'rlf.viz.q-table/2'"):
        schema_kind({"schema": "rlf.viz.q-table/2"})
