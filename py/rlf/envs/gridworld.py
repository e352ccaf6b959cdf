"""A configurable grid world with the Gymnasium API and a FrozenLake-style model ``P``.

The grid is given as a list of strings, one character per cell::

    S  start cell (exactly one)          .  free cell
    #  wall (cannot be entered)          G  goal: reward ``goal_reward``, episode ends
    H  hole: reward ``hole_reward``, ends  X  penalty cell: reward ``penalty_reward``, goes on

States are numbered row-major, ``s = row * ncol + col`` (as in FrozenLake), so wall
cells keep their index but are unreachable.  Rewards are paid on *entering* a cell:
moving into G pays ``goal_reward``, into H ``hole_reward``, into X ``penalty_reward``
and into any other cell (or bumping into a wall / the border and staying put)
``step_cost``.  ``cell_rewards`` overrides the entry reward of chosen cells.

With ``slip > 0`` the agent moves in the intended direction with probability
``1 - slip`` and in each of the two perpendicular directions with ``slip / 2``
(the FrozenLake convention, Sutton & Barto 2nd ed. section 3.1 on stochastic MDPs).

Presets reproduce the small MDPs of the course chapter: :func:`two_by_two`,
:func:`five_by_five`, :func:`three_state_chain`, :func:`b2_path` and :func:`corridor`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces

__all__ = [
    "DIRECTIONS",
    "GridWorld",
    "b2_path",
    "corridor",
    "five_by_five",
    "three_state_chain",
    "two_by_two",
]

# (d_row, d_col) of every move the grid understands.
DIRECTIONS: dict[str, tuple[int, int]] = {
    "left": (0, -1),
    "down": (1, 0),
    "right": (0, 1),
    "up": (-1, 0),
    "stay": (0, 0),
}
# Perpendicular directions, used for slipping.
_PERPENDICULAR = {
    "left": ("down", "up"),
    "right": ("up", "down"),
    "up": ("left", "right"),
    "down": ("right", "left"),
    "stay": ("stay", "stay"),
}
_ARROWS = {"left": "<", "down": "v", "right": ">", "up": "^", "stay": "o"}


class GridWorld(gym.Env):
    """A small grid MDP (Sutton & Barto 2nd ed., Example 3.5 style) as a Gymnasium env.

    Args:
        layout: rows of the grid using the characters ``S . # G H X``.
        actions: names of the actions, in action-index order (default: FrozenLake's
            ``("left", "down", "right", "up")``).
        step_cost: reward for entering an ordinary cell or bumping into a wall.
        goal_reward: reward for entering a ``G`` cell (episode terminates).
        hole_reward: reward for entering an ``H`` cell (episode terminates).
        penalty_reward: reward for entering an ``X`` cell (episode continues).
        cell_rewards: optional ``{(row, col): reward}`` entry-reward overrides.
        slip: probability of slipping to a perpendicular direction.
        max_episode_steps: truncate after this many steps (None: never).
        render_mode: ``None`` or ``"ansi"``.

    Example:
        >>> env = GridWorld(["S.", ".G"], step_cost=-0.1)
        >>> env.reset(seed=0)
        (0, {'prob': 1.0})
        >>> env.step(2)[:4]   # move right
        (1, -0.1, False, False)
        >>> env.step(1)[:4]   # move down, into the goal
        (3, 1.0, True, False)
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["ansi"], "render_fps": 4}

    def __init__(
        self,
        layout: Sequence[str],
        actions: Sequence[str] = ("left", "down", "right", "up"),
        step_cost: float = 0.0,
        goal_reward: float = 1.0,
        hole_reward: float = -1.0,
        penalty_reward: float = -1.0,
        cell_rewards: Mapping[tuple[int, int], float] | None = None,
        slip: float = 0.0,
        max_episode_steps: int | None = None,
        render_mode: str | None = None,
    ) -> None:
        rows = [str(r) for r in layout]
        if not rows or any(len(r) != len(rows[0]) for r in rows):
            raise ValueError("layout must be a non-empty list of equal-length strings")
        bad = set("".join(rows)) - set("S.#GHX")
        if bad:
            raise ValueError(f"unknown layout characters {sorted(bad)}")
        if "".join(rows).count("S") != 1:
            raise ValueError("layout needs exactly one start cell 'S'")
        if not 0.0 <= slip <= 1.0:
            raise ValueError("slip must be in [0, 1]")
        for name in actions:
            if name not in DIRECTIONS:
                raise ValueError(f"unknown action {name!r}; choose from {list(DIRECTIONS)}")
        if render_mode not in (None, "ansi"):
            raise ValueError("render_mode must be None or 'ansi'")

        self.layout = tuple(rows)
        self.nrow, self.ncol = len(rows), len(rows[0])
        self.action_names = tuple(actions)
        self.step_cost = float(step_cost)
        self.goal_reward = float(goal_reward)
        self.hole_reward = float(hole_reward)
        self.penalty_reward = float(penalty_reward)
        self.cell_rewards = {tuple(k): float(v) for k, v in (cell_rewards or {}).items()}
        self.slip = float(slip)
        self.max_episode_steps = max_episode_steps
        self.render_mode = render_mode

        nS, nA = self.nrow * self.ncol, len(self.action_names)
        self.observation_space = spaces.Discrete(nS)
        self.action_space = spaces.Discrete(nA)
        flat = "".join(rows)
        self.start_state = flat.index("S")
        self.initial_state_distrib = np.zeros(nS)
        self.initial_state_distrib[self.start_state] = 1.0
        self.P: dict[int, dict[int, list[tuple[float, int, float, bool]]]] = {
            s: {a: self._outcomes(s, a) for a in range(nA)} for s in range(nS)
        }
        self.s = self.start_state
        self.lastaction: int | None = None
        self._elapsed = 0

    # ── model construction ────────────────────────────────────────────────
    def cell(self, s: int) -> str:
        """The layout character of state ``s``."""
        return self.layout[s // self.ncol][s % self.ncol]

    def _move(self, s: int, direction: str) -> int:
        row, col = divmod(s, self.ncol)
        dr, dc = DIRECTIONS[direction]
        r2, c2 = row + dr, col + dc
        if not (0 <= r2 < self.nrow and 0 <= c2 < self.ncol) or self.layout[r2][c2] == "#":
            return s  # bumped into the border or a wall: stay put
        return r2 * self.ncol + c2

    def _entry(self, s: int, s2: int) -> tuple[float, bool]:
        """Reward and termination flag for the move s -> s2."""
        ch = self.cell(s2)
        terminated = ch in "GH"
        if s2 == s:
            reward = self.step_cost
        elif divmod(s2, self.ncol) in self.cell_rewards:
            reward = self.cell_rewards[divmod(s2, self.ncol)]
        elif ch == "G":
            reward = self.goal_reward
        elif ch == "H":
            reward = self.hole_reward
        elif ch == "X":
            reward = self.penalty_reward
        else:
            reward = self.step_cost
        return reward, terminated

    def _outcomes(self, s: int, a: int) -> list[tuple[float, int, float, bool]]:
        if self.cell(s) in "GH#":
            return [(1.0, s, 0.0, True)]  # absorbing: never reached in an episode
        name = self.action_names[a]
        if self.slip > 0 and name != "stay":
            side1, side2 = _PERPENDICULAR[name]
            moves = [(1.0 - self.slip, name), (self.slip / 2, side1), (self.slip / 2, side2)]
        else:
            moves = [(1.0, name)]
        merged: dict[int, float] = {}
        for p, direction in moves:
            if p > 0:
                s2 = self._move(s, direction)
                merged[s2] = merged.get(s2, 0.0) + p
        return [(p, s2, *self._entry(s, s2)) for s2, p in merged.items()]

    # ── Gymnasium API ─────────────────────────────────────────────────────
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[int, dict[str, Any]]:
        super().reset(seed=seed)
        self.s = self.start_state
        self.lastaction = None
        self._elapsed = 0
        return int(self.s), {"prob": 1.0}

    def step(self, action: int) -> tuple[int, float, bool, bool, dict[str, Any]]:
        outcomes = self.P[self.s][int(action)]
        if len(outcomes) == 1:
            i = 0
        else:
            u = self.np_random.random()
            acc, i = 0.0, len(outcomes) - 1
            for j, (p, *_rest) in enumerate(outcomes):
                acc += p
                if u < acc:
                    i = j
                    break
        p, s2, reward, terminated = outcomes[i]
        self.s, self.lastaction = s2, int(action)
        self._elapsed += 1
        # Same rule as gymnasium's TimeLimit wrapper: truncated once the budget is used,
        # even if this very step also terminated.
        truncated = self.max_episode_steps is not None and self._elapsed >= self.max_episode_steps
        return int(s2), float(reward), bool(terminated), bool(truncated), {"prob": p}

    def render(self) -> str | None:
        """ASCII picture of the grid with the agent as ``@`` (``render_mode="ansi"``)."""
        if self.render_mode is None:
            gym.logger.warn("GridWorld.render() called without render_mode='ansi'")
            return None
        return self.to_ascii()

    # ── ASCII rendering helpers (also handy without a render_mode) ───────
    def to_ascii(self, agent: int | None = None) -> str:
        """The grid as text, with the agent drawn as ``@``.

        Example:
            >>> print(two_by_two().to_ascii())
            @.
            HG
        """
        agent = self.s if agent is None else agent
        lines = []
        for row in range(self.nrow):
            chars = []
            for col in range(self.ncol):
                s = row * self.ncol + col
                chars.append("@" if s == agent else self.layout[row][col])
            lines.append("".join(chars))
        return "\n".join(lines)

    def policy_ascii(self, pi: Sequence[int] | np.ndarray) -> str:
        """Draw a deterministic policy as arrows (walls ``#``, goals ``G``, holes ``H``).

        Example:
            >>> corridor(3).policy_ascii([2, 2, 2, 0])
            '>>>G'
        """
        pi = np.asarray(pi)
        if pi.ndim == 2:
            pi = pi.argmax(axis=1)
        lines = []
        for row in range(self.nrow):
            chars = []
            for col in range(self.ncol):
                s = row * self.ncol + col
                ch = self.layout[row][col]
                chars.append(ch if ch in "#GH" else _ARROWS[self.action_names[int(pi[s])]])
            lines.append("".join(chars))
        return "\n".join(lines)


# ── Presets from the course chapter ──────────────────────────────────────────
def two_by_two() -> GridWorld:
    """Worked Example 1 of the chapter: the 2x2 grid ``S . / H G``.

    Actions ``0 = right, 1 = down``; entering G pays +1 and entering the hole H pays
    -1 (both end the episode), every other move costs -0.04 (bumping into the
    border included).  The chapter uses gamma = 0.9 and alpha = 0.5.

    Example:
        >>> env = two_by_two()
        >>> env.P[0][0], env.P[1][1], env.P[0][1]
        ([(1.0, 1, -0.04, False)], [(1.0, 3, 1.0, True)], [(1.0, 2, -1.0, True)])
    """
    return GridWorld(
        ["S.", "HG"],
        actions=("right", "down"),
        step_cost=-0.04,
        goal_reward=1.0,
        hole_reward=-1.0,
    )


def five_by_five(slip: float = 0.0, max_episode_steps: int | None = 100) -> GridWorld:
    """The 5x5 robot grid of the chapter's exercises (GATE-style question, coding C4).

    Four actions (left, down, right, up); +10 on entering the goal, -5 on entering an
    obstacle cell X (the robot can stand there, it just hurts), -1 for every other
    step; two walls ``#``.  The chapter fixes the rewards and gamma = 0.9 but not the
    exact layout; this one is ours::

        S . . . .
        . # . X .
        . # . . .
        . X . # .
        . . . . G

    Example:
        >>> print(five_by_five().to_ascii())
        @....
        .#.X.
        .#...
        .X.#.
        ....G
    """
    return GridWorld(
        ["S....", ".#.X.", ".#...", ".X.#.", "....G"],
        step_cost=-1.0,
        goal_reward=10.0,
        penalty_reward=-5.0,
        slip=slip,
        max_episode_steps=max_episode_steps,
    )


def three_state_chain() -> GridWorld:
    """The 3-state MDP of exercise B1: s1 -a1-> s2 (+5), s2 -a1-> s3 (+10), s3 terminal.

    States 0, 1, 2 stand for s1, s2, s3.  The chapter does not define action a2;
    here it means "stay where you are" for reward 0.  With gamma = 0.5 the optimal
    values are V*(s1) = 5 + 0.5 * 10 = 10 and V*(s2) = 10.

    Example:
        >>> env = three_state_chain()
        >>> env.P[0][0], env.P[1][0], env.P[0][1]
        ([(1.0, 1, 5.0, False)], [(1.0, 2, 10.0, True)], [(1.0, 0, 0.0, False)])
    """
    return GridWorld(
        ["S.G"],
        actions=("right", "stay"),
        step_cost=0.0,
        goal_reward=10.0,
        cell_rewards={(0, 1): 5.0},
    )


def b2_path() -> GridWorld:
    """The path A -right-> B -down-> C -right-> GOAL of exercise B2, as a 2x3 grid.

    Layout ``A B # / # C G`` (A is the start), rewards 0 except +1 on reaching GOAL.
    States: A = 0, B = 1, C = 4, GOAL = 5; actions are FrozenLake's (0 left, 1 down,
    2 right, 3 up).

    Example:
        >>> env = b2_path()
        >>> [env.P[0][2][0][1], env.P[1][1][0][1], env.P[4][2][0][1:]]
        [1, 4, (5, 1.0, True)]
    """
    return GridWorld(["S.#", "#.G"], step_cost=0.0, goal_reward=1.0)


def corridor(
    k: int, step_cost: float = -1.0, goal_reward: float = 10.0, slip: float = 0.0
) -> GridWorld:
    """A 1 x (k+1) corridor with the start k moves to the left of the goal.

    Actions are FrozenLake's (0 left, 1 down, 2 right, 3 up); down/up bump into the
    border.  Each move costs ``step_cost`` except the move *into* the goal, which pays
    ``goal_reward``.  So with a deterministic corridor the optimal value of the
    start is ``sum_{t<k-1} gamma^t * step_cost + gamma^(k-1) * goal_reward``.

    Example:
        >>> print(corridor(3).to_ascii())
        @..G
    """
    if k < 1:
        raise ValueError("k must be >= 1")
    return GridWorld(
        ["S" + "." * (k - 1) + "G"], step_cost=step_cost, goal_reward=goal_reward, slip=slip
    )
