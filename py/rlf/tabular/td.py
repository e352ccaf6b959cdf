"""Model-free TD control: Q-learning, SARSA, Expected SARSA (S&B 2nd ed., 6.4-6.6).

All three share one loop; only the TD target differs::

    Q-learning      target = r + gamma * max_a' Q(s', a')                 (eq. 6.8)
    SARSA           target = r + gamma * Q(s', a'),  a' ~ behaviour policy (eq. 6.7)
    Expected SARSA  target = r + gamma * sum_a' pi(a'|s') Q(s', a')        (eq. 6.9)

    delta = target - Q(s, a);   Q(s, a) <- Q(s, a) + alpha * delta

with ``target = r`` when the move *terminated* the episode.  A *truncated*
episode (time limit) still bootstraps: the state after the cut is not terminal.

Speed notes: the table is a Python list of lists of floats -- ``q[s][a]`` and
``max(q[s])`` on 4-element lists are cheaper than numpy scalar indexing and
``np.argmax`` on tiny rows; uniforms come from the Generator in blocks of 4096
(``rng.random(n).tolist()``) instead of one call per step.  Measured with
``bench/tabular_bench.py`` (10,000 FrozenLake episodes, chapter hyper-parameters):

    microseconds per step                    CPython 3.11   Pyodide 0.27.7
    this kernel + rlf.envs.FastFrozenLake         1.4             3.4
    this kernel + gymnasium.make(...)             6.5            14.2
    chapter-style numpy loop + gymnasium         10.2            28.7

Results are bit-for-bit the same in CPython and Pyodide (same numpy 2.0.2 streams).

The browser cannot interrupt a running kernel, so every run can be stopped
cooperatively: ``max_steps`` caps the total number of environment steps and
``callback(episode, result_so_far)`` may return True to stop after an episode.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np

from rlf.tabular.dp import greedy_policy
from rlf.tabular.exploration import (
    UCB,
    Boltzmann,
    EpsilonGreedy,
    Explorer,
    ExponentialDecay,
    LinearDecay,
    Schedule,
    VisitCountDecay,
    as_schedule,
)

__all__ = [
    "CHAPTER_RECIPE",
    "ROBUST_FROZEN_LAKE",
    "Snapshot",
    "TDResult",
    "TraceRecord",
    "expected_sarsa",
    "expected_sarsa_update",
    "moving_average",
    "q_learning",
    "q_learning_update",
    "sarsa",
    "td_control",
]

_BLOCK = 4096


# ── Records and results ──────────────────────────────────────────────────────
class TraceRecord(NamedTuple):
    """One TD update, for step-by-step visualisers (a NamedTuple: cheap to create)."""

    episode: int
    t: int
    s: int
    a: int
    r: float
    s_next: int
    terminated: bool
    td_target: float
    td_error: float


@dataclass(frozen=True, eq=False)
class Snapshot:
    """A copy of the Q table after ``episode`` episodes."""

    episode: int
    q: np.ndarray


@dataclass(frozen=True, eq=False)
class TDResult:
    """Outcome of a TD control run.

    Attributes:
        algorithm: ``"q_learning"``, ``"sarsa"`` or ``"expected_sarsa"``.
        q: (S, A) learned action values.
        returns: (episodes,) undiscounted return of every episode (the learning curve).
        lengths: (episodes,) number of steps of every episode.
        exploration: (episodes,) epsilon / temperature / c used in every episode.
        episodes: episodes run (the last one may be partial if ``max_steps`` hit).
        steps: total environment steps.
        stopped: ``"completed"``, ``"callback"`` or ``"max_steps"``.
        seed: the seed the run was started with.
        snapshots: Q tables every ``snapshot_every`` episodes.
        trace: per-step :class:`TraceRecord` list (None unless ``record_trace``).
    """

    algorithm: str
    q: np.ndarray
    returns: np.ndarray
    lengths: np.ndarray
    exploration: np.ndarray
    episodes: int
    steps: int
    stopped: str
    seed: int | None
    snapshots: tuple[Snapshot, ...] = field(default=(), repr=False)
    trace: tuple[TraceRecord, ...] | None = field(default=None, repr=False)

    @property
    def pi(self) -> np.ndarray:
        """Greedy deterministic policy of ``q`` (lowest action on ties)."""
        return greedy_policy(self.q)


# ── Single updates (for worked examples and exercises) ───────────────────────
def q_learning_update(
    q: np.ndarray,
    s: int,
    a: int,
    r: float,
    s_next: int,
    terminated: bool,
    alpha: float,
    gamma: float,
) -> float:
    """Apply one Q-learning update to ``q`` in place (S&B eq. 6.8); returns the TD error.

    Example:
        >>> q = np.zeros((4, 2))
        >>> q_learning_update(q, 0, 0, -0.04, 1, False, alpha=0.5, gamma=0.9)
        -0.04
        >>> float(q[0, 0])
        -0.02
    """
    target = r if terminated else r + gamma * float(np.max(q[s_next]))
    delta = target - float(q[s, a])
    q[s, a] += alpha * delta
    return delta


def expected_sarsa_update(
    q: np.ndarray,
    s: int,
    a: int,
    r: float,
    s_next: int,
    terminated: bool,
    alpha: float,
    gamma: float,
    epsilon: float,
) -> float:
    """Apply one Expected SARSA update under epsilon-greedy in place (S&B eq. 6.9).

    Example:
        >>> q = np.array([[0.0, 0.0], [1.0, 3.0]])
        >>> expected_sarsa_update(q, 0, 1, 0.0, 1, False, 1.0, 1.0, epsilon=0.5)
        2.5
    """
    row = q[s_next]
    expected = (1.0 - epsilon) * float(row.max()) + epsilon * float(row.mean())
    target = r if terminated else r + gamma * expected
    delta = target - float(q[s, a])
    q[s, a] += alpha * delta
    return delta


# ── The shared kernel ────────────────────────────────────────────────────────
def td_control(
    env: Any,
    n_episodes: int,
    algorithm: str = "q_learning",
    *,
    alpha: float | Schedule | VisitCountDecay = 0.1,
    gamma: float = 0.99,
    explorer: Explorer | None = None,
    epsilon: float | Schedule | None = None,
    q0: float | np.ndarray = 0.0,
    seed: int | None = None,
    max_steps: int | None = None,
    max_episode_steps: int | None = None,
    snapshot_every: int | None = None,
    record_trace: bool = False,
    trace_limit: int = 100_000,
    callback: Callable[[int, TDResult], bool | None] | None = None,
    callback_every: int = 1,
    rng: np.random.Generator | None = None,
) -> TDResult:
    """Tabular TD control on any Gymnasium env with Discrete observations and actions.

    Args:
        env: the environment (``gymnasium.make(...)``, :class:`rlf.envs.FastFrozenLake`,
            :class:`rlf.envs.GridWorld`, ...).
        n_episodes: number of episodes.
        algorithm: ``"q_learning"``, ``"sarsa"`` or ``"expected_sarsa"``.
        alpha: step size: a number, a schedule over episodes, or a
            :class:`~rlf.tabular.exploration.VisitCountDecay` (per state-action).
        gamma: discount factor.
        explorer: :class:`EpsilonGreedy` (default), :class:`Boltzmann` or :class:`UCB`.
        epsilon: shortcut for ``explorer=EpsilonGreedy(epsilon)``.
        q0: initial Q value (number) or (S, A) table.
        seed: seeds the agent's Generator and the env's first ``reset``.
        max_steps: total step budget over all episodes (cooperative stop).
        max_episode_steps: truncate episodes longer than this (for envs without a
            TimeLimit, e.g. CliffWalking-v1).
        snapshot_every: keep a copy of Q every this many episodes.
        record_trace: record a :class:`TraceRecord` for every update (first ``trace_limit``).
        trace_limit: cap on stored trace records.
        callback: ``callback(episode, result_so_far)``; returning True stops the run.
        callback_every: call ``callback`` only every this many episodes.
        rng: draw the agent's randomness from this Generator instead of a new one made from
            ``seed`` (``seed`` then only seeds the env's first reset). With ``q0`` set to the
            last table, a run continues in chunks: :class:`rlf.viz.GridWorldWidget` trains so.

    Returns:
        A :class:`TDResult`.
    """
    if algorithm not in ("q_learning", "sarsa", "expected_sarsa"):
        raise ValueError("algorithm must be 'q_learning', 'sarsa' or 'expected_sarsa'")
    if explorer is None:
        explorer = EpsilonGreedy(0.1 if epsilon is None else epsilon)
    elif epsilon is not None:
        raise ValueError("pass either explorer or epsilon, not both")
    S, A = int(env.observation_space.n), int(env.action_space.n)
    rng = np.random.default_rng(seed) if rng is None else rng

    # ── Q table as a list of lists: fastest for small tables in pure Python ──
    if np.ndim(q0) == 0:
        q = [[float(q0)] * A for _ in range(S)]
    else:
        q = np.array(q0, dtype=float).reshape(S, A).tolist()

    # ── Step sizes ──
    visit_alpha = alpha if isinstance(alpha, VisitCountDecay) else None
    alpha_of = None if visit_alpha is not None else as_schedule(alpha)
    n_updates = [[0] * A for _ in range(S)] if visit_alpha is not None else None

    # ── Exploration ──
    if isinstance(explorer, EpsilonGreedy):
        mode = 0
        random_ties = explorer.tie_break == "random"
    elif isinstance(explorer, Boltzmann):
        mode = 1
        random_ties = False
    elif isinstance(explorer, UCB):
        mode = 2
        random_ties = False
        n_s = [0] * S
        n_sa = [[0] * A for _ in range(S)]
    else:
        raise TypeError(f"unknown explorer {explorer!r}")
    explore_of = explorer.value

    # Block-drawn uniforms: one Generator call per 4096 draws.
    buf: list[float] = []
    pos = 0

    def uniform() -> float:
        nonlocal buf, pos
        if pos >= len(buf):
            buf = rng.random(_BLOCK).tolist()
            pos = 0
        u = buf[pos]
        pos += 1
        return u

    def greedy(row: list[float]) -> int:
        m = max(row)
        if random_ties and row.count(m) > 1:
            ties = [i for i, x in enumerate(row) if x == m]
            return ties[int(uniform() * len(ties))]
        return row.index(m)

    def select(s: int, x: float) -> int:
        """Behaviour policy: x is epsilon, temperature or c."""
        row = q[s]
        if mode == 0:
            if uniform() < x:
                return int(uniform() * A)
            return greedy(row)
        if mode == 1:
            m = max(row)
            w = [math.exp((v - m) / x) for v in row]
            u = uniform() * sum(w)
            acc = 0.0
            for i, wi in enumerate(w):
                acc += wi
                if u < acc:
                    return i
            return A - 1
        # UCB: untried actions first, then q + c * sqrt(ln N(s) / N(s, a)).
        counts = n_sa[s]
        n_s[s] += 1
        if 0 in counts:
            a = counts.index(0)
        else:
            log_n = math.log(n_s[s])
            scores = [row[i] + x * math.sqrt(log_n / counts[i]) for i in range(A)]
            a = scores.index(max(scores))
        counts[a] += 1
        return a

    def expected_value(row: list[float], x: float) -> float:
        """sum_a pi(a|s') q(s', a) under the behaviour policy (Expected SARSA)."""
        if mode == 0:
            return (1.0 - x) * max(row) + x * sum(row) / A
        if mode == 1:
            m = max(row)
            w = [math.exp((v - m) / x) for v in row]
            return sum(wi * v for wi, v in zip(w, row)) / sum(w)
        return max(row)  # UCB's target policy is greedy

    algo = 0 if algorithm == "q_learning" else (1 if algorithm == "sarsa" else 2)
    returns: list[float] = []
    lengths: list[int] = []
    explore_values: list[float] = []
    snapshots: list[Snapshot] = []
    trace: list[TraceRecord] | None = [] if record_trace else None
    total_steps = 0
    stopped = "completed"

    def partial_result(stop_reason: str) -> TDResult:
        return TDResult(
            algorithm=algorithm,
            q=np.array(q, dtype=float),
            returns=np.array(returns, dtype=float),
            lengths=np.array(lengths, dtype=int),
            exploration=np.array(explore_values, dtype=float),
            episodes=len(returns),
            steps=total_steps,
            stopped=stop_reason,
            seed=seed,
            snapshots=tuple(snapshots),
            trace=None if trace is None else tuple(trace),
        )

    for episode in range(n_episodes):
        x = explore_of(episode)
        step_size = alpha_of(episode) if alpha_of is not None else 0.0
        explore_values.append(x)
        s, _ = env.reset(seed=seed if episode == 0 else None)
        a = select(s, x)
        g = 0.0
        t = 0
        while True:
            s2, r, terminated, truncated, _ = env.step(a)
            t += 1
            g += r
            if max_episode_steps is not None and t >= max_episode_steps:
                truncated = True

            # ── TD target ──
            a2 = -1
            if algo == 0:  # Q-learning: greedy bootstrap
                target = r if terminated else r + gamma * max(q[s2])
            elif algo == 1:  # SARSA: bootstrap on the action actually taken next
                if terminated:
                    target = r
                else:
                    a2 = select(s2, x)
                    target = r + gamma * q[s2][a2]
            else:  # Expected SARSA
                target = r if terminated else r + gamma * expected_value(q[s2], x)

            # ── TD update ──
            row = q[s]
            delta = target - row[a]
            if n_updates is not None:
                n_updates[s][a] += 1
                step_size = visit_alpha.at(n_updates[s][a])
            row[a] += step_size * delta
            if trace is not None and len(trace) < trace_limit:
                trace.append(
                    TraceRecord(
                        episode,
                        t,
                        int(s),
                        int(a),
                        float(r),
                        int(s2),
                        bool(terminated),
                        float(target),
                        float(delta),
                    )
                )

            total_steps += 1
            if max_steps is not None and total_steps >= max_steps:
                stopped = "max_steps"
                break
            if terminated or truncated:
                break
            s = s2
            a = a2 if algo == 1 else select(s, x)

        returns.append(g)
        lengths.append(t)
        if snapshot_every and len(returns) % snapshot_every == 0:
            snapshots.append(Snapshot(len(returns), np.array(q, dtype=float)))
        if stopped != "completed":
            break
        if (
            callback is not None
            and (episode + 1) % callback_every == 0
            and callback(episode, partial_result("running"))
        ):
            stopped = "callback"
            break

    return partial_result(stopped)


# ── Public entry points ──────────────────────────────────────────────────────
# The chapter's recipe (section 6): constant alpha = 0.1, gamma = 0.99, epsilon
# from 1.0 multiplied by 0.995 after every episode down to 0.01, 10,000 episodes.
CHAPTER_RECIPE: dict[str, Any] = {
    "alpha": 0.1,
    "gamma": 0.99,
    "explorer": EpsilonGreedy(ExponentialDecay(1.0, 0.995, 0.01), tie_break="first"),
}

# Settings that solve slippery FrozenLake 4x4 on every seed we tried (40 of 40).
ROBUST_FROZEN_LAKE: dict[str, Any] = {
    "alpha": LinearDecay(0.1, 0.005, 10_000),
    "gamma": 0.99,
    "explorer": EpsilonGreedy(LinearDecay(1.0, 0.05, 8_000)),
}


def moving_average(x: np.ndarray, window: int = 100) -> np.ndarray:
    """Trailing moving average (length ``len(x) - window + 1``) for learning curves.

    Example:
        >>> moving_average(np.array([0, 1, 2, 3, 4.0]), 2).tolist()
        [0.5, 1.5, 2.5, 3.5]
    """
    c = np.cumsum(np.insert(np.asarray(x, dtype=float), 0, 0.0))
    return (c[window:] - c[:-window]) / window


def q_learning(env: Any, n_episodes: int, **kwargs: Any) -> TDResult:
    """Q-learning (Watkins 1989; S&B section 6.5): off-policy TD control.

    **Recipe for slippery FrozenLake 4x4** (use ``**ROBUST_FROZEN_LAKE``): epsilon
    decays *linearly* from 1.0 to 0.05 over the first 8,000 of 10,000 episodes and
    alpha linearly from 0.1 to 0.005; gamma = 0.99.  On seeds 0-39 every greedy
    policy learned this way reaches the goal within 100 steps with probability
    0.7402 -- the optimum for a stationary policy (0.7442 needs a time-dependent one).

    The chapter's recipe (``**CHAPTER_RECIPE``: alpha = 0.1, epsilon *= 0.995 per
    episode down to 0.01, ties to action 0 as ``np.argmax``) gets a policy below 0.72
    on 4 of seeds 0-9 (13 of seeds 0-39).  Two things go wrong:

    * *Too little exploration, too early.* 0.995**e reaches 0.01 after ~920
      episodes, i.e. the whole run explores about as much as 200 random episodes.
      The only reward is the goal, and a random walk reaches it ~1.5% of the time;
      with an all-zero table and ties broken towards LEFT the greedy agent hugs
      the start corner, so on some seeds the goal is never found and Q stays 0.
    * *Noisy values at the end.* With a constant alpha = 0.1 each Q(s, a) is an
      exponential average over only ~10 recent, very random (slippery) returns, while
      the best and second-best actions differ by 0.01-0.05 in several states
      (e.g. state 0: 0.542 vs 0.528).  Which one is greedy at episode 10,000 is
      partly luck.  Keeping epsilon high for longer alone fixes the first problem but
      still fails 3 of 30 seeds; decaying alpha averages over many more returns at
      the end (S&B eq. 2.7: Q-learning converges when sum alpha = inf and
      sum alpha^2 < inf -- a slow decay to a small alpha approximates that).

    See :func:`td_control` for all keyword arguments (alpha, gamma, explorer,
    epsilon, q0, seed, max_steps, snapshot_every, record_trace, callback, ...).

    Example:
        >>> from rlf.envs import corridor
        >>> res = q_learning(corridor(3), 50, alpha=0.5, gamma=0.9, epsilon=0.2, seed=0)
        >>> res.pi[:3].tolist(), round(float(res.q[0].max()), 3)
        ([2, 2, 2], 6.2)
    """
    return td_control(env, n_episodes, "q_learning", **kwargs)


def sarsa(env: Any, n_episodes: int, **kwargs: Any) -> TDResult:
    """SARSA (S&B section 6.4): on-policy TD control, bootstraps on the next action taken.

    See :func:`td_control` for the keyword arguments.

    Example:
        >>> from rlf.envs import corridor
        >>> sarsa(corridor(3), 50, alpha=0.5, gamma=0.9, epsilon=0.1, seed=0).pi[:3].tolist()
        [2, 2, 2]
    """
    return td_control(env, n_episodes, "sarsa", **kwargs)


def expected_sarsa(env: Any, n_episodes: int, **kwargs: Any) -> TDResult:
    """Expected SARSA (S&B section 6.6): bootstraps on the behaviour policy's mean value.

    See :func:`td_control` for the keyword arguments.

    Example:
        >>> from rlf.envs import corridor
        >>> expected_sarsa(corridor(3), 50, alpha=0.5, gamma=0.9, seed=0).pi[:3].tolist()
        [2, 2, 2]
    """
    return td_control(env, n_episodes, "expected_sarsa", **kwargs)
