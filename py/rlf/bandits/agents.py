"""Multi-armed bandit agents, vectorised over independent runs (S&B 2nd ed., chapter 2).

Every agent keeps one row of statistics per run, so ``select()`` returns an
(n_runs,) array of arms and ``update(arms, rewards)`` takes (n_runs,) arrays.  With
``n_runs=1`` they are ordinary single bandit agents.  Lifecycle::

    agent = UCB1()
    agent.reset(k=5, n_runs=1000, rng=np.random.default_rng(0))
    for t in range(T):
        arms = agent.select()
        agent.update(arms, testbed.pull(arms))

Ties between equally good arms are broken uniformly at random (with the agent's
own Generator), as S&B recommend in section 2.2.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "UCB1",
    "BanditAgent",
    "BoltzmannBandit",
    "EpsilonGreedyBandit",
    "ThompsonBernoulli",
    "ThompsonGaussian",
]


def _argmax_random_ties(x: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Row-wise argmax, choosing uniformly among tied maxima."""
    is_max = x >= x.max(axis=1, keepdims=True)
    return np.argmax(is_max * rng.random(x.shape), axis=1)


class BanditAgent:
    """Base class: sample-average action values Q and pull counts N per run.

    Attributes:
        q: (n_runs, k) current action-value estimates.
        n: (n_runs, k) pull counts.
        t: number of completed rounds.
    """

    name = "agent"

    def reset(self, k: int, n_runs: int = 1, rng: np.random.Generator | None = None) -> None:
        """Forget everything; prepare for ``n_runs`` problems with ``k`` arms."""
        self.k, self.n_runs = int(k), int(n_runs)
        self.rng = rng if rng is not None else np.random.default_rng()
        self.q = np.zeros((self.n_runs, self.k))
        self.n = np.zeros((self.n_runs, self.k))
        self.t = 0
        self._rows = np.arange(self.n_runs)

    def select(self) -> np.ndarray:  # pragma: no cover - abstract
        """(n_runs,) arms to pull this round."""
        raise NotImplementedError

    def update(self, arms: np.ndarray, rewards: np.ndarray) -> None:
        """Incremental sample average ``Q += (R - Q) / N`` (S&B eq. 2.3)."""
        rows = self._rows
        self.n[rows, arms] += 1
        self.q[rows, arms] += (rewards - self.q[rows, arms]) / self.n[rows, arms]
        self.t += 1


class EpsilonGreedyBandit(BanditAgent):
    """Epsilon-greedy with sample averages or a constant step size (S&B 2.2-2.6).

    Args:
        epsilon: exploration probability.
        alpha: constant step size (for drifting bandits, S&B 2.5); None = sample average.
        q0: initial estimate (large values give "optimistic" exploration, S&B 2.6).

    Example:
        >>> agent = EpsilonGreedyBandit(epsilon=0.0, q0=5.0)
        >>> agent.reset(k=3, n_runs=2, rng=np.random.default_rng(0))
        >>> agent.update(np.array([0, 1]), np.array([1.0, 1.0])); agent.q.tolist()
        [[1.0, 5.0, 5.0], [5.0, 1.0, 5.0]]
    """

    def __init__(self, epsilon: float = 0.1, alpha: float | None = None, q0: float = 0.0):
        self.epsilon, self.alpha, self.q0 = float(epsilon), alpha, float(q0)
        self.name = f"eps-greedy(eps={epsilon:g}" + (
            ")" if alpha is None else f", alpha={alpha:g})"
        )

    def reset(self, k: int, n_runs: int = 1, rng: np.random.Generator | None = None) -> None:
        super().reset(k, n_runs, rng)
        self.q[:] = self.q0

    def select(self) -> np.ndarray:
        greedy = _argmax_random_ties(self.q, self.rng)
        explore = self.rng.random(self.n_runs) < self.epsilon
        random_arms = self.rng.integers(0, self.k, self.n_runs)
        return np.where(explore, random_arms, greedy)

    def update(self, arms: np.ndarray, rewards: np.ndarray) -> None:
        if self.alpha is None:
            super().update(arms, rewards)
            return
        rows = self._rows
        self.n[rows, arms] += 1
        self.q[rows, arms] += self.alpha * (rewards - self.q[rows, arms])
        self.t += 1


class UCB1(BanditAgent):
    """Upper confidence bound ``Q(a) + c * sqrt(ln t / N(a))`` (Auer et al. 2002; S&B 2.7).

    Each arm is pulled once first.  ``c = sqrt(2)`` is Auer's UCB1 (logarithmic regret
    for rewards in [0, 1]); S&B's Figure 2.4 uses ``c = 2`` on Gaussian arms.

    Args:
        c: exploration constant.

    Example:
        >>> agent = UCB1()
        >>> agent.reset(k=3, rng=np.random.default_rng(0))
        >>> agent.update(np.array([0]), np.array([1.0]))
        >>> agent.update(np.array([1]), np.array([0.0]))
        >>> agent.select().tolist()  # the untried arm comes first
        [2]
    """

    def __init__(self, c: float = math.sqrt(2.0)):
        self.c = float(c)
        self.name = f"UCB1(c={c:.3g})"

    def select(self) -> np.ndarray:
        t = self.t + 1
        with np.errstate(divide="ignore", invalid="ignore"):
            bonus = self.c * np.sqrt(math.log(t) / self.n)
        scores = np.where(self.n == 0, np.inf, self.q + bonus)
        return _argmax_random_ties(scores, self.rng)


