"""Deterministic example payloads: the shared fixtures in ``tests/fixtures/viz/*.json``.

Both the Python tests (builders regenerate each file byte for byte) and the JS tests (spec
builders consume each file) use them, and the gallery page renders them. Regenerate with::

    .venv/bin/python -m rlf.viz.examples tests/fixtures/viz

The small FrozenLake model below is example data only (same dynamics as Gymnasium's
``FrozenLake-v1`` 4x4, slippery); lessons use ``rlf.envs`` instead.

>>> sorted(EXAMPLES)[:2]
['backup-q-frozenlake', 'backup-v-frozenlake']
>>> frozenlake_model()[14][2]  # right from s14: slips down (stays), right (goal) or up
[(0.3333333333333333, 14, 0.0, False), (0.3333333333333333, 15, 1.0, True), (0.3333333333333333, 10, 0.0, False)]
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

from ._common import to_json
from .backup import backup_payload, value_iteration_sweep_payload
from .bandit import bandit_payload
from .learning_curve import learning_curve_delta, learning_curve_payload
from .q_table import q_table_payload

FROZENLAKE_4X4 = ("SFFF", "FHFH", "FFFH", "HFFG")
MOVES = ((0, -1), (1, 0), (0, 1), (-1, 0))  # left, down, right, up


def frozenlake_model(desc=FROZENLAKE_4X4, slippery: bool = True) -> dict:
    """P[s][a] -> [(p, s_next, r, terminated)] for a FrozenLake map (Gymnasium's dynamics)."""
    rows, cols = len(desc), len(desc[0])
    letters = "".join(desc)
    P: dict = {}
    for s in range(rows * cols):
        P[s] = {}
        r, c = divmod(s, cols)
        for a in range(4):
            if letters[s] in "GH":
                P[s][a] = [(1.0, s, 0.0, True)]
                continue
            dirs = [(a - 1) % 4, a, (a + 1) % 4] if slippery else [a]
            rows_out = []
            for d in dirs:
                nr = min(max(r + MOVES[d][0], 0), rows - 1)
                nc = min(max(c + MOVES[d][1], 0), cols - 1)
                s2 = nr * cols + nc
                rows_out.append((1.0 / len(dirs), s2, float(letters[s2] == "G"),
                                 letters[s2] in "GH"))
            P[s][a] = rows_out
    return P


def _terminal(desc=FROZENLAKE_4X4) -> list[int]:
    return [i for i, ch in enumerate("".join(desc)) if ch in "GH"]


def _q_from_v(P, v, gamma):
    q = np.zeros((len(P), 4))
    for s in P:
        for a in P[s]:
            q[s, a] = sum(p * (r + gamma * (0.0 if d else v[s2])) for p, s2, r, d in P[s][a])
    return q


def _v_after(P, sweeps: int, gamma: float = 0.9) -> np.ndarray:
    v = np.zeros(len(P))
    for _ in range(sweeps):
        v = _q_from_v(P, v, gamma).max(axis=1)
    return v


def q_table_frozenlake() -> dict:
    P = frozenlake_model()
    q = _q_from_v(P, _v_after(P, 200), 0.9)
    return q_table_payload(q, shape=(4, 4), terminal=_terminal(),
                           cell_labels=list("".join(FROZENLAKE_4X4)),
                           title="Q* on FrozenLake 4x4 (gamma 0.9)")


def q_table_diff() -> dict:
    P = frozenlake_model()
    q_ref = _q_from_v(P, _v_after(P, 200), 0.9)
    q = _q_from_v(P, _v_after(P, 3), 0.9)
    return q_table_payload(q, shape=(4, 4), terminal=_terminal(),
                           cell_labels=list("".join(FROZENLAKE_4X4)), reference_q=q_ref,
                           title="Q after 3 sweeps vs Q*")


def backup_v_frozenlake() -> dict:
    P = frozenlake_model()
    return backup_payload(P, state=14, v=_v_after(P, 3), gamma=0.9, kind="v",
                          mode="expectation", title="v backup at s14 (uniform policy)")


def backup_q_frozenlake() -> dict:
    P = frozenlake_model()
    q = _q_from_v(P, _v_after(P, 3), 0.9)
    pi = np.full((16, 4), 0.1)
    pi[np.arange(16), q.argmax(axis=1)] = 0.7  # an epsilon-greedy policy, epsilon = 0.4
    return backup_payload(P, state=10, q=q, pi=pi, gamma=0.9, kind="q", action=1,
                          mode="optimality", title="q backup at (s10, down)")


def backup_v_tiny() -> dict:
    P = {0: {0: [(1.0, 1, 0.0, False)], 1: [(0.5, 0, 0.0, False), (0.5, 1, 1.0, True)]},
         1: {0: [(1.0, 1, 0.0, True)], 1: [(1.0, 1, 0.0, True)]}}
    return backup_payload(P, state=0, v=[0.5, 0.0], gamma=0.9, pi=[[0.5, 0.5], [0.5, 0.5]],
                          action_names=["stay", "go"], state_names=["A", "B"],
                          title="Two-state example")


def sweep_frozenlake() -> dict:
    P = frozenlake_model(slippery=False)  # deterministic moves keep the fixture small
    return value_iteration_sweep_payload(P, _v_after(P, 4), gamma=0.9, terminal=_terminal(),
                                         shape=(4, 4), in_place=True,
                                         title="Value iteration, sweep 5 (in place, not slippery)")


def bandit_ucb() -> dict:
    t = np.arange(1, 1001)
    true_means = [0.2, -0.8, 1.5, 0.4, 1.1]
    counts = [61, 12, 712, 71, 144]
    estimates = [0.183, -0.902, 1.487, 0.455, 1.062]
    n = sum(counts)
    bonus = [2.0 * math.sqrt(math.log(n) / c) for c in counts]
    regret = 9.0 * np.log1p(t / 8.0)
    pct = 100.0 * 0.75 * (1.0 - np.exp(-t / 120.0))
    return bandit_payload(counts, estimates, ucb_bonus=bonus, true_means=true_means,
                          regret=regret, pct_optimal=pct, ucb_c=2.0, max_points=200,
                          title="UCB (c = 2) on a 5-armed Gaussian testbed")


def bandit_thompson() -> dict:
    alpha = [3.0, 9.0, 2.0]
    beta = [5.0, 4.0, 2.0]
    counts = [int(a + b - 2) for a, b in zip(alpha, beta)]
    estimates = [(a - 1) / c for a, c in zip(alpha, counts)]
    return bandit_payload(counts, estimates, posterior={"alpha": alpha, "beta": beta},
                          true_means=[0.35, 0.65, 0.5], interactive=True, last_arm=1,
                          arm_names=["red door", "blue door", "green door"], n_grid=51,
                          title="Thompson sampling, Bernoulli arms (pull by hand)")


def _training_streams(n: int) -> dict:
    ep = np.arange(n)
    ret = -200.0 + 180.0 * (1 - np.exp(-ep / 60.0)) + 25.0 * np.sin(ep * 1.7) * np.cos(ep * 0.3)
    eps = np.maximum(0.05, 0.995 ** ep)
    loss = 2.0 * np.exp(-ep / 80.0) + 0.1 + 0.05 * np.abs(np.sin(ep * 0.9))
    return {"return": ret, "epsilon": eps, "loss": loss}


def learning_curve() -> dict:
    return learning_curve_payload(_training_streams(200), window=20,
                                  title="DQN on CartPole-like returns (synthetic)")


def learning_curve_delta_example() -> dict:
    return learning_curve_delta(_training_streams(210), start=200, window=20)


EXAMPLES = {
    "q-table-frozenlake": q_table_frozenlake,
    "q-table-diff": q_table_diff,
    "backup-v-frozenlake": backup_v_frozenlake,
    "backup-q-frozenlake": backup_q_frozenlake,
    "backup-v-tiny": backup_v_tiny,
    "value-iteration-sweep-frozenlake": sweep_frozenlake,
    "bandit-ucb": bandit_ucb,
    "bandit-thompson": bandit_thompson,
    "learning-curve": learning_curve,
    "learning-curve-delta": learning_curve_delta_example,
}


def write_fixtures(directory: str | Path) -> list[Path]:
    """Write every example as ``<name>.json`` into ``directory``; return the paths."""
    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, build in EXAMPLES.items():
        path = out / f"{name}.json"
        path.write_text(to_json(build()), encoding="utf-8")
        paths.append(path)
    return paths


if __name__ == "__main__":  # pragma: no cover
    for p in write_fixtures(sys.argv[1] if len(sys.argv) > 1 else "tests/fixtures/viz"):
        print(p)
