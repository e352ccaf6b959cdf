"""Payload builder for the Q-table heatmap (schema ``rlf.viz.q-table/1``).

>>> import numpy as np
>>> p = q_table_payload(np.array([[0.0, 1.0, 0.5, 0.0], [0.0, 0.0, 0.0, 0.0]]), shape=(1, 2),
...                     terminal=[1])
>>> p["schema"], p["value"], p["greedy"]
('rlf.viz.q-table/1', [1.0, 0.0], [[1], []])
"""

from __future__ import annotations

from typing import Iterable, Sequence

import numpy as np

from ._common import GRID_ACTIONS, SCHEMAS, num, nums

#: Values closer than this to the row maximum count as greedy ties.
TIE_ATOL = 1e-9


def _terminal_mask(terminal, n_states: int) -> np.ndarray:
    if terminal is None:
        return np.zeros(n_states, dtype=bool)
    arr = np.asarray(list(terminal) if isinstance(terminal, (set, frozenset)) else terminal)
    if arr.dtype == bool:
        if arr.shape != (n_states,):
            raise ValueError(f"terminal mask must have shape ({n_states},), got {arr.shape}")
        return arr.copy()
    mask = np.zeros(n_states, dtype=bool)
    idx = arr.astype(int).ravel()
    if idx.size and (idx.min() < 0 or idx.max() >= n_states):
        raise ValueError(f"terminal state index out of range 0..{n_states - 1}: {idx.tolist()}")
    mask[idx] = True
    return mask


def greedy_actions(q_row: np.ndarray, atol: float = TIE_ATOL) -> list[int]:
    """All actions whose value ties the maximum of ``q_row`` (within ``atol``).

    >>> greedy_actions(np.array([0.2, 0.5, 0.5, 0.1]))
    [1, 2]
    """
    q_row = np.asarray(q_row, dtype=float)
    return [int(a) for a in np.flatnonzero(q_row >= q_row.max() - atol)]


def q_table_payload(
    q,
    shape: tuple[int, int] | None = None,
    terminal: Iterable[int] | np.ndarray | None = None,
    action_names: Sequence[str] | None = None,
    arrows: Sequence[str] | None = None,
    reference_q=None,
    title: str = "Q-table",
    cell_labels: Sequence[str] | None = None,
    digits: int = 2,
) -> dict:
    """Build a ``rlf.viz.q-table/1`` payload.

    q: (S, A) action values; shape: (rows, cols) of the grid with rows*cols == S (default: one
    row); terminal: indices or a boolean mask of terminal states (no arrows drawn there);
    action_names / arrows: per action, default the 4 FrozenLake actions [left, down, right, up];
    reference_q: optional (S, A) array for the diff view; cell_labels: optional per-state text
    such as the FrozenLake map letters; digits: decimals the renderer shows (data stay full).
    """
    q = np.asarray(q, dtype=float)
    if q.ndim != 2:
        raise ValueError(f"q must be a 2-D (S, A) array, got shape {q.shape}")
    n_states, n_actions = q.shape
    rows, cols = shape if shape is not None else (1, n_states)
    if rows * cols != n_states:
        raise ValueError(f"shape {rows}x{cols} does not match {n_states} states")
    if action_names is None:
        if n_actions == len(GRID_ACTIONS):
            actions = [dict(a) for a in GRID_ACTIONS]
        else:
            actions = [{"name": f"a{a}", "arrow": None, "dr": 0, "dc": 0} for a in range(n_actions)]
    else:
        if len(action_names) != n_actions:
            raise ValueError(f"{len(action_names)} action names for {n_actions} actions")
        actions = [{"name": str(n), "arrow": None, "dr": 0, "dc": 0} for n in action_names]
        if n_actions == len(GRID_ACTIONS):
            for a, base in zip(actions, GRID_ACTIONS):
                a.update(arrow=base["arrow"], dr=base["dr"], dc=base["dc"])
    if arrows is not None:
        if len(arrows) != n_actions:
            raise ValueError(f"{len(arrows)} arrows for {n_actions} actions")
        for a, arrow in zip(actions, arrows):
            a["arrow"] = arrow
    term = _terminal_mask(terminal, n_states)
    if cell_labels is not None and len(cell_labels) != n_states:
        raise ValueError(f"{len(cell_labels)} cell labels for {n_states} states")

    value = q.max(axis=1)
    greedy = [[] if term[s] else greedy_actions(q[s]) for s in range(n_states)]
    payload = {
        "schema": SCHEMAS["q-table"],
        "title": str(title),
        "shape": [int(rows), int(cols)],
        "actions": actions,
        "q": nums(q),
        "value": nums(value),
        "greedy": greedy,
        "terminal": [bool(t) for t in term],
        "cell_labels": None if cell_labels is None else [str(c) for c in cell_labels],
        "digits": int(digits),
        "domain": [num(q.min()), num(q.max())],
        "reference": None,
    }
    if reference_q is not None:
        ref = np.asarray(reference_q, dtype=float)
        if ref.shape != q.shape:
            raise ValueError(f"reference_q shape {ref.shape} != q shape {q.shape}")
        ref_value = ref.max(axis=1)
        ref_greedy = [[] if term[s] else greedy_actions(ref[s]) for s in range(n_states)]
        diff = q - ref
        value_diff = value - ref_value
        agrees = [term[s] or bool(set(greedy[s]) & set(ref_greedy[s])) for s in range(n_states)]
        payload["reference"] = {
            "q": nums(ref),
            "value": nums(ref_value),
            "greedy": ref_greedy,
            "diff": nums(diff),
            "value_diff": nums(value_diff),
            "policy_agrees": [bool(a) for a in agrees],
            "max_abs_diff": num(np.abs(diff).max()),
            "n_policy_disagreements": int(sum(not a for a in agrees)),
        }
    return payload
