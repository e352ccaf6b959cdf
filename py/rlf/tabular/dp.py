"""Dynamic programming on a known tabular model (Sutton & Barto 2nd ed., chapter 4).

Every function takes a :class:`rlf.envs.TabularModel` (build one with
``rlf.envs.tabular_model(env)``) and works on whole arrays: one Bellman sweep is

    q[s, a] = r[s, a] + gamma * sum_s2 P_cont[s, a, s2] * v[s2]

where ``P_cont`` already drops the probability mass of terminating moves, so the
value of a terminal state never leaks into its predecessors.

Policies are either deterministic, an (S,) integer array ``pi[s] = a``, or
stochastic, an (S, A) array ``pi[s, a] = pi(a | s)``.  Every function accepts both.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from rlf.envs.model import TabularModel

__all__ = [
    "PolicyEvaluationResult",
    "PolicyIterationResult",
    "ValueIterationResult",
    "bellman_expectation_backup",
    "bellman_optimality_backup",
    "greedy_policy",
    "policy_evaluation",
    "policy_evaluation_exact",
    "policy_iteration",
    "policy_matrix",
    "q_from_v",
    "value_iteration",
]


# ── Results ──────────────────────────────────────────────────────────────────
@dataclass(frozen=True, eq=False)
class PolicyEvaluationResult:
    """Outcome of iterative policy evaluation.

    Attributes:
        v: (S,) state values v_pi.
        sweeps: number of sweeps performed.
        converged: whether the last sweep changed v by less than ``theta``.
        deltas: max |change| of every sweep (for convergence plots).
        trace: v after every sweep (only if requested), starting with the initial v.
    """

    v: np.ndarray
    sweeps: int
    converged: bool
    deltas: tuple[float, ...]
    trace: tuple[np.ndarray, ...] | None = None


@dataclass(frozen=True, eq=False)
class ValueIterationResult:
    """Outcome of value iteration.

    Attributes:
        v: (S,) optimal state values (to within ``theta``).
        q: (S, A) action values ``q_from_v(v)``.
        pi: (S,) greedy deterministic policy.
        sweeps: number of sweeps performed.
        converged: whether the stopping criterion was met.
        deltas: max |change| of every sweep.
        trace: v after every sweep (only if requested), starting with the initial v.
    """

    v: np.ndarray
    q: np.ndarray
    pi: np.ndarray
    sweeps: int
    converged: bool
    deltas: tuple[float, ...]
    trace: tuple[np.ndarray, ...] | None = None


@dataclass(frozen=True, eq=False)
class PolicyIterationResult:
    """Outcome of policy iteration.

    Attributes:
        v: (S,) value of the final policy.
        q: (S, A) action values of the final policy.
        pi: (S,) final (optimal) deterministic policy.
        iterations: number of evaluation + improvement rounds.
        stable: True if the last improvement changed nothing.
        policies: every policy visited, starting with the initial one.
        values: v of every policy visited.
        eval_sweeps: sweeps used by each evaluation (0 for exact solves).
    """

    v: np.ndarray
    q: np.ndarray
    pi: np.ndarray
    iterations: int
    stable: bool
    policies: tuple[np.ndarray, ...] = field(repr=False)
    values: tuple[np.ndarray, ...] = field(repr=False)
    eval_sweeps: tuple[int, ...] = ()


# ── Small building blocks ────────────────────────────────────────────────────
def policy_matrix(pi: np.ndarray, n_actions: int) -> np.ndarray:
    """Turn a policy into its (S, A) probability matrix.

    Args:
        pi: (S,) deterministic actions or an (S, A) matrix (returned as float copy).
        n_actions: A.

    Returns:
        (S, A) array with rows summing to 1.

    Example:
        >>> policy_matrix(np.array([1, 0]), 2).tolist()
        [[0.0, 1.0], [1.0, 0.0]]
    """
    pi = np.asarray(pi)
    if pi.ndim == 2:
        return pi.astype(float)
    out = np.zeros((pi.shape[0], n_actions))
    out[np.arange(pi.shape[0]), pi.astype(int)] = 1.0
    return out


def q_from_v(model: TabularModel, v: np.ndarray, gamma: float) -> np.ndarray:
    """One-step lookahead q(s, a) = sum_s2 p(s2|s,a) [R + gamma * v(s2) * (not done)].

    This is S&B eq. (4.6); terminal states get q = 0.

    Args:
        model: the tabular model.
        v: (S,) state values.
        gamma: discount factor.

    Returns:
        (S, A) action values.

    Example:
        >>> from rlf.envs import tabular_model, three_state_chain
        >>> m = tabular_model(three_state_chain())
        >>> q_from_v(m, np.array([10.0, 10.0, 0.0]), 0.5).tolist()
        [[10.0, 5.0], [10.0, 5.0], [0.0, 0.0]]
    """
    q = model.r + gamma * (model.P_cont @ np.asarray(v, dtype=float))
    q[model.terminal] = 0.0
    return q


def greedy_policy(q: np.ndarray, tol: float = 1e-9) -> np.ndarray:
    """Deterministic greedy policy ``argmax_a q(s, a)``.

    Ties (values within ``tol`` of the row maximum) go to the *lowest* action
    index, so the result does not depend on floating-point noise.

    Args:
        q: (S, A) action values.
        tol: absolute tolerance for treating two values as equal.

    Returns:
        (S,) int array of actions.

    Example:
        >>> greedy_policy(np.array([[0.0, 1.0], [2.0, 2.0 + 1e-12]])).tolist()
        [1, 0]
    """
    q = np.asarray(q, dtype=float)
    best = q.max(axis=1, keepdims=True)
    return np.argmax(q >= best - tol, axis=1)


def bellman_expectation_backup(
    model: TabularModel, v: np.ndarray, pi: np.ndarray, gamma: float
) -> np.ndarray:
    """One synchronous sweep of the Bellman expectation operator T_pi (S&B eq. 4.5).

    Example:
        >>> from rlf.envs import tabular_model, three_state_chain
        >>> m = tabular_model(three_state_chain())
        >>> bellman_expectation_backup(m, np.zeros(3), np.array([0, 0, 0]), 0.5).tolist()
        [5.0, 10.0, 0.0]
    """
    pm = policy_matrix(pi, model.n_actions)
    return (pm * q_from_v(model, v, gamma)).sum(axis=1)


def bellman_optimality_backup(model: TabularModel, v: np.ndarray, gamma: float) -> np.ndarray:
    """One synchronous sweep of the Bellman optimality operator T* (S&B eq. 4.10).

    Example:
        >>> from rlf.envs import tabular_model, three_state_chain
        >>> m = tabular_model(three_state_chain())
        >>> bellman_optimality_backup(m, np.array([5.0, 10.0, 0.0]), 0.5).tolist()
        [10.0, 10.0, 0.0]
    """
    return q_from_v(model, v, gamma).max(axis=1)


# ── Policy evaluation (prediction) ───────────────────────────────────────────
def policy_evaluation(
    model: TabularModel,
    pi: np.ndarray,
    gamma: float,
    theta: float = 1e-10,
    max_sweeps: int = 100_000,
    v0: np.ndarray | None = None,
    in_place: bool = False,
    trace: bool = False,
) -> PolicyEvaluationResult:
    """Iterative policy evaluation (S&B section 4.1).

    Repeats ``v <- T_pi v`` until the largest change of a sweep is below ``theta``.
    ``in_place=True`` is the book's in-place ("Gauss-Seidel") variant that uses new
    values as soon as they are computed; it usually needs fewer sweeps.

    Args:
        model: the tabular model.
        pi: the policy to evaluate, (S,) or (S, A).
        gamma: discount factor (gamma = 1 is fine if pi ends every episode).
        theta: stopping threshold on max |v_new - v_old|.
        max_sweeps: hard cap on sweeps.
        v0: initial values (zeros if None).
        in_place: update states one by one, in index order.
        trace: keep a copy of v after every sweep.

    Returns:
        A :class:`PolicyEvaluationResult`.

    Example:
        >>> from rlf.envs import tabular_model, three_state_chain
        >>> m = tabular_model(three_state_chain())
        >>> res = policy_evaluation(m, np.array([0, 0, 0]), gamma=0.5)
        >>> res.v.tolist(), res.sweeps
        ([10.0, 10.0, 0.0], 3)
    """
    pm = policy_matrix(pi, model.n_actions)
    v = np.zeros(model.n_states) if v0 is None else np.array(v0, dtype=float)
    v[model.terminal] = 0.0
    # Expected reward and bootstrapping matrix of the policy: v = r_pi + gamma * P_pi v.
    r_pi = (pm * model.r).sum(axis=1)
    P_pi = np.einsum("sa,sat->st", pm, model.P_cont)
    r_pi[model.terminal] = 0.0
    P_pi[model.terminal] = 0.0
    deltas: list[float] = []
    snapshots = [v.copy()] if trace else None
    converged = False
    for _ in range(max_sweeps):
        if in_place:
            delta = 0.0
            for s in range(model.n_states):
                new = r_pi[s] + gamma * (P_pi[s] @ v)
                delta = max(delta, abs(new - v[s]))
                v[s] = new
        else:
            new_v = r_pi + gamma * (P_pi @ v)
            delta = float(np.max(np.abs(new_v - v)))
            v = new_v
        deltas.append(float(delta))
        if snapshots is not None:
            snapshots.append(v.copy())
        if delta < theta:
            converged = True
            break
    return PolicyEvaluationResult(
        v=v,
        sweeps=len(deltas),
        converged=converged,
        deltas=tuple(deltas),
        trace=None if snapshots is None else tuple(snapshots),
    )


def policy_evaluation_exact(model: TabularModel, pi: np.ndarray, gamma: float) -> np.ndarray:
    """Solve the Bellman expectation equation as a linear system (S&B eq. 4.4).

    ``(I - gamma * P_pi) v = r_pi``, with terminal states pinned to 0.

    Args:
        model: the tabular model.
        pi: the policy, (S,) or (S, A).
        gamma: discount factor; with gamma = 1 the policy must end every episode
            (otherwise the system is singular and ``numpy.linalg.LinAlgError`` is raised).

    Returns:
        (S,) values v_pi.

    Example:
        >>> from rlf.envs import tabular_model, three_state_chain
        >>> m = tabular_model(three_state_chain())
        >>> policy_evaluation_exact(m, np.array([0, 0, 0]), 0.5).round(12).tolist()
        [10.0, 10.0, 0.0]
    """
    pm = policy_matrix(pi, model.n_actions)
    r_pi = (pm * model.r).sum(axis=1)
    P_pi = np.einsum("sa,sat->st", pm, model.P_cont)
    r_pi[model.terminal] = 0.0
    P_pi[model.terminal] = 0.0
    A = np.eye(model.n_states) - gamma * P_pi
    return np.linalg.solve(A, r_pi)


# ── Control ──────────────────────────────────────────────────────────────────
def value_iteration(
    model: TabularModel,
    gamma: float,
    theta: float = 1e-10,
    max_sweeps: int = 100_000,
    v0: np.ndarray | None = None,
    trace: bool = False,
) -> ValueIterationResult:
    """Value iteration (S&B section 4.4): ``v <- max_a q_from_v(v)`` until it stops moving.

    Args:
        model: the tabular model.
        gamma: discount factor.
        theta: stop when a sweep changes no value by more than this.
        max_sweeps: hard cap on sweeps.
        v0: initial values (zeros if None).
        trace: keep a copy of v after every sweep (for visualisers).

    Returns:
        A :class:`ValueIterationResult` with v, q, greedy pi and the sweep history.

    Example:
        >>> from rlf.envs import tabular_model, two_by_two
        >>> res = value_iteration(tabular_model(two_by_two()), gamma=0.9)
        >>> res.v.round(4).tolist(), res.pi.tolist()
        ([0.86, 1.0, 0.0, 0.0], [0, 1, 0, 0])
    """
    v = np.zeros(model.n_states) if v0 is None else np.array(v0, dtype=float)
    v[model.terminal] = 0.0
    deltas: list[float] = []
    snapshots = [v.copy()] if trace else None
    converged = False
    for _ in range(max_sweeps):
        new_v = q_from_v(model, v, gamma).max(axis=1)
        delta = float(np.max(np.abs(new_v - v)))
        v = new_v
        deltas.append(delta)
        if snapshots is not None:
            snapshots.append(v.copy())
        if delta < theta:
            converged = True
            break
    q = q_from_v(model, v, gamma)
    return ValueIterationResult(
        v=v,
        q=q,
        pi=greedy_policy(q),
        sweeps=len(deltas),
        converged=converged,
        deltas=tuple(deltas),
        trace=None if snapshots is None else tuple(snapshots),
    )


def policy_iteration(
    model: TabularModel,
    gamma: float,
    pi0: np.ndarray | None = None,
    evaluation: str = "exact",
    theta: float = 1e-10,
    max_iterations: int = 1_000,
    tol: float = 1e-9,
) -> PolicyIterationResult:
    """Policy iteration (S&B section 4.3): evaluate, act greedily, repeat until stable.

    The improvement step only switches the action of a state when another action is
    better by more than ``tol``; this avoids the classic bug of cycling forever
    between equally good policies (S&B Exercise 4.4).

    Args:
        model: the tabular model.
        gamma: discount factor (< 1 unless every policy visited ends episodes).
        pi0: initial deterministic policy (all zeros if None).
        evaluation: ``"exact"`` (linear solve) or ``"iterative"``.
        theta: threshold for iterative evaluation.
        max_iterations: cap on improvement rounds.
        tol: improvement tolerance.

    Returns:
        A :class:`PolicyIterationResult` with the visited policies and their values.

    Example:
        >>> from rlf.envs import tabular_model, two_by_two
        >>> res = policy_iteration(tabular_model(two_by_two()), gamma=0.9)
        >>> res.pi.tolist(), res.iterations, res.stable
        ([0, 1, 0, 0], 2, True)
    """
    if evaluation not in ("exact", "iterative"):
        raise ValueError("evaluation must be 'exact' or 'iterative'")
    pi = np.zeros(model.n_states, dtype=int) if pi0 is None else np.array(pi0, dtype=int)
    policies, values, sweeps = [pi.copy()], [], []
    stable = False
    v = np.zeros(model.n_states)
    for _ in range(max_iterations):
        if evaluation == "exact":
            v = policy_evaluation_exact(model, pi, gamma)
            sweeps.append(0)
        else:
            ev = policy_evaluation(model, pi, gamma, theta=theta, v0=v)
            v = ev.v
            sweeps.append(ev.sweeps)
        values.append(v.copy())
        q = q_from_v(model, v, gamma)
        current = q[np.arange(model.n_states), pi]
        candidate = greedy_policy(q, tol=tol)
        improve = q[np.arange(model.n_states), candidate] > current + tol
        if not improve.any():
            stable = True
            break
        pi = np.where(improve, candidate, pi)
        policies.append(pi.copy())
    q = q_from_v(model, v, gamma)
    return PolicyIterationResult(
        v=v,
        q=q,
        pi=pi,
        iterations=len(values),
        stable=stable,
        policies=tuple(policies),
        values=tuple(values),
        eval_sweeps=tuple(sweeps),
    )
