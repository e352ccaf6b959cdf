"""Experience replay: a numpy ring buffer and proportional prioritized replay.

Transitions are rows of one preallocated table ``[s | s' | a | r | terminated]``, so sampling a
mini-batch is a single fancy-indexing operation (each costs several microseconds in Pyodide)
instead of one per field, let alone a Python loop over tuples. ``obs``, ``next_obs``,
``actions``, ``rewards`` and ``terminated`` are views of the table's columns.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Batch", "ReplayBuffer", "SumTree", "PrioritizedReplayBuffer"]


@dataclass
class Batch:
    """A mini-batch of transitions ``(s, a, r, s', terminated)``.

    ``terminated`` is 1.0 only for true terminal states; time-limit truncations are stored as
    0.0 so that the target bootstraps through them.
    """

    obs: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    next_obs: np.ndarray
    terminated: np.ndarray
    indices: np.ndarray
    weights: np.ndarray | None = None


class ReplayBuffer:
    """Fixed-capacity FIFO ring buffer with uniform sampling.

    Example:
        >>> buf = ReplayBuffer(3, obs_dim=1)
        >>> for i in range(5):
        ...     _ = buf.add(np.array([i]), 0, 1.0, np.array([i + 1]), False)
        >>> len(buf), sorted(buf.obs[:, 0].tolist())   # oldest two were overwritten
        (3, [2.0, 3.0, 4.0])
        >>> buf.sample(2, np.random.default_rng(0)).obs.shape
        (2, 1)
    """

    def __init__(self, capacity: int, obs_dim: int, dtype: type = np.float64) -> None:
        self.capacity = capacity
        self.obs_dim = d = obs_dim
        # actions are small integers: exact in the float table, converted back when sampled
        self.table = np.zeros((capacity, 2 * d + 3), dtype)
        self.obs, self.next_obs = self.table[:, :d], self.table[:, d:2 * d]
        self.actions, self.rewards, self.terminated = (self.table[:, 2 * d + k] for k in range(3))
        self.pos = 0
        self.size = 0

    def __len__(self) -> int:
        return self.size

    def add(self, obs, action: int, reward: float, next_obs, terminated: bool) -> int:
        """Store one transition; returns its slot index."""
        i = self.pos
        self.obs[i] = obs
        self.actions[i] = action
        self.rewards[i] = reward
        self.next_obs[i] = next_obs
        self.terminated[i] = float(terminated)
        self.pos = (i + 1) % self.capacity
        self.size = min(self.size + 1, self.capacity)
        return i

    def _gather(self, idx: np.ndarray, weights: np.ndarray | None = None) -> Batch:
        rows, d = self.table[idx], self.obs_dim
        return Batch(
            rows[:, :d], rows[:, 2 * d].astype(np.int64), rows[:, 2 * d + 1], rows[:, d:2 * d],
            rows[:, 2 * d + 2], idx, weights,
        )

    def sample(self, batch_size: int, rng: np.random.Generator) -> Batch:
        """Uniform sample with replacement (as in Mnih et al. 2015)."""
        return self._gather(rng.integers(0, self.size, size=batch_size))


class SumTree:
    """Binary tree whose internal nodes hold the sum of their children (Schaul et al. 2016).

    Leaves live at ``tree[capacity:2*capacity]`` (capacity rounded up to a power of two).
    Sampling and updates walk the ``log2(capacity)`` levels vectorised over the whole batch.

    Example:
        >>> t = SumTree(4); t.update(np.arange(4), np.array([1.0, 0.0, 3.0, 0.0]))
        >>> t.total, t.find(np.array([0.5, 1.5, 3.9])).tolist()
        (4.0, [0, 2, 2])
    """

    def __init__(self, capacity: int) -> None:
        self.capacity = 1 << max(0, int(np.ceil(np.log2(max(capacity, 1)))))
        self.tree = np.zeros(2 * self.capacity)

    @property
    def total(self) -> float:
        return float(self.tree[1])

    def update(self, leaves: np.ndarray, values: np.ndarray) -> None:
        """Set leaf values and refresh their ancestors (duplicate leaves are fine)."""
        tree = self.tree
        if len(leaves) == 1:  # the per-step insert: a scalar walk is ~10x cheaper
            i = int(leaves[0]) + self.capacity
            tree[i] = values[0]
            i //= 2
            while i >= 1:
                tree[i] = tree[2 * i] + tree[2 * i + 1]
                i //= 2
            return
        idx = leaves + self.capacity
        self.tree[idx] = values
        idx = np.unique(idx // 2)
        while idx[0] >= 1:
            self.tree[idx] = self.tree[2 * idx] + self.tree[2 * idx + 1]
            if idx[0] == 1:
                break
            idx = np.unique(idx // 2)

    def find(self, mass: np.ndarray) -> np.ndarray:
        """Leaf index whose cumulative-sum interval contains each ``mass`` value."""
        idx = np.ones(len(mass), dtype=np.int64)
        mass = mass.astype(np.float64).copy()
        while idx[0] < self.capacity:
            left = 2 * idx
            lv = self.tree[left]
            go_right = mass >= lv
            mass = np.where(go_right, mass - lv, mass)
            idx = np.where(go_right, left + 1, left)
        return idx - self.capacity


class PrioritizedReplayBuffer(ReplayBuffer):
    """Proportional prioritized replay (Schaul et al. 2016, "Prioritized Experience Replay").

    ``P(i) = p_i^alpha / sum_k p_k^alpha`` with ``p_i = |delta_i| + eps``; new transitions get
    the current maximum priority so each is replayed at least once. Importance-sampling weights
    ``w_i = (N P(i))^-beta / max_j w_j`` (max over the batch) correct the bias.

    Example:
        >>> buf = PrioritizedReplayBuffer(8, obs_dim=1, alpha=1.0)
        >>> for i in range(4):
        ...     _ = buf.add(np.array([i]), 0, 0.0, np.array([i]), False)
        >>> buf.update_priorities(np.arange(4), np.array([0.0, 0.0, 10.0, 0.0]))
        >>> b = buf.sample(100, np.random.default_rng(0), beta=0.4)
        >>> float(np.mean(b.indices == 2)) > 0.95
        True
    """

    def __init__(
        self, capacity: int, obs_dim: int, *, alpha: float = 0.6, eps: float = 1e-6,
        dtype: type = np.float64,
    ) -> None:
        super().__init__(capacity, obs_dim, dtype)
        self.alpha = alpha
        self.eps = eps
        self.tree = SumTree(capacity)
        self.max_priority = 1.0

    def add(self, obs, action: int, reward: float, next_obs, terminated: bool) -> int:
        i = super().add(obs, action, reward, next_obs, terminated)
        self.tree.update(np.array([i]), np.array([self.max_priority**self.alpha]))
        return i

    def sample(self, batch_size: int, rng: np.random.Generator, beta: float = 0.4) -> Batch:
        """Stratified proportional sample: one draw from each of ``batch_size`` equal segments."""
        total = self.tree.total
        mass = (np.arange(batch_size) + rng.random(batch_size)) * (total / batch_size)
        idx = np.minimum(self.tree.find(mass), self.size - 1)
        p = self.tree.tree[idx + self.tree.capacity] / total
        w = (self.size * np.maximum(p, 1e-12)) ** (-beta)
        return self._gather(idx, w / w.max())

    def update_priorities(self, indices: np.ndarray, td_errors: np.ndarray) -> None:
        """Set ``p_i = |delta_i| + eps`` for the sampled transitions."""
        pr = np.abs(td_errors) + self.eps
        self.max_priority = max(self.max_priority, float(pr.max()))
        self.tree.update(indices, pr**self.alpha)
