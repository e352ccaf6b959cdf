"""The long CartPole trainings whose outcomes the lessons state, in one table.

A CPython training of many updates is chaotic in the last bits of its floating point: OpenBLAS
picks a different matrix kernel on each CPU (and numpy its own SIMD loops), so the same seed
takes another path on another machine (PPO_CARTPOLE seed 2 solved at ~100k steps on an Intel
Xeon and at 192k on an AMD EPYC). A test may therefore assert only what holds on every CPU:
statistics over seeds. ``test_training_claims.py`` asserts them; ``measure_training_spread.py``
measures the spread they are chosen from (run it under forced ``OPENBLAS_CORETYPE`` values).

Each claim trains seeds ``0 .. n-1`` with the config's own budget (the step-size schedules
depend on it, so the budget is part of the recipe) and records steps to the threshold (mean of
the last 100 training returns >= 475), or None when the budget ran out first.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable


def _best_mean(returns, window=100) -> float:
    if len(returns) < window:
        return 0.0
    s = sum(returns[:window])
    best = s
    for i in range(window, len(returns)):
        s += returns[i] - returns[i - window]
        best = max(best, s)
    return best / window


@dataclass(frozen=True)
class Claim:
    """One training recipe whose solve statistics a lesson states."""

    name: str
    """Stable id (used in the spread report)."""
    algo: str
    """``rlf.agents.train`` algorithm name."""
    config: Callable[[], Any] | None = None
    """A zero-argument factory of the base config (None: the algorithm's defaults)."""
    overrides: dict = field(default_factory=dict)
    """Fields replaced on the base config."""

    def run(self, seed: int):
        from rlf.agents import train

        cfg = self.config() if self.config else None
        return train(self.algo, cfg, seed=seed, **self.overrides)


def _dqn_cartpole():
    from rlf.agents.dqn import DQN_CARTPOLE

    return DQN_CARTPOLE


def _ppo_cartpole():
    from rlf.agents.ppo import PPO_CARTPOLE

    return PPO_CARTPOLE


CLAIMS = {c.name: c for c in [
    Claim("ppo", "ppo"),
    Claim("ppo-browser", "ppo", _ppo_cartpole),
    Claim("a2c", "a2c"),
    Claim("reinforce", "reinforce"),
    Claim("reinforce-baseline", "reinforce", overrides={"baseline": True, "normalize": False}),
    Claim("dqn-browser", "dqn", _dqn_cartpole),
]}
"""Solve claims: the step at which mean100 first reaches 475 within the config's budget."""

BUG_BUDGET = 15_000
"""Steps of each run that compares the chapter's DQN bugs (lesson 06b)."""

BUG_VARIANTS = {
    "correct": {},
    "online_target": {"bug": "online_target"},
    "no_zero_grad": {"bug": "no_zero_grad"},
    "online_and_through": {"bug": "online_target,grad_through_target"},
    "chapter": {"bug": "chapter", "loss": "mse", "max_grad_norm": None},
}
"""06b's variants: the correct DQN and the chapter's bugs alone and together."""


def run_bug_variant(variant: str, seed: int):
    from rlf.agents import train

    return train("dqn", total_steps=BUG_BUDGET, seed=seed, threshold=None, **BUG_VARIANTS[variant])


def summary(res) -> dict:
    """What the tests and the spread report keep of one run."""
    return {
        "steps_to_475": res.steps_to_threshold,
        "steps": res.steps,
        "best_mean100": round(_best_mean(res.episode_returns), 2),
        "mean_last100": round(res.mean_last(100), 2),
    }


def _k(steps: int) -> str:
    return f"{round(steps / 1000):,}k"


def distinct_runs(rows: list[dict], claim: str) -> list[int | None]:
    """Steps to 475 of every measured run of ``claim``; a seed that two CPU kernels took along
    the very same path (same step count) is one run, not two."""
    seen, out = set(), []
    for r in rows:
        key = (r["seed"], r["steps_to_475"], "pyodide" in r["source"])
        if r["claim"] == claim and key not in seen:
            seen.add(key)
            out.append(r["steps_to_475"])
    return out


def spread_phrase(rows: list[dict], claim: str) -> str:
    """How a lesson quotes a claim's measured spread, e.g. "in 14 measured runs it needed
    68k–134k steps (median 101k)"; the lessons carry this exact text (a test checks it). Runs
    are counted as ``distinct_runs`` counts them."""
    steps = distinct_runs(rows, claim)
    solved = sorted(s for s in steps if s is not None)
    never = len(steps) - len(solved)
    med = solved[len(solved) // 2] if len(solved) % 2 else (solved[len(solved) // 2 - 1] + solved[len(solved) // 2]) // 2
    tail = f", {never} never solved" if never else ""
    return f"in {len(steps)} measured runs it needed {_k(solved[0])}–{_k(solved[-1])} steps (median {_k(med)}{tail})"