class BoltzmannBandit(BanditAgent):
    """Softmax over sample-average estimates, ``P(a) ~ exp(Q(a) / tau)`` (chapter 19.7).

    Args:
        tau: temperature (> 0); small = greedy, large = uniform.

    Example:
        >>> agent = BoltzmannBandit(tau=1e-3)
        >>> agent.reset(k=3, n_runs=4, rng=np.random.default_rng(0))
        >>> agent.q[:, 2] = 1.0; agent.select().tolist()
        [2, 2, 2, 2]
    """

    def __init__(self, tau: float = 0.1):
        self.tau = float(tau)
        self.name = f"Boltzmann(tau={tau:g})"

    def select(self) -> np.ndarray:
        z = (self.q - self.q.max(axis=1, keepdims=True)) / self.tau
        p = np.exp(z)
        cum = np.cumsum(p, axis=1)
        u = self.rng.random((self.n_runs, 1)) * cum[:, -1:]
        return np.minimum((cum <= u).sum(axis=1), self.k - 1)


class ThompsonBernoulli(BanditAgent):
    """Thompson sampling with Beta(a, b) posteriors for 0/1 rewards (Thompson 1933).

    Each round: draw p_a ~ Beta(a0 + successes, b0 + failures) per arm, pull the argmax.

    Args:
        a0: prior successes (1 = uniform prior).
        b0: prior failures.

    Example:
        >>> agent = ThompsonBernoulli()
        >>> agent.reset(k=2, n_runs=3, rng=np.random.default_rng(0))
        >>> for _ in range(50): agent.update(np.array([1, 1, 1]), np.ones(3))
        >>> agent.select().tolist()
        [1, 1, 1]
    """

    def __init__(self, a0: float = 1.0, b0: float = 1.0):
        self.a0, self.b0 = float(a0), float(b0)
        self.name = "Thompson(Beta)"

    def reset(self, k: int, n_runs: int = 1, rng: np.random.Generator | None = None) -> None:
        super().reset(k, n_runs, rng)
        self.successes = np.zeros((self.n_runs, self.k))

    def select(self) -> np.ndarray:
        theta = self.rng.beta(self.a0 + self.successes, self.b0 + self.n - self.successes)
        return _argmax_random_ties(theta, self.rng)

    def update(self, arms: np.ndarray, rewards: np.ndarray) -> None:
        self.successes[self._rows, arms] += rewards
        super().update(arms, rewards)


class ThompsonGaussian(BanditAgent):
    """Thompson sampling for Gaussian rewards with known noise variance.

    Prior mu_a ~ N(prior_mean, prior_var); after n pulls with reward sum s the
    posterior is Normal with precision ``1/prior_var + n/noise_var`` and mean
    ``(prior_mean/prior_var + s/noise_var) / precision``.

    Args:
        prior_mean: prior mean of every arm (0 matches the 10-armed testbed).
        prior_var: prior variance (1 matches the testbed).
        noise_var: reward noise variance (1 on the testbed).

    Example:
        >>> agent = ThompsonGaussian()
        >>> agent.reset(k=2, n_runs=2, rng=np.random.default_rng(0))
        >>> for _ in range(100): agent.update(np.array([0, 0]), np.array([3.0, 3.0]))
        >>> agent.select().tolist()
        [0, 0]
    """

    def __init__(self, prior_mean: float = 0.0, prior_var: float = 1.0, noise_var: float = 1.0):
        self.prior_mean, self.prior_var, self.noise_var = prior_mean, prior_var, noise_var
        self.name = "Thompson(Gaussian)"

    def reset(self, k: int, n_runs: int = 1, rng: np.random.Generator | None = None) -> None:
        super().reset(k, n_runs, rng)
        self.sums = np.zeros((self.n_runs, self.k))

    def posterior(self) -> tuple[np.ndarray, np.ndarray]:
        """(mean, std) of the posterior of every arm, each (n_runs, k)."""
        precision = 1.0 / self.prior_var + self.n / self.noise_var
        mean = (self.prior_mean / self.prior_var + self.sums / self.noise_var) / precision
        return mean, 1.0 / np.sqrt(precision)

    def select(self) -> np.ndarray:
        mean, std = self.posterior()
        return _argmax_random_ties(mean + std * self.rng.standard_normal(mean.shape), self.rng)

    def update(self, arms: np.ndarray, rewards: np.ndarray) -> None:
        self.sums[self._rows, arms] += rewards
        super().update(arms, rewards)
