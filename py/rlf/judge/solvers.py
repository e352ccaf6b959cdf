"""Reference solvers for graded exercises: the judge's side only.

A *solver* computes the expected answer of an exercise from its parameters (numeric and
array exercises) or the reference result of one test case (coding exercises).  This module
is **not** in the student wheel (``tools/build_wheel.py`` leaves it out, and a test checks
that): it runs where the grade is judged, in the instructor's build and in
:mod:`rlf.judge.judge`, never in the student's interpreter.  Parameter generators, which
students need to see their own numbers, stay in :mod:`rlf.grading.generators`.

Exercises name a solver as ``"rlf.judge.solvers:td0_update"``, and only from here: a solver
that the student wheel ships would hand the answer to anyone who reads the package.  The
exercises themselves are written so that no single function of the wheel answers them
(``tests/py/test_grading_no_library_solver.py`` calls every shipped function on every graded
exercise's inputs to check it).

>>> discounted_return([1, 0, 2], 0.5)
1.5
>>> td0_update([0.0, 1.0], 0, 1.0, 1, 0.5, 0.9).tolist()
[0.95, 1.0]
>>> gridworld_transitions(["S.G"])["start"], gridworld_transitions(["S.G"])["steps"][0]
(0, [0, 0, 0, -1.0, False])
"""

from __future__ import annotations

import numpy as np

__all__ = ["discounted_return", "return_from", "rewards_to_go", "td0_update", "q_learning_updates",
           "sarsa_update", "double_dqn_targets", "actor_critic_grads", "gridworld_transitions"]


def discounted_return(rewards, gamma) -> float:
    """G_0 = sum_t gamma^t r_{t+1}."""
    g = 0.0
    for r in reversed(list(rewards)):
        g = float(r) + float(gamma) * g
    return g


def return_from(rewards, gamma, t) -> float:
    """G_t = r_{t+1} + gamma r_{t+2} + ... for rewards listed as r_1, r_2, ... (so it starts at
    ``rewards[t]``).

    >>> return_from([1, 0, 2], 0.5, 1)
    1.0
    """
    return discounted_return(list(rewards)[int(t):], gamma)


def rewards_to_go(rewards, gamma) -> np.ndarray:
    """G_0, G_1, ..., G_{T-1} of one terminated episode (no bootstrap after the last reward).

    >>> rewards_to_go([1.0, 1.0, 1.0], 0.5).tolist()
    [1.75, 1.5, 1.0]
    """
    rewards = list(rewards)
    out = np.zeros(len(rewards))
    acc = 0.0
    for t in range(len(rewards) - 1, -1, -1):
        acc = float(rewards[t]) + float(gamma) * acc
        out[t] = acc
    return out


def sarsa_update(q, s, a, r, s_next, a_next, terminated, alpha, gamma) -> float:
    """One SARSA update of ``q`` in place (S&B eq. 6.7); returns the TD error before it.

    >>> q = np.array([[0.0, 0.0], [1.0, 3.0]])
    >>> sarsa_update(q, 0, 1, 0.0, 1, 0, False, 0.5, 1.0), float(q[0, 1])
    (1.0, 0.5)
    """
    target = r if terminated else r + gamma * float(q[s_next, a_next])
    delta = float(target - q[s, a])
    q[s, a] += alpha * delta
    return delta


def double_dqn_targets(rewards, terminated, next_q_target, gamma, next_q_online=None) -> np.ndarray:
    """y = r + gamma (1 - terminated) Q^-(s', a*), a* the online net's argmax when
    ``next_q_online`` is given (Double DQN), else the target net's own.

    >>> double_dqn_targets([1.0], [0.0], [[1.0, 5.0]], 0.5, [[2.0, 0.0]]).tolist()
    [1.5]
    """
    rewards = np.asarray(rewards, dtype=np.float64)
    terminated = np.asarray(terminated, dtype=np.float64)
    q_t = np.asarray(next_q_target, dtype=np.float64)
    if next_q_online is None:
        next_v = q_t.max(axis=1)
    else:
        a_star = np.asarray(next_q_online).argmax(axis=1)
        next_v = q_t[np.arange(len(a_star)), a_star]
    return rewards + gamma * (1.0 - terminated) * next_v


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
