"""Tabular MDP models: from a Gymnasium ``env.P`` dict to dense numpy arrays.

Gymnasium's toy-text environments (FrozenLake, CliffWalking, Taxi) and our own
:class:`~rlf.envs.GridWorld` expose their dynamics as a dict of lists::

    P[s][a] -> [(p, s_next, r, terminated), ...]

That is the "four-argument" model p(s', r | s, a) of Sutton & Barto (2nd ed.,
section 3.2), with the extra ``terminated`` flag telling whether the episode ends
on that transition.  Dynamic programming wants the same information as dense
arrays so that a whole Bellman sweep is a couple of matrix products; this module
builds them once.

Conventions used everywhere in :mod:`rlf.tabular`:

* ``P[s, a, s2]``     probability of moving to ``s2``;
* ``R[s, a, s2]``     expected reward *given* that move (0 where ``P`` is 0);
* ``r[s, a]``         expected immediate reward, ``sum_s2 P * R``;
* ``done[s, a, s2]``  probability that the move terminates the episode, given it happens;
* ``P_cont``          ``P * (1 - done)``: the mass that bootstraps from ``v(s2)``.

So one Bellman backup is ``q = r + gamma * P_cont @ v`` -- terminating moves
contribute their reward but no future value.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["TabularModel", "model_from_transitions", "tabular_model"]

Transitions = Mapping[int, Mapping[int, Sequence[tuple[float, int, float, bool]]]]


@dataclass(frozen=True, eq=False)
class TabularModel:
    """A finite MDP as dense arrays (read-only by convention).

    Attributes:
        n_states: number of states S.
        n_actions: number of actions A.
        P: (S, A, S) transition probabilities p(s2 | s, a).
        R: (S, A, S) expected reward of the move s -a-> s2.
        r: (S, A) expected immediate reward of taking a in s.
        done: (S, A, S) probability that the move s -a-> s2 terminates the episode.
        P_cont: (S, A, S) ``P * (1 - done)``, the part of ``P`` that bootstraps.
        terminal: (S,) True for states that can only be *entered* by terminating
            moves (holes, goals, ...). Their values are 0 by definition.
        initial: (S,) start-state distribution (uniform if the env does not say).
        success: (S, A, S) probability that the move terminates *with a positive
            reward* -- what :func:`rlf.tabular.success_probability` counts.
        transitions: the original ``P[s][a]`` lists, as nested tuples.
    """

    n_states: int
    n_actions: int
    P: np.ndarray
    R: np.ndarray
    r: np.ndarray
    done: np.ndarray
    P_cont: np.ndarray
    terminal: np.ndarray
    initial: np.ndarray
    success: np.ndarray
    transitions: tuple[tuple[tuple[tuple[float, int, float, bool], ...], ...], ...]

    def __repr__(self) -> str:  # keep notebooks readable: no giant arrays
        return (
            f"TabularModel(n_states={self.n_states}, n_actions={self.n_actions}, "
            f"terminal={np.flatnonzero(self.terminal).tolist()})"
        )


def model_from_transitions(
    transitions: Transitions,
    n_states: int | None = None,
    n_actions: int | None = None,
    initial: Sequence[float] | np.ndarray | None = None,
) -> TabularModel:
    """Build a :class:`TabularModel` from a ``P[s][a] -> [(p, s2, r, terminated)]`` dict.

    Several list entries may lead to the same ``s2`` (e.g. FrozenLake slipping into
    a wall and staying put): their probabilities add up and ``R``/``done`` become
    probability-weighted averages.

    Args:
        transitions: the model dict (or list of lists) in Gymnasium toy-text format.
        n_states: number of states; defaults to ``len(transitions)``.
        n_actions: number of actions; defaults to ``len(transitions[0])``.
        initial: start-state distribution; uniform over non-terminal states if None.

    Returns:
        The dense model.

    Example:
        >>> P = {0: {0: [(1.0, 1, 1.0, True)]}, 1: {0: [(1.0, 1, 0.0, True)]}}
        >>> m = model_from_transitions(P)
        >>> m.r.tolist(), m.terminal.tolist(), m.initial.tolist()
        ([[1.0], [0.0]], [False, True], [1.0, 0.0])
    """
    S = len(transitions) if n_states is None else int(n_states)
    A = len(transitions[0]) if n_actions is None else int(n_actions)
    P = np.zeros((S, A, S))
    RP = np.zeros((S, A, S))  # sum of p * reward, divided by P at the end
    DP = np.zeros((S, A, S))  # sum of p * terminated
    SP = np.zeros((S, A, S))  # sum of p * (terminated and reward > 0)
    entered_by_done = np.zeros(S, dtype=bool)
    entered_by_cont = np.zeros(S, dtype=bool)
    frozen: list[tuple[tuple[tuple[float, int, float, bool], ...], ...]] = []
    for s in range(S):
        row = []
        for a in range(A):
            outcomes = []
            for p, s2, rew, term in transitions[s][a]:
                p, s2, term = float(p), int(s2), bool(term)
                outcomes.append((p, s2, rew, term))
                P[s, a, s2] += p
                RP[s, a, s2] += p * float(rew)
                if term:
                    DP[s, a, s2] += p
                    if float(rew) > 0:
                        SP[s, a, s2] += p
                if p > 0 and s2 != s:
                    if term:
                        entered_by_done[s2] = True
                    else:
                        entered_by_cont[s2] = True
            row.append(tuple(outcomes))
        frozen.append(tuple(row))

    with np.errstate(invalid="ignore", divide="ignore"):
        R = np.where(P > 0, RP / np.where(P > 0, P, 1.0), 0.0)
        done = np.where(P > 0, DP / np.where(P > 0, P, 1.0), 0.0)
        success = np.where(P > 0, SP / np.where(P > 0, P, 1.0), 0.0) * P
    r = RP.sum(axis=2)
    P_cont = P * (1.0 - done)
    # Absorbing states whose every action terminates (FrozenLake holes, walls) count too.
    idx = np.arange(S)
    absorbing_done = np.all(np.isclose(DP[idx, :, idx], 1.0), axis=1) & ~entered_by_cont
    terminal = (entered_by_done & ~entered_by_cont) | absorbing_done

    if initial is None:
        init = (~terminal).astype(float)
        init = init / init.sum() if init.sum() > 0 else np.full(S, 1.0 / S)
    else:
        init = np.asarray(initial, dtype=float)
        init = init / init.sum()
    for arr in (P, R, r, done, P_cont, terminal, init, success):
        arr.setflags(write=False)
    return TabularModel(
        n_states=S,
        n_actions=A,
        P=P,
        R=R,
        r=r,
        done=done,
        P_cont=P_cont,
        terminal=terminal,
        initial=init,
        success=success,
        transitions=tuple(frozen),
    )


def tabular_model(env: Any) -> TabularModel:
    """The dense model of a Gymnasium discrete environment that exposes ``P``.

    Works for ``gymnasium.make("FrozenLake-v1")``, ``"CliffWalking-v1"``, ``"Taxi-v3"``
    and every :class:`~rlf.envs.GridWorld`: it reads ``env.unwrapped.P`` (wrappers
    such as ``TimeLimit`` are looked through) and ``initial_state_distrib`` if present.

    Args:
        env: the environment (wrapped or not).

    Returns:
        The dense :class:`TabularModel`.

    Raises:
        TypeError: if the environment has no ``P`` model.

    Example:
        >>> import gymnasium as gym
        >>> m = tabular_model(gym.make("FrozenLake-v1"))
        >>> m.P.shape, float(m.P[0, 0].sum()), np.flatnonzero(m.terminal).tolist()
        ((16, 4, 16), 1.0, [5, 7, 11, 12, 15])
    """
    base = getattr(env, "unwrapped", env)
    P = getattr(base, "P", None)
    if P is None:
        raise TypeError(f"{type(base).__name__} exposes no tabular model `P`")
    n_states = int(base.observation_space.n)
    n_actions = int(base.action_space.n)
    initial = getattr(base, "initial_state_distrib", None)
    return model_from_transitions(P, n_states, n_actions, initial)
