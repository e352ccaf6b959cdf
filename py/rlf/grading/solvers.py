"""Reference solvers for graded exercises: the judge's side only.

A *solver* computes the expected answer of an exercise from its parameters (numeric and
array exercises) or the reference result of one test case (coding exercises).  This module
is **not** in the student wheel (``tools/build_wheel.py`` leaves it out, and a test checks
that): it runs where the grade is judged, in the instructor's build and in
:mod:`rlf.grading.judge`, never in the student's interpreter.  Parameter generators, which
students need to see their own numbers, stay in :mod:`rlf.grading.generators`.

Exercises name a solver as ``"rlf.grading.solvers:td0_update"``.  A solver may also be a
public ``rlf`` function (``"rlf.tabular:discounted_return"``): then a student who knows that
function can call it, which AUTHORING.md says.

>>> discounted_return([1, 0, 2], 0.5)
1.5
>>> td0_update([0.0, 1.0], 0, 1.0, 1, 0.5, 0.9).tolist()
[0.95, 1.0]
>>> gridworld_transitions(["S.G"])["start"], gridworld_transitions(["S.G"])["steps"][0]
(0, [0, 0, 0, -1.0, False])
"""

from __future__ import annotations

import numpy as np

__all__ = ["discounted_return", "td0_update", "q_learning_updates", "actor_critic_grads",
           "gridworld_transitions"]


def discounted_return(rewards, gamma) -> float:
    """G_0 = sum_t gamma^t r_{t+1}."""
    g = 0.0
    for r in reversed(list(rewards)):
        g = float(r) + float(gamma) * g
    return g


def td0_update(V, s, r, s_next, alpha, gamma, done=False) -> np.ndarray:
    """A new value array after one TD(0) update of state ``s`` (the input is unchanged)."""
    V = np.array(V, dtype=np.float64)
    target = r + (0.0 if done else gamma * V[s_next])
    V[s] += alpha * (target - V[s])
    return V


def q_learning_updates(Q, transitions, alpha, gamma) -> np.ndarray:
    """The Q-table after applying the (s, a, r, s', done) transitions in order."""
    Q = np.array(Q, dtype=np.float64)
    for s, a, r, s2, done in transitions:
        target = r + (0.0 if done else gamma * Q[int(s2)].max())
        Q[int(s), int(a)] += alpha * (target - Q[int(s), int(a)])
    return Q


def actor_critic_grads(logits, actions, rewards, values, next_values, terminated, gamma):
    """One-step actor-critic: advantages, d(actor loss)/d(logits), d(critic loss)/d(values).

    Built from the library's own pieces (TD errors, the categorical log-probability
    gradient, the MSE gradient), so it is an independent check of a student's formula."""
    from rlf.agents import td_errors
    from rlf.nn import Categorical, mse_loss

    logits = np.asarray(logits, dtype=np.float64)
    actions = np.asarray(actions).astype(np.intp)
    values = np.asarray(values, dtype=np.float64)
    adv = td_errors(np.asarray(rewards, dtype=np.float64), values, np.asarray(next_values, dtype=np.float64),
                    np.asarray(terminated, dtype=np.float64), float(gamma))
    b = len(actions)
    grad_logits = Categorical(logits).log_prob_grad(actions, -adv / b)
    grad_values = mse_loss(values, values + adv)[1]
    return [adv, grad_logits, grad_values]


def gridworld_transitions(layout, step_cost=-1.0, goal_reward=10.0, penalty=-5.0) -> dict:
    """What :func:`rlf.grading.drivers.gridworld_transitions` reports for a correct class:
    the start state and ``[s, a, s', r, done]`` for every state that is not a wall or the
    goal and every action, read from :class:`rlf.envs.GridWorld`'s model."""
    from rlf.envs import GridWorld

    ref = GridWorld(list(layout), step_cost=step_cost, goal_reward=goal_reward, penalty_reward=penalty)
    steps = []
    for s in range(ref.nrow * ref.ncol):
        if ref.cell(s) in "#G":
            continue
        for a in range(4):
            ((_p, s2, r, done),) = ref.P[s][a]
            steps.append([int(s), a, int(s2), float(r), bool(done)])
    return {"start": int(ref.start_state), "steps": steps}
