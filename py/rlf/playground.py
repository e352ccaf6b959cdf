"""Glue for the browser playgrounds (``site/playgrounds/*.html``).

The playground pages run this module in Pyodide inside a Web Worker and call its functions
through a tiny RPC (``site/src/playgrounds/py-worker.js``): JSON arguments in, JSON out.
There is no RL logic here -- every number comes from :mod:`rlf.envs`, :mod:`rlf.tabular`,
:mod:`rlf.bandits` and every picture from an :mod:`rlf.viz` payload. This module only keeps
the state of one playground session between calls (so a long run can be cut into short
chunks that the page can pause between) and converts arguments.

Three sessions, one per page:

* GridWorld (``grid_*``): edit a layout, run value iteration / policy evaluation sweep by
  sweep or Q-learning episode by episode; each chunk returns a ``rlf.viz.q-table/1`` payload.
* Bandit (``bandit_*``): compare strategies on a testbed (learning-curve payload of regret
  and % optimal action) and pull arms by hand (``rlf.viz.bandit/1`` payload).
* Backup explorer (``backup_*``): ``rlf.viz.backup/1`` for any state of a small MDP and
  ``rlf.viz.value-iteration-sweep/1`` for the next sweep.

>>> import json
>>> info = grid_new(grid_presets()[0]["spec"])
>>> info["shape"], info["n_states"]
([5, 5], 25)
>>> out = grid_plan("value_iteration", 500)
>>> out["converged"], round(out["v"][0], 4)
(True, -0.4341)
>>> json.loads(call("grid_plan", '{"method": "value_iteration", "sweeps": 1}'))["converged"]
True
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np

from rlf.envs import (
    GridWorld,
    b2_path,
    corridor,
    five_by_five,
    tabular_model,
)
from rlf.tabular import (
    policy_evaluation,
    q_from_v,
    q_learning,
    value_iteration,
)
from rlf.viz import (
    LearningCurveRecorder,
    q_table_payload,
)
from rlf.viz.sessions import (  # THETA: the sweeps' stopping threshold; GRID_ACTIONS: FrozenLake order
    BACKUP_MODELS,
    GRID_ACTIONS,
    THETA,
    BackupSession,
    BanditComparison,
    BanditSession,
    strategy_list,
)

__all__ = [
    "backup_models",
    "backup_new",
    "backup_reset",
    "backup_sweep",
    "backup_sweep_payload",
    "backup_view",
    "bandit_compare_new",
    "bandit_compare_run",
    "bandit_hand_new",
    "bandit_hand_pull",
    "bandit_hand_view",
    "bandit_strategies",
    "call",
    "grid_learn",
    "grid_learn_reset",
    "grid_new",
    "grid_plan",
    "grid_plan_reset",
    "grid_presets",
]

_SESSION: dict[str, dict[str, Any]] = {}


# ── the RPC entry point ──────────────────────────────────────────────────────
def call(fn: str, args_json: str = "{}") -> str:
    """Run ``fn(**json.loads(args_json))`` and return its result as JSON text.

    Only the public functions of this module can be called.

    >>> call("bandit_strategies", "{}")[:10]
    '[{"id": "e'
    >>> call("open", "{}")
    Traceback (most recent call last):
    ...
    ValueError: rlf.playground has no function 'open'
    """
    if fn not in __all__ or fn == "call":
        raise ValueError(f"rlf.playground has no function {fn!r}")
    args = json.loads(args_json) if args_json else {}
    if not isinstance(args, dict):
        raise ValueError("arguments must be a JSON object")
    return json.dumps(globals()[fn](**args), allow_nan=False)


# ── GridWorld ────────────────────────────────────────────────────────────────
def _spec_of(env: GridWorld, title: str, gamma: float) -> dict:
    return {
        "title": title,
        "layout": list(env.layout),
        "step_cost": env.step_cost,
        "goal_reward": env.goal_reward,
        "hole_reward": env.hole_reward,
        "penalty_reward": env.penalty_reward,
        "slip": env.slip,
        "gamma": gamma,
        "max_episode_steps": env.max_episode_steps or 200,
    }


def grid_presets() -> list[dict]:
    """The preset grids of the course (``rlf.envs`` presets), as editable specs.

    >>> [p["id"] for p in grid_presets()]
    ['five_by_five', 'frozen_lake', 'cliff', 'corridor', 'b2_path']
    """
    frozen = GridWorld(["S...", ".H.H", "...H", "H..G"], hole_reward=0.0, slip=2 / 3)
    cliff = GridWorld(["......", "......", "SHHHHG"], step_cost=-1.0, goal_reward=0.0,
                      hole_reward=-100.0)
    return [
        {"id": "five_by_five", "spec": _spec_of(five_by_five(), "5x5 robot grid (chapter)", 0.9)},
        {"id": "frozen_lake", "spec": _spec_of(frozen, "FrozenLake 4x4 (slippery)", 0.9)},
        {"id": "cliff", "spec": _spec_of(cliff, "Cliff (holes cost -100)", 0.9)},
        {"id": "corridor", "spec": _spec_of(corridor(4), "Corridor, k = 4", 0.9)},
        {"id": "b2_path", "spec": _spec_of(b2_path(), "Path A-B-C-goal (exercise B2)", 0.9)},
    ]


def _make_grid(spec: dict) -> GridWorld:
    return GridWorld(
        [str(r) for r in spec["layout"]],
        actions=GRID_ACTIONS,
        step_cost=float(spec.get("step_cost", 0.0)),
        goal_reward=float(spec.get("goal_reward", 1.0)),
        hole_reward=float(spec.get("hole_reward", -1.0)),
        penalty_reward=float(spec.get("penalty_reward", -1.0)),
        slip=float(spec.get("slip", 0.0)),
        max_episode_steps=int(spec.get("max_episode_steps", 200)),
    )


def _grid() -> dict:
    if "grid" not in _SESSION:
        raise ValueError("no grid yet: call grid_new(spec) first")
    return _SESSION["grid"]


def _labels(env: GridWorld) -> list[str]:
    return ["" if ch == "." else ch for ch in "".join(env.layout)]


def grid_new(spec: dict) -> dict:
    """Start a GridWorld session from ``spec`` (layout, rewards, slip, gamma); values reset.

    >>> grid_new({"layout": ["S.G"], "gamma": 0.5, "step_cost": -1})["terminal"]
    [False, False, True]
    """
    env = _make_grid(spec)
    gamma = float(spec.get("gamma", 0.9))
    if not 0.0 <= gamma <= 1.0:
        raise ValueError("gamma must be in [0, 1]")
    model = tabular_model(env)
    _SESSION["grid"] = {"env": env, "model": model, "gamma": gamma, "spec": dict(spec)}
    grid_plan_reset()
    grid_learn_reset()
    return {
        "shape": [env.nrow, env.ncol],
        "n_states": model.n_states,
        "terminal": [bool(t) for t in model.terminal],
        "labels": _labels(env),
        "gamma": gamma,
        "plan": _plan_view(),
        "learn": _learn_view(full_curve=True),
    }


def grid_plan_reset() -> dict:
    """Set V back to zeros (the next sweep starts from V_0 = 0)."""
    g = _grid()
    n = g["model"].n_states
    g.update(method=None, v=np.zeros(n), v_prev=np.zeros(n), sweeps=0, converged=False,
             delta=None)
    return _plan_view()


def _plan_view() -> dict:
    g = _grid()
    env, model, v = g["env"], g["model"], g["v"]
    shape = (env.nrow, env.ncol)
    if g["method"] == "policy_evaluation":
        # V of the uniform random policy: one "action" whose value is V(s).
        payload = q_table_payload(v[:, None], shape=shape, terminal=model.terminal,
                                  action_names=["V\u03c0"], cell_labels=_labels(env),
                                  title=f"V\u03c0 of the uniform random policy, sweep {g['sweeps']}")
    else:
        # Q_k(s, a) = one-step lookahead on V_{k-1}, so max_a Q_k(s, a) = V_k (value iteration).
        q = q_from_v(model, g["v_prev"], g["gamma"])
        payload = q_table_payload(q, shape=shape, terminal=model.terminal,
                                  cell_labels=_labels(env),
                                  title=f"Value iteration, sweep {g['sweeps']}: V = max Q")
    return {
        "method": g["method"],
        "sweeps": g["sweeps"],
        "converged": g["converged"],
        "delta": g["delta"],
        "v": [float(x) for x in v],
        "payload": payload,
    }


def grid_plan(method: str = "value_iteration", sweeps: int = 1) -> dict:
    """Run ``sweeps`` more sweeps of ``value_iteration`` or ``policy_evaluation`` (uniform pi).

    Switching method starts again from V = 0. Stops early once a sweep changes no value by
    more than ``THETA`` (then ``converged`` is True).

    >>> _ = grid_new({"layout": ["S.G"], "gamma": 0.5, "step_cost": -1, "goal_reward": 10})
    >>> out = grid_plan("value_iteration", 1); out["sweeps"], out["v"]
    (1, [-1.0, 10.0, 0.0])
    >>> grid_plan("value_iteration", 10)["v"]
    [4.0, 10.0, 0.0]
    >>> pe = grid_plan("policy_evaluation", 1000); pe["converged"], pe["sweeps"] > 10
    (True, True)
    """
    if method not in ("value_iteration", "policy_evaluation"):
        raise ValueError("method must be 'value_iteration' or 'policy_evaluation'")
    g = _grid()
    if g["method"] != method:
        grid_plan_reset()
        g["method"] = method
    model, gamma = g["model"], g["gamma"]
    n = max(1, int(sweeps))
    if method == "value_iteration":
        res = value_iteration(model, gamma, theta=THETA, max_sweeps=n, v0=g["v"], trace=True)
    else:
        pi = np.full((model.n_states, model.n_actions), 1.0 / model.n_actions)
        res = policy_evaluation(model, pi, gamma, theta=THETA, max_sweeps=n, v0=g["v"],
                                trace=True)
    g.update(v_prev=res.trace[-2], v=res.v, sweeps=g["sweeps"] + res.sweeps,
             converged=bool(res.converged), delta=float(res.deltas[-1]))
    return _plan_view()


def grid_learn_reset() -> dict:
    """Forget the learned Q table (Q = 0) and the learning curve."""
    g = _grid()
    m = g["model"]
    g.update(q=np.zeros((m.n_states, m.n_actions)), episodes=0, steps=0,
             recorder=LearningCurveRecorder(window=20, title="Q-learning: episode returns"))
    return _learn_view(full_curve=True)


def _learn_view(full_curve: bool = False, last: dict | None = None) -> dict:
    g = _grid()
    env, model = g["env"], g["model"]
    rec = g["recorder"]
    if full_curve or not rec.streams:
        curve = rec.payload() if rec.streams else None
    else:
        curve = rec.delta()
    return {
        "episodes": g["episodes"],
        "steps": g["steps"],
        "payload": q_table_payload(g["q"], shape=(env.nrow, env.ncol), terminal=model.terminal,
                                   cell_labels=_labels(env),
                                   title=f"Q-learning, {g['episodes']} episodes"),
        "curve": curve,
        "last": last,
    }


def grid_learn(episodes: int = 1, alpha: float = 0.1, epsilon: float = 0.1, seed: int = 0) -> dict:
    """Run ``episodes`` more episodes of :func:`rlf.tabular.q_learning`, continuing from Q.

    Chunk ``i`` (counted in episodes so far) uses seed ``seed * 1_000_003 + episodes_so_far``,
    so a run is reproducible however it is cut into chunks of the same sizes.

    >>> _ = grid_new({"layout": ["S.G"], "gamma": 0.9, "goal_reward": 1})
    >>> out = grid_learn(episodes=50, alpha=0.5, epsilon=0.2)
    >>> out["episodes"], [round(x, 2) for x in out["payload"]["value"]]
    (50, [0.9, 1.0, 0.0])
    """
    g = _grid()
    n = max(1, int(episodes))
    res = q_learning(g["env"], n, alpha=float(alpha), gamma=g["gamma"], epsilon=float(epsilon),
                     q0=g["q"], seed=int(seed) * 1_000_003 + g["episodes"])
    first = not g["recorder"].streams
    for ret, length in zip(res.returns, res.lengths):
        g["recorder"].append(**{"return": float(ret), "length": int(length)})
    g.update(q=res.q, episodes=g["episodes"] + res.episodes, steps=g["steps"] + res.steps)
    last = {"return": float(res.returns[-1]), "length": int(res.lengths[-1])}
    return _learn_view(full_curve=first, last=last)


# ── Bandits ──────────────────────────────────────────────────────────────────
def bandit_strategies() -> list[dict]:
    """The strategies the bandit page offers, with their parameter and its default.

    >>> [s["id"] for s in bandit_strategies()]
    ['eps', 'ucb', 'boltzmann', 'thompson']
    """
    return strategy_list()


def bandit_compare_new(kind: str = "gaussian", k: int = 10, n_runs: int = 200,
                       n_steps: int = 1000, seed: int = 0) -> dict:
    """Start a comparison (:class:`rlf.viz.sessions.BanditComparison`): every strategy then
    plays the same ``n_runs`` problems.

    >>> bandit_compare_new(k=5, n_runs=10, n_steps=50)["n_steps"]
    50
    """
    _SESSION["compare"] = BanditComparison(kind, int(k), int(n_runs), int(n_steps), int(seed))
    return _SESSION["compare"].info()


def bandit_compare_run(strategy: str, param: float | None = None) -> dict:
    """Run one strategy on the comparison's testbed (:func:`rlf.bandits.run_testbed`).

    Every strategy gets the same problems (testbed seed) and its own agent seed, as in
    :func:`rlf.bandits.compare_agents`. Returns a ``rlf.viz.learning-curve/1`` payload of all
    strategies run so far (regret and % optimal panels) and a per-strategy summary.

    >>> _ = bandit_compare_new(k=3, n_runs=20, n_steps=100)
    >>> out = bandit_compare_run("ucb", 2.0)
    >>> [s["name"] for s in out["payload"]["streams"]], out["summary"][0]["name"]
    (['regret-ucb', 'optimal-ucb'], 'UCB1(c=2)')
    """
    c = _SESSION.get("compare")
    if c is None:
        raise ValueError("call bandit_compare_new first")
    return c.run(strategy, param)


def bandit_hand_new(strategy: str = "ucb", kind: str = "bernoulli", k: int = 4, seed: int = 0,
                    param: float | None = None, reveal: bool = False) -> dict:
    """Start a by-hand session (:class:`rlf.viz.sessions.BanditSession`): one bandit problem,
    one agent whose statistics you watch.

    >>> out = bandit_hand_new("thompson", "bernoulli", k=3, seed=1)
    >>> out["payload"]["counts"], out["payload"]["posterior"]["alpha"]
    ([0, 0, 0], [1.0, 1.0, 1.0])
    """
    _SESSION["hand"] = BanditSession(strategy, kind, k=int(k), seed=int(seed), param=param,
                                     reveal=bool(reveal))
    return _SESSION["hand"].view()


def _hand() -> BanditSession:
    if "hand" not in _SESSION:
        raise ValueError("call bandit_hand_new first")
    return _SESSION["hand"]


def bandit_hand_view(reveal: bool | None = None) -> dict:
    """The by-hand session as it is (optionally revealing or hiding the true means).

    >>> _ = bandit_hand_new("ucb", "gaussian", k=2, seed=0)
    >>> bandit_hand_view(reveal=True)["true_means"] is not None
    True
    """
    h = _hand()
    if reveal is not None:
        h.reveal(reveal)
    return h.view()


def bandit_hand_pull(arm: int | None = None, reveal: bool | None = None) -> dict:
    """Pull ``arm`` (or, with ``arm=None``, the arm the agent selects) and update the agent.

    >>> _ = bandit_hand_new("eps", "bernoulli", k=2, seed=0)
    >>> out = bandit_hand_pull(1); out["payload"]["counts"], out["arm"]
    ([0, 1], 1)
    """
    h = _hand()
    if reveal is not None:
        h.reveal(reveal)
    return h.pull(arm)


# ── Backup explorer ──────────────────────────────────────────────────────────
def backup_models() -> list[dict]:
    """The small MDPs the backup explorer offers.

    >>> [m["id"] for m in backup_models()]
    ['frozen_lake', 'two_by_two', 'five_by_five', 'three_state_chain']
    """
    return [{"id": k, "title": t, "gamma": g} for k, (t, _, g) in BACKUP_MODELS.items()]


def backup_new(model: str = "frozen_lake", gamma: float | None = None) -> dict:
    """Load an MDP (:class:`rlf.viz.sessions.BackupSession`), V = 0.

    >>> info = backup_new("frozen_lake")
    >>> info["shape"], info["labels"][:4], info["actions"]
    ([4, 4], ['S', 'F', 'F', 'F'], ['left', 'down', 'right', 'up'])
    """
    _SESSION["backup"] = BackupSession(model=model, gamma=gamma)
    return _SESSION["backup"].info()


def _backup() -> BackupSession:
    if "backup" not in _SESSION:
        raise ValueError("call backup_new first")
    return _SESSION["backup"]


def backup_reset() -> dict:
    """V back to zeros."""
    return _backup().reset()


def backup_view(state: int = 0, kind: str = "v", action: int = 0, mode: str = "expectation",
                policy: str = "uniform") -> dict:
    """The backup diagram of ``state`` (kind "v") or ``(state, action)`` (kind "q") on the
    current V (Q = one-step lookahead on V), with pi uniform or greedy w.r.t. that Q.

    >>> _ = backup_new("frozen_lake")
    >>> p = backup_view(14)["payload"]
    >>> p["variants"]["expectation"]["result"], p["variants"]["optimality"]["result"]
    (0.25, 0.333333)
    """
    return _backup().view(state, kind, action, mode, policy)


def backup_sweep(sweeps: int = 1) -> dict:
    """Apply ``sweeps`` synchronous value-iteration sweeps to V (:func:`value_iteration`).

    >>> _ = backup_new("three_state_chain")
    >>> backup_sweep(1)["v"], backup_sweep(1)["v"]
    ([5.0, 10.0, 0.0], [10.0, 10.0, 0.0])
    """
    return _backup().sweep(sweeps)


def backup_sweep_payload(in_place: bool = False) -> dict:
    """The next value-iteration sweep on the current V, state by state.

    >>> _ = backup_new("three_state_chain")
    >>> p = backup_sweep_payload(False)["payload"]
    >>> [s["new"] for s in p["steps"]], p["v_after"]
    ([5.0, 10.0], [5.0, 10.0, 0.0])
    """
    return _backup().sweep_payload(in_place)
