"""Known mistakes of randomised exercises, as rules: the judge's side only.

An exercise's ``mistakes:`` list names a wrong answer students are known to give and a message
that explains it. For a fixed answer the wrong value is written in the lesson; for a randomised
one it depends on the student's numbers, so a *rule* here computes it. A rule is called exactly
as the exercise's solver is, with the student's parameters as keywords, and returns the answer
the mistake gives; the judge names the mistake in the feedback when a wrong answer is within the
exercise's tolerance of it.

Like :mod:`rlf.judge.solvers` this module is **not** in the student wheel
(``tools/build_wheel.py`` leaves it out): a rule is one line away from the solver, and the list
of rules would tell a student which answers are known to be wrong.

The rules for s12-b4 (``G_t = r_{t+1} + gamma r_{t+2} + ...`` of rewards listed as r_1, r_2, ...),
here with rewards 1, 2, 4, 8, gamma 0.5 and t = 2, whose answer is 4 + 0.5 * 8 = 8:

>>> return_without_discount([1, 2, 4, 8], 0.5, 2)
12.0
>>> return_one_step_early([1, 2, 4, 8], 0.5, 2)
6.0
>>> return_from_start([1, 2, 4, 8], 0.5, 2)
4.0
>>> return_gamma_from_start([1, 2, 4, 8], 0.5, 2)
2.0

and for s12-b1 (the returns G_0, G_1, ... of one episode), rewards 1, 1, 1 and gamma 0.5, whose
answer is [1.75, 1.5, 1.0]:

>>> rewards_to_go_undiscounted([1, 1, 1], 0.5).tolist()
[3.0, 2.0, 1.0]
>>> rewards_to_go_reversed([1, 1, 1], 0.5).tolist()
[1.0, 1.5, 1.75]
>>> immediate_rewards([1, 1, 1], 0.5).tolist()
[1.0, 1.0, 1.0]
"""

from __future__ import annotations

import numpy as np

from rlf.judge.solvers import discounted_return, rewards_to_go

__all__ = ["return_without_discount", "return_one_step_early", "return_from_start",
           "return_gamma_from_start", "rewards_to_go_undiscounted", "rewards_to_go_reversed",
           "immediate_rewards"]


# ----------------------------------------------------------------- s12-b4: G_t from step t
def return_without_discount(rewards, gamma, t) -> float:
    """The rewards from r_{t+1} on, added up with no discount."""
    return float(sum(float(r) for r in list(rewards)[int(t):]))


def return_one_step_early(rewards, gamma, t) -> float:
    """The discounted sum that starts one reward too early, at r_t (``rewards[t - 1]``): the
    indexing slip of reading G_t as "from the t-th reward"."""
    return discounted_return(list(rewards)[int(t) - 1:], gamma)


def return_from_start(rewards, gamma, t) -> float:
    """G_0, the return of the whole list: the step t was not used."""
    return discounted_return(rewards, gamma)


def return_gamma_from_start(rewards, gamma, t) -> float:
    """The right rewards with gamma to the wrong power: r_{t+k+1} weighted by gamma^(t+k), the
    exponent counted from the start of the episode rather than from step t (gamma^t G_t)."""
    return float(gamma) ** int(t) * discounted_return(list(rewards)[int(t):], gamma)


# ----------------------------------------------------------------- s12-b1: V* of a chain
def rewards_to_go_undiscounted(rewards, gamma) -> np.ndarray:
    """The returns of every state with gamma left out: sums of the remaining rewards."""
    return rewards_to_go(rewards, 1.0)


def rewards_to_go_reversed(rewards, gamma) -> np.ndarray:
    """The right returns in the wrong order, last state first: what a loop that runs from the
    end and appends gives when the list is not turned round."""
    return rewards_to_go(rewards, gamma)[::-1].copy()


def immediate_rewards(rewards, gamma) -> np.ndarray:
    """Each state's own reward with nothing that follows it: value read as immediate reward."""
    return np.asarray(rewards, dtype=np.float64).copy()
