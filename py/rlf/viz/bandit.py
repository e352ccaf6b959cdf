"""Payload builder for the bandit-arms visual (schema ``rlf.viz.bandit/1``).

>>> p = bandit_payload([3, 1], [0.5, 0.2], ucb_bonus=[0.4, 0.9], regret=[0.0, 0.3, 0.3, 0.3])
>>> p["n_arms"], p["t"], p["curves"]["x"]
(2, 4, [1, 2, 3, 4])
>>> p2 = bandit_payload([2, 2], [0.5, 0.5], posterior={"alpha": [2, 3], "beta": [2, 1]})
>>> p2["posterior"]["family"], p2["posterior"]["mean"]
('beta', [0.5, 0.75])
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from ._common import SCHEMAS, num, nums


def downsample_index(n: int, max_points: int | None) -> np.ndarray:
    """Indices 0..n-1 thinned to at most ``max_points`` (first and last always kept).

    >>> downsample_index(10, 4).tolist()
    [0, 3, 6, 9]
    """
    if max_points is None or n <= max_points:
        return np.arange(n)
    if max_points < 2:
        raise ValueError("max_points must be at least 2")
    return np.unique(np.round(np.linspace(0, n - 1, max_points)).astype(int))


def _beta_pdf(x: np.ndarray, a: float, b: float) -> np.ndarray:
    logb = math.lgamma(a) + math.lgamma(b) - math.lgamma(a + b)
    return np.exp((a - 1) * np.log(x) + (b - 1) * np.log1p(-x) - logb)


def _posterior(posterior, n_arms: int, family: str | None, n_grid: int) -> dict:
    if isinstance(posterior, dict):
        if "alpha" in posterior and "beta" in posterior:
            family, p1, p2 = "beta", posterior["alpha"], posterior["beta"]
        elif "mean" in posterior and "std" in posterior:
            family, p1, p2 = "gaussian", posterior["mean"], posterior["std"]
        else:
            raise ValueError("posterior dict needs keys alpha/beta or mean/std")
    else:
        p1, p2 = posterior
        family = family or "beta"
    p1, p2 = np.asarray(p1, dtype=float), np.asarray(p2, dtype=float)
    if p1.shape != (n_arms,) or p2.shape != (n_arms,):
        raise ValueError(f"posterior parameters must have shape ({n_arms},)")
    if family == "beta":
        if np.any(p1 <= 0) or np.any(p2 <= 0):
            raise ValueError("beta posterior needs alpha > 0 and beta > 0")
        mean = p1 / (p1 + p2)
        std = np.sqrt(p1 * p2 / ((p1 + p2) ** 2 * (p1 + p2 + 1)))
        x = np.linspace(0.0, 1.0, n_grid + 2)[1:-1]
        dens = [_beta_pdf(x, a, b) for a, b in zip(p1, p2)]
        params = {"alpha": nums(p1), "beta": nums(p2)}
    elif family == "gaussian":
        if np.any(p2 <= 0):
            raise ValueError("gaussian posterior needs std > 0")
        mean, std = p1, p2
        x = np.linspace((mean - 4 * std).min(), (mean + 4 * std).max(), n_grid)
        dens = [np.exp(-0.5 * ((x - m) / sd) ** 2) / (sd * math.sqrt(2 * math.pi))
                for m, sd in zip(mean, std)]
        params = {}
    else:
        raise ValueError(f"posterior family must be 'beta' or 'gaussian', got {family!r}")
    return {"family": family, **params, "mean": nums(mean), "std": nums(std),
            "x": nums(x), "density": nums(np.array(dens))}


def bandit_payload(
    counts,
    estimates,
    ucb_bonus=None,
    posterior=None,
    regret=None,
    pct_optimal=None,
    true_means=None,
    arm_names: Sequence[str] | None = None,
    title: str = "Bandit arms",
    interactive: bool = False,
    last_arm: int | None = None,
    ucb_c: float | None = None,
    posterior_family: str | None = None,
    max_points: int | None = 500,
    n_grid: int = 101,
) -> dict:
    """Build a ``rlf.viz.bandit/1`` payload.

    counts / estimates: per arm pull counts N(a) and value estimates Q(a); ucb_bonus: per-arm
    bonus c*sqrt(ln t / N(a)) as computed by the agent; posterior: {"alpha", "beta"} (Beta,
    Bernoulli arms) or {"mean", "std"} (Gaussian) per arm, or a (p1, p2) tuple with
    ``posterior_family``; regret: cumulative regret per step; pct_optimal: % of runs/steps that
    took the optimal arm per step (0..100); true_means: optional q*(a) (marks the optimal arm);
    interactive: the page lets a student pull arms (renderer shows pull buttons).
    Curves longer than ``max_points`` are thinned (their x keeps the true step numbers).
    """
    counts_arr = np.asarray(counts)
    est = np.asarray(estimates, dtype=float)
    n_arms = int(est.shape[0]) if est.ndim == 1 else -1
    if est.ndim != 1 or counts_arr.shape != est.shape:
        raise ValueError(f"counts {counts_arr.shape} and estimates {est.shape} must be (n_arms,)")
    if np.any(counts_arr < 0) or not np.all(np.asarray(counts_arr) == np.round(counts_arr)):
        raise ValueError("counts must be non-negative integers")
    names = [f"arm {a}" for a in range(n_arms)] if arm_names is None else list(arm_names)
    if len(names) != n_arms:
        raise ValueError(f"{len(names)} arm names for {n_arms} arms")
    bonus = None
    if ucb_bonus is not None:
        b = np.asarray(ucb_bonus, dtype=float)
        if b.shape != (n_arms,):
            raise ValueError(f"ucb_bonus must have shape ({n_arms},), got {b.shape}")
        bonus = nums(b)
    means = None
    optimal_arm = None
    if true_means is not None:
        tm = np.asarray(true_means, dtype=float)
        if tm.shape != (n_arms,):
            raise ValueError(f"true_means must have shape ({n_arms},), got {tm.shape}")
        means = nums(tm)
        optimal_arm = int(np.argmax(tm))
    if last_arm is not None and not 0 <= int(last_arm) < n_arms:
        raise ValueError(f"last_arm {last_arm} out of range 0..{n_arms - 1}")

    curves = {"x": [], "regret": None, "pct_optimal": None}
    lengths = {len(c) for c in (regret, pct_optimal) if c is not None}
    if len(lengths) > 1:
        raise ValueError("regret and pct_optimal curves must have the same length")
    if lengths:
        n = lengths.pop()
        idx = downsample_index(n, max_points)
        curves["x"] = [int(i) + 1 for i in idx]
        if regret is not None:
            curves["regret"] = nums(np.asarray(regret, dtype=float)[idx])
        if pct_optimal is not None:
            po = np.asarray(pct_optimal, dtype=float)
            if po.size and (po.min() < 0 or po.max() > 100):
                raise ValueError("pct_optimal must be a percentage in 0..100")
            curves["pct_optimal"] = nums(po[idx])
    return {
        "schema": SCHEMAS["bandit"],
        "title": str(title),
        "n_arms": n_arms,
        "arm_names": [str(n) for n in names],
        "counts": [int(c) for c in counts_arr],
        "t": int(counts_arr.sum()),
        "estimates": nums(est),
        "ucb_bonus": bonus,
        "ucb_c": None if ucb_c is None else num(ucb_c),
        "true_means": means,
        "optimal_arm": optimal_arm,
        "greedy_arm": int(np.argmax(est)),
        "posterior": None if posterior is None else _posterior(posterior, n_arms,
                                                                posterior_family, n_grid),
        "curves": curves,
        "interactive": bool(interactive),
        "last_arm": None if last_arm is None else int(last_arm),
    }
