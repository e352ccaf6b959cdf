"""Payload builders for backup diagrams (``rlf.viz.backup/1``) and value-iteration sweeps
(``rlf.viz.value-iteration-sweep/1``).

The tabular model is the Gymnasium/FrozenLake one: ``P[s][a] -> [(p, s_next, r, terminated)]``
(a dict of dicts or a list of lists). Every number the diagram shows, including the
term-by-term arithmetic and the result, is computed here; the JS renderer only draws it.

>>> P = {0: {0: [(1.0, 1, 0.0, False)], 1: [(0.5, 0, 0.0, False), (0.5, 1, 1.0, True)]},
...      1: {0: [(1.0, 1, 0.0, True)], 1: [(1.0, 1, 0.0, True)]}}
>>> b = backup_payload(P, state=0, v=[0.5, 0.0], gamma=0.9, action_names=["stay", "go"])
>>> b["variants"]["expectation"]["result"], b["variants"]["optimality"]["result"]
(0.3625, 0.725)
>>> b["variants"]["optimality"]["lines"][-1]["text"]
'v(s0) = max(0, 0.725) = 0.725'
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from ._common import GRID_ACTIONS, SCHEMAS, fmt, num, nums

MODES = ("expectation", "optimality")

FORMULAS = {
    ("v", "expectation"): "v(s) = \u03a3_a \u03c0(a|s) \u03a3_s' p(s'|s,a) [r + \u03b3 v(s')]",
    ("v", "optimality"): "v(s) = max_a \u03a3_s' p(s'|s,a) [r + \u03b3 v(s')]",
    ("q", "expectation"): "q(s,a) = \u03a3_s' p(s'|s,a) [r + \u03b3 \u03a3_a' \u03c0(a'|s') q(s',a')]",
    ("q", "optimality"): "q(s,a) = \u03a3_s' p(s'|s,a) [r + \u03b3 max_a' q(s',a')]",
}


def _n_actions(P) -> int:
    first = P[0] if not isinstance(P, dict) else P[next(iter(P))]
    return len(first)


def _transitions(P, s: int, a: int) -> list[tuple[float, int, float, bool]]:
    try:
        rows = P[s][a]
    except (KeyError, IndexError) as exc:
        raise ValueError(f"model has no entry P[{s}][{a}]") from exc
    out = []
    for row in rows:
        if len(row) < 4:
            raise ValueError(f"P[{s}][{a}] rows must be (p, s_next, r, terminated), got {row!r}")
        p, s2, r, done = row[:4]
        out.append((float(p), int(s2), float(r), bool(done)))
    return out


def _names(n_actions: int, action_names: Sequence[str] | None) -> list[str]:
    if action_names is not None:
        if len(action_names) != n_actions:
            raise ValueError(f"{len(action_names)} action names for {n_actions} actions")
        return [str(a) for a in action_names]
    if n_actions == len(GRID_ACTIONS):
        return [a["name"] for a in GRID_ACTIONS]
    return [f"a{a}" for a in range(n_actions)]


def _policy(pi, n_states: int, n_actions: int) -> tuple[np.ndarray, str]:
    if pi is None:
        return np.full((n_states, n_actions), 1.0 / n_actions), "uniform"
    pi = np.asarray(pi, dtype=float)
    if pi.shape != (n_states, n_actions):
        raise ValueError(f"pi must have shape ({n_states}, {n_actions}), got {pi.shape}")
    return pi, "given"


def _line(lhs: str, op: str, terms: list[dict], value: float, node: str | None) -> dict:
    if op == "max":
        body = "max(" + ", ".join(t["expr"] for t in terms) + ")"
    else:
        body = " + ".join(t["expr"] for t in terms) if terms else "0"
    return {
        "lhs": lhs,
        "op": op,
        "terms": terms,
        "value": num(value),
        "node": node,
        "text": f"{lhs} = {body} = {fmt(value)}",
    }


def _transition_term(p: float, r: float, gamma: float, done: bool, nxt: float, edge: str) -> dict:
    boot = 0.0 if done else nxt
    value = p * (r + gamma * boot)
    return {
        "expr": f"{fmt(p)}\u00b7({fmt(r)} + {fmt(gamma)}\u00b7{fmt(boot)})",
        "value": num(value),
        "edge": edge,
        "terminal": done,
    }


def backup_payload(
    P,
    state: int,
    v=None,
    q=None,
    pi=None,
    gamma: float = 0.9,
    kind: str = "v",
    action: int | None = None,
    mode: str = "expectation",
    state_names: Sequence[str] | None = None,
    action_names: Sequence[str] | None = None,
    title: str | None = None,
) -> dict:
    """Build a ``rlf.viz.backup/1`` payload for one state (kind "v") or state-action (kind "q").

    v: (S,) state values (kind "v"); q: (S, A) action values (kind "q", with ``action``);
    pi: (S, A) policy for the expectation variant (None: uniform random); mode: the variant
    shown first. Both the expectation (sum) and the optimality (max) variant are always built.
    """
    if kind not in ("v", "q"):
        raise ValueError(f"kind must be 'v' or 'q', got {kind!r}")
    if mode not in MODES:
        raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
    if not 0.0 <= float(gamma) <= 1.0:
        raise ValueError(f"gamma must be in [0, 1], got {gamma}")
    gamma = float(gamma)
    n_states, n_actions = len(P), _n_actions(P)
    if not 0 <= int(state) < n_states:
        raise ValueError(f"state {state} out of range 0..{n_states - 1}")
    s = int(state)
    anames = _names(n_actions, action_names)
    snames = [f"s{i}" for i in range(n_states)] if state_names is None else list(state_names)
    if len(snames) != n_states:
        raise ValueError(f"{len(snames)} state names for {n_states} states")
    pi_arr, policy = _policy(pi, n_states, n_actions)

    nodes: list[dict] = []
    edges: list[dict] = []

    def add_node(nid, nkind, st, act, value, depth, terminal=False):
        label = snames[st] if nkind == "state" else anames[act]
        nodes.append({"id": nid, "kind": nkind, "state": st, "action": act, "label": label,
                      "value": None if value is None else num(value), "depth": depth,
                      "terminal": bool(terminal)})

    def add_edge(src, dst, ekind, act, pi_val=None, p=None, r=None, done=None):
        eid = f"e{len(edges)}"
        edges.append({"id": eid, "source": src, "target": dst, "kind": ekind, "action": act,
                      "pi": None if pi_val is None else num(pi_val),
                      "p": None if p is None else num(p),
                      "reward": None if r is None else num(r),
                      "terminated": done})
        return eid

    variants = {m: {"lines": [], "node_values": {}, "highlight_edges": []} for m in MODES}

    if kind == "v":
        if v is None:
            raise ValueError("kind 'v' needs v, an (S,) array of state values")
        v = np.asarray(v, dtype=float)
        if v.shape != (n_states,):
            raise ValueError(f"v must have shape ({n_states},), got {v.shape}")
        root = f"s{s}"
        add_node(root, "state", s, None, v[s], 0)
        q_vals, pol_edges, action_lines = [], [], []
        for a in range(n_actions):
            an = f"{root}/a{a}"
            terms = []
            total = 0.0
            trans = _transitions(P, s, a)
            for i, (p, s2, r, done) in enumerate(trans):
                tn = f"{an}/t{i}"
                add_node(tn, "state", s2, None, v[s2], 2, terminal=done)
                eid = add_edge(an, tn, "transition", a, p=p, r=r, done=done)
                t = _transition_term(p, r, gamma, done, v[s2], eid)
                terms.append(t)
                total += p * (r + gamma * (0.0 if done else v[s2]))
            add_node(an, "action", s, a, None, 1)
            pol_edges.append(add_edge(root, an, "policy", a, pi_val=pi_arr[s, a]))
            q_vals.append(total)
            action_lines.append(_line(f"q({snames[s]}, {anames[a]})", "sum", terms, total, an))
        # keep nodes ordered by depth then insertion for a stable layout
        nodes.sort(key=lambda n: n["depth"])
        q_arr = np.array(q_vals)
        exp_terms = [{"expr": f"{fmt(pi_arr[s, a])}\u00b7{fmt(q_vals[a])}",
                      "value": num(pi_arr[s, a] * q_vals[a]), "edge": pol_edges[a],
                      "terminal": False} for a in range(n_actions)]
        exp_res = float(pi_arr[s] @ q_arr)
        argmax = [int(a) for a in np.flatnonzero(q_arr >= q_arr.max() - 1e-9)]
        opt_terms = [{"expr": fmt(q_vals[a]), "value": num(q_vals[a]), "edge": pol_edges[a],
                      "terminal": False} for a in range(n_actions)]
        opt_res = float(q_arr.max())
        lhs = f"v({snames[s]})"
        for m, final, res in (("expectation", _line(lhs, "sum", exp_terms, exp_res, root), exp_res),
                              ("optimality", _line(lhs, "max", opt_terms, opt_res, root), opt_res)):
            variants[m]["lines"] = action_lines + [final]
            variants[m]["result"] = num(res)
            variants[m]["node_values"] = {f"{root}/a{a}": num(q_vals[a]) for a in range(n_actions)}
            variants[m]["node_values"][root] = num(res)
        variants["expectation"]["highlight_edges"] = [e for a, e in enumerate(pol_edges)
                                                      if pi_arr[s, a] > 0]
        variants["expectation"]["argmax"] = None
        variants["optimality"]["highlight_edges"] = [pol_edges[a] for a in argmax]
        variants["optimality"]["argmax"] = argmax
        old = v[s]
    else:
        if q is None or action is None:
            raise ValueError("kind 'q' needs q, an (S, A) array, and the root action")
        q = np.asarray(q, dtype=float)
        if q.shape != (n_states, n_actions):
            raise ValueError(f"q must have shape ({n_states}, {n_actions}), got {q.shape}")
        a = int(action)
        if not 0 <= a < n_actions:
            raise ValueError(f"action {action} out of range 0..{n_actions - 1}")
        root = f"s{s}/a{a}"
        add_node(root, "action", s, a, q[s, a], 0)
        per_mode_terms = {m: [] for m in MODES}
        per_mode_total = {m: 0.0 for m in MODES}
        next_lines = {m: [] for m in MODES}
        for i, (p, s2, r, done) in enumerate(_transitions(P, s, a)):
            tn = f"{root}/t{i}"
            eid = add_edge(root, tn, "transition", a, p=p, r=r, done=done)
            nxt = {"expectation": 0.0, "optimality": 0.0}
            if done:
                add_node(tn, "state", s2, None, None, 1, terminal=True)
            else:
                child_edges = []
                for b in range(n_actions):
                    bn = f"{tn}/a{b}"
                    add_node(bn, "action", s2, b, q[s2, b], 2)
                    child_edges.append(add_edge(tn, bn, "policy", b, pi_val=pi_arr[s2, b]))
                row = q[s2]
                nxt["expectation"] = float(pi_arr[s2] @ row)
                nxt["optimality"] = float(row.max())
                add_node(tn, "state", s2, None, None, 1)
                e_terms = [{"expr": f"{fmt(pi_arr[s2, b])}\u00b7{fmt(row[b])}",
                            "value": num(pi_arr[s2, b] * row[b]), "edge": child_edges[b],
                            "terminal": False} for b in range(n_actions)]
                o_terms = [{"expr": fmt(row[b]), "value": num(row[b]), "edge": child_edges[b],
                            "terminal": False} for b in range(n_actions)]
                next_lines["expectation"].append(
                    _line(f"v\u03c0({snames[s2]})", "sum", e_terms, nxt["expectation"], tn))
                next_lines["optimality"].append(
                    _line(f"max_a' q({snames[s2]}, a')", "max", o_terms, nxt["optimality"], tn))
                best = [child_edges[b] for b in np.flatnonzero(row >= row.max() - 1e-9)]
                variants["optimality"]["highlight_edges"].extend(best)
                variants["expectation"]["highlight_edges"].extend(
                    e for b, e in enumerate(child_edges) if pi_arr[s2, b] > 0)
            for m in MODES:
                per_mode_terms[m].append(_transition_term(p, r, gamma, done, nxt[m], eid))
                per_mode_total[m] += p * (r + gamma * nxt[m])
                if not done:
                    variants[m]["node_values"][tn] = num(nxt[m])
        nodes.sort(key=lambda n: n["depth"])
        lhs = f"q({snames[s]}, {anames[a]})"
        for m in MODES:
            variants[m]["lines"] = next_lines[m] + [
                _line(lhs, "sum", per_mode_terms[m], per_mode_total[m], root)]
            variants[m]["result"] = num(per_mode_total[m])
            variants[m]["node_values"][root] = num(per_mode_total[m])
            variants[m]["argmax"] = None
        old = q[s, a]

    for m in MODES:
        variants[m]["formula"] = FORMULAS[(kind, m)]
    return {
        "schema": SCHEMAS["backup"],
        "title": title or (f"Backup of {'v' if kind == 'v' else 'q'} at {snames[s]}"),
        "kind": kind,
        "mode": mode,
        "gamma": num(gamma),
        "state": s,
        "action": None if kind == "v" else int(action),
        "policy": policy,
        "old_value": num(old),
        "root": nodes[0]["id"],
        "nodes": nodes,
        "edges": edges,
        "variants": variants,
    }


def value_iteration_sweep_payload(
    P,
    v,
    gamma: float = 0.9,
    terminal=None,
    order: Sequence[int] | None = None,
    in_place: bool = True,
    shape: tuple[int, int] | None = None,
    state_names: Sequence[str] | None = None,
    action_names: Sequence[str] | None = None,
    title: str = "Value-iteration sweep",
) -> dict:
    """Build a ``rlf.viz.value-iteration-sweep/1`` payload: one optimality backup per state.

    in_place=True updates v as it goes (Gauss-Seidel, as in Sutton & Barto's pseudo-code);
    False backs every state up from the values before the sweep (synchronous / Jacobi).
    Terminal states are skipped (their value stays as given, normally 0).
    """
    v_before = np.asarray(v, dtype=float).copy()
    n_states = len(P)
    if v_before.shape != (n_states,):
        raise ValueError(f"v must have shape ({n_states},), got {v_before.shape}")
    if shape is not None and shape[0] * shape[1] != n_states:
        raise ValueError(f"shape {shape} does not match {n_states} states")
    term = np.zeros(n_states, dtype=bool)
    if terminal is not None:
        t = np.asarray(list(terminal) if isinstance(terminal, (set, frozenset)) else terminal)
        if t.dtype == bool:
            term = t.copy()
        else:
            term[t.astype(int)] = True
    order = list(range(n_states)) if order is None else [int(s) for s in order]
    cur = v_before.copy()
    nxt = v_before.copy()
    steps = []
    for s in order:
        if term[s]:
            continue
        src = cur if in_place else v_before
        b = backup_payload(P, s, v=src, gamma=gamma, kind="v", mode="optimality",
                           state_names=state_names, action_names=action_names,
                           title=f"Backup {len(steps) + 1}: state {s}")
        new = b["variants"]["optimality"]["result"]
        old = float(src[s])
        if in_place:
            cur[s] = new
        else:
            nxt[s] = new
        steps.append({"state": s, "old": num(old), "new": num(new),
                      "change": num(abs(new - old)),
                      "values_after": nums(cur if in_place else nxt), "backup": b})
    v_after = cur if in_place else nxt
    return {
        "schema": SCHEMAS["value-iteration-sweep"],
        "title": str(title),
        "gamma": num(gamma),
        "in_place": bool(in_place),
        "shape": None if shape is None else [int(shape[0]), int(shape[1])],
        "order": order,
        "terminal": [bool(t) for t in term],
        "v_before": nums(v_before),
        "v_after": nums(v_after),
        "delta": num(max((st["change"] for st in steps), default=0.0)),
        "steps": steps,
    }
