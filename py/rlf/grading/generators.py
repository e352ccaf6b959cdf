"""Parameter generators and reference solvers for randomised exercises.

A *generator* takes a ``numpy.random.Generator`` and returns a JSON-friendly dict of
parameters; a *solver* takes those parameters as keyword arguments and returns the
answer.  Exercises refer to them as ``"rlf.grading.generators:td0_params"`` etc.

Generators draw only through :func:`uniform`, :func:`integer` and :func:`choice`,
which use ``rng.random()`` (53-bit doubles from PCG64) and round the result, so the
parameters are identical in CPython on x86-64 and in Pyodide on wasm32.  The solvers
here are small self-contained reference implementations; lessons may point at the
``rlf`` kernels instead once those exist.

>>> import numpy as np
>>> p = discounted_return_params(np.random.Generator(np.random.PCG64(1)))
>>> sorted(p)
['gamma', 'rewards']
>>> discounted_return([1, 0, 2], 0.5)
1.5
>>> td0_update([0.0, 1.0], 0, 1.0, 1, 0.5, 0.9).tolist()
[0.95, 1.0]
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "uniform", "integer", "choice",
    "discounted_return_params", "discounted_return",
    "td0_params", "td0_update",
    "q_learning_params", "q_learning_updates",
]


def uniform(rng, lo: float, hi: float, digits: int = 2) -> float:
    """A float in [lo, hi], rounded to ``digits`` decimals."""
    return round(lo + (hi - lo) * float(rng.random()), digits)


def integer(rng, lo: int, hi: int) -> int:
    """An int in [lo, hi] (inclusive)."""
    return min(hi, lo + int(float(rng.random()) * (hi - lo + 1)))


def choice(rng, seq):
    return seq[integer(rng, 0, len(seq) - 1)]


# ----------------------------------------------------------------- discounted return
def discounted_return_params(rng) -> dict:
    n = integer(rng, 3, 6)
    return {"rewards": [integer(rng, -2, 5) for _ in range(n)], "gamma": uniform(rng, 0.5, 0.95)}


def discounted_return(rewards, gamma) -> float:
    """G_0 = sum_t gamma^t r_{t+1}."""
    g = 0.0
    for r in reversed(list(rewards)):
        g = float(r) + float(gamma) * g
    return g


# ----------------------------------------------------------------- TD(0)
def td0_params(rng) -> dict:
    n = integer(rng, 4, 6)
    return {
        "V": [uniform(rng, -1.0, 1.0) for _ in range(n)],
        "s": integer(rng, 0, n - 1),
        "r": uniform(rng, -1.0, 2.0, 1),
        "s_next": integer(rng, 0, n - 1),
        "alpha": choice(rng, [0.1, 0.2, 0.25, 0.5]),
        "gamma": choice(rng, [0.8, 0.9, 0.95, 0.99]),
        "done": bool(integer(rng, 0, 3) == 0),
    }


def td0_update(V, s, r, s_next, alpha, gamma, done=False) -> np.ndarray:
    """Return a new value array after one TD(0) update of state ``s`` (input unchanged)."""
    V = np.array(V, dtype=np.float64)
    target = r + (0.0 if done else gamma * V[s_next])
    V[s] += alpha * (target - V[s])
    return V


# ----------------------------------------------------------------- Q-learning
def q_learning_params(rng, n_states: int = 4, n_actions: int = 4, n_updates: int = 3) -> dict:
    Q = [[uniform(rng, -1.0, 1.0) for _ in range(n_actions)] for _ in range(n_states)]
    transitions = []
    for _ in range(n_updates):
        transitions.append([integer(rng, 0, n_states - 1), integer(rng, 0, n_actions - 1),
                            uniform(rng, -1.0, 1.0, 1), integer(rng, 0, n_states - 1),
                            bool(integer(rng, 0, 4) == 0)])
    return {"Q": Q, "transitions": transitions, "alpha": choice(rng, [0.1, 0.5]),
            "gamma": choice(rng, [0.9, 0.99])}


def q_learning_updates(Q, transitions, alpha, gamma) -> np.ndarray:
    """The Q-table after applying the (s, a, r, s', done) transitions in order."""
    Q = np.array(Q, dtype=np.float64)
    for s, a, r, s2, done in transitions:
        target = r + (0.0 if done else gamma * Q[int(s2)].max())
        Q[int(s), int(a)] += alpha * (target - Q[int(s), int(a)])
    return Q
