"""Benchmark: steps and seconds for each deep-RL agent to solve CartPole-v1 (not a test).

"Solved" = the mean of the last 100 *training* episode returns reaches 475. Prints one JSON
line per (agent, seed):
``{"agent", "seed", "steps_to_475", "seconds_to_475", "total_steps", "seconds"}``.

Runs unchanged in Pyodide: import it and call :func:`run_benchmarks` (no threads, no files)::

    from deep_bench import run_benchmarks
    rows = run_benchmarks(agents=["ppo"], seeds=[0])

CLI: ``python bench/deep_bench.py [--agents ppo,a2c] [--seeds 0,1,2] [--budget N]``
(set ``OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1`` for comparable timings).
"""

from __future__ import annotations

import json
import sys
from dataclasses import replace
from pathlib import Path
from typing import Any

try:
    import rlf  # noqa: F401
except ImportError:  # running from a checkout without installing the package
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "py"))

from rlf.agents import ALGORITHMS, train  # noqa: E402
from rlf.agents.dqn import DQN_CARTPOLE  # noqa: E402
from rlf.agents.ppo import PPO_CARTPOLE, PPOConfig  # noqa: E402

PRESETS = {"dqn": ("dqn", DQN_CARTPOLE), "ppo": ("ppo", PPO_CARTPOLE), "ppo-zoo": ("ppo", PPOConfig())}
"""Bench names -> (algorithm, config) where the class defaults are not what is measured:
the CartPole presets, and ``ppo-zoo`` = the Zoo's settings unchanged (two hidden layers)."""

DEFAULT_AGENTS = ["ppo", "a2c", "reinforce", "dqn"]


def _best_mean100(returns: list[float]) -> float | None:
    """Highest mean of 100 consecutive training returns (how close an unsolved run came).

    >>> _best_mean100([400.0] * 100 + [500.0] * 100)
    500.0
    """
    if len(returns) < 100:
        return None
    c = [0.0]
    for r in returns:
        c.append(c[-1] + r)
    return round(max(c[i + 100] - c[i] for i in range(len(returns) - 99)) / 100, 1)


def run_benchmarks(
    agents: list[str] | None = None,
    seeds: list[int] | None = None,
    budget: int | None = None,
    verbose: bool = True,
) -> list[dict[str, Any]]:
    """Train each agent on each seed until mean100 >= 475 or its step budget.

    Args:
        agents: names from ``rlf.agents.ALGORITHMS`` or :data:`PRESETS` (default: all four).
        seeds: seeds to run (default ``[0, 1, 2]``).
        budget: override every agent's ``total_steps`` (default: the config's own budget).
        verbose: print each row as a JSON line as soon as it is measured.

    Returns:
        One dict per run.
    """
    rows = []
    for name in agents or DEFAULT_AGENTS:
        algo, preset = PRESETS.get(name, (name, None))
        if algo not in ALGORITHMS:
            raise ValueError(f"unknown agent {name!r}: one of {sorted(set(ALGORITHMS) | set(PRESETS))}")
        for seed in seeds if seeds is not None else [0, 1, 2]:
            cfg = replace(preset or ALGORITHMS[algo][0](), seed=seed)
            if budget is not None:
                cfg = replace(cfg, total_steps=budget)
            res = train(algo, cfg)
            row = {
                "agent": name,
                "seed": seed,
                "steps_to_475": res.steps_to_threshold,
                "seconds_to_475": None if res.seconds_to_threshold is None else round(res.seconds_to_threshold, 2),
                "total_steps": res.steps,
                "seconds": round(res.wall_time, 2),
                "best_mean100": _best_mean100(res.episode_returns),
            }
            rows.append(row)
            if verbose:
                print(json.dumps(row), flush=True)
    return rows


def main(argv: list[str] | None = None) -> None:
    import argparse

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--agents", default=",".join(DEFAULT_AGENTS))
    p.add_argument("--seeds", default="0,1,2")
    p.add_argument("--budget", type=int, default=None)
    a = p.parse_args(argv)
    run_benchmarks(a.agents.split(","), [int(s) for s in a.seeds.split(",")], a.budget)


if __name__ == "__main__":
    main()
