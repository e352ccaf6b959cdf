"""Parameter generators for randomised exercises (public: students see their numbers).

A *generator* takes a ``numpy.random.Generator`` and returns a JSON-friendly dict of
parameters.  Exercises refer to them as ``"rlf.grading.generators:td0_params"``.  The
*solvers* that turn parameters into answers live in :mod:`rlf.judge.solvers`, which is
not shipped to students.

Generators draw only through :func:`uniform`, :func:`integer` and :func:`choice`,
which use ``rng.random()`` (53-bit doubles from PCG64) and round the result, so the
parameters are identical in CPython on x86-64 and in Pyodide on wasm32.  Hidden test
cases are drawn on the judge's side and sent to the student's runtime as data, so their
generators may use any NumPy draw (:func:`sarsa_case`, :func:`actor_critic_case`).

>>> import numpy as np
>>> p = discounted_return_params(np.random.Generator(np.random.PCG64(1)))
>>> sorted(p)
['gamma', 'rewards']
>>> sorted(sarsa_case(np.random.default_rng(0)))
['a', 'a_next', 'alpha', 'gamma', 'q', 'r', 's', 's_next', 'terminated']
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "uniform", "integer", "choice",
    "discounted_return_params", "return_from_params", "td0_params", "q_learning_params",
    "sarsa_case", "actor_critic_case",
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


def return_from_params(rng) -> dict:
    """Rewards r_1..r_n, a discount, and the step ``t`` (1 <= t < n) whose return G_t is asked."""
    p = discounted_return_params(rng)
    return {**p, "t": integer(rng, 1, len(p["rewards"]) - 1)}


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


# ----------------------------------------------------------------- hidden cases (judge side)
def sarsa_case(rng) -> dict:
    """One SARSA update to check: a random table and transition (lesson 12, C1)."""
    s, a, s2, a2 = (int(x) for x in rng.integers(0, [6, 4, 6, 4]))
    return {"q": rng.normal(size=(6, 4)), "s": s, "a": a, "r": float(rng.normal()), "s_next": s2,
            "a_next": a2, "terminated": bool(rng.random() < 0.3), "alpha": float(rng.uniform(0.05, 1)),
            "gamma": float(rng.uniform(0.5, 1))}


def actor_critic_case(rng) -> dict:
    """One batch for the actor-critic gradients (lesson 12, C3)."""
    b, na = int(rng.integers(1, 7)), int(rng.integers(2, 6))
    return {"logits": rng.normal(0, 2, (b, na)), "actions": rng.integers(0, na, b).astype(np.int64),
            "rewards": rng.normal(size=b), "values": rng.normal(size=b), "next_values": rng.normal(size=b),
            "terminated": (rng.random(b) < 0.3).astype(float), "gamma": float(rng.uniform(0.5, 1.0))}
