"""Benchmark: steps and seconds for each deep-RL agent to solve CartPole-v1 (not a test).

"Solved" = the mean of the last 100 *training* episode returns reaches 475. Prints one JSON
line per (agent, seed):
``{"agent", "seed", "steps_to_475", "seconds_to_475", "total_steps", "seconds", "budget",
"tuning_seed", "best_mean100", "final_mean100", "min_mean100_after"}``.

Honest by default: every preset names the seeds it was tuned on
(``rlf.agents.dqn.DQN_CARTPOLE_TUNING_SEEDS``, ...), and the default seeds are
:func:`held_out_seeds` -- none of them. A run on a tuning seed is marked ``tuning_seed: true``
(the summary keeps such rows out of medians and ratios). After reaching 475 a run trains
``hold`` more episodes so the row says whether the mean stays there (``final_mean100``,
``min_mean100_after``) rather than only touching it; the seconds are those to the crossing.

Runs unchanged in Pyodide: import it and call :func:`run_benchmarks` (no threads, no files)::

    from deep_bench import run_benchmarks
    rows = run_benchmarks(agents=["ppo"], seeds=[100])

CLI: ``python bench/deep_bench.py [--agents ppo,a2c] [--seeds 100,101] [--budget N] [--hold 20]``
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
from rlf.agents.dqn import DQN_CARTPOLE, DQN_CARTPOLE_TUNING_SEEDS  # noqa: E402
from rlf.agents.ppo import PPO_CARTPOLE, PPO_CARTPOLE_TUNING_SEEDS, PPOConfig  # noqa: E402

PRESETS = {"dqn": ("dqn", DQN_CARTPOLE), "ppo": ("ppo", PPO_CARTPOLE), "ppo-zoo": ("ppo", PPOConfig())}
"""Bench names -> (algorithm, config) where the class defaults are not what is measured:
the CartPole presets, and ``ppo-zoo`` = the Zoo's settings unchanged (two hidden layers)."""

TUNING_SEEDS: dict[str, tuple[int, ...]] = {
    "dqn": DQN_CARTPOLE_TUNING_SEEDS,
    "ppo": PPO_CARTPOLE_TUNING_SEEDS,
    "ppo-zoo": PPO_CARTPOLE_TUNING_SEEDS,  # the zoo's values were checked on the same seeds
}
"""Seeds each bench agent's settings were chosen on. Agents not listed (the class defaults of
a2c, reinforce) count seeds 0-5 as tuning seeds too: their docstrings report those."""

DEFAULT_TUNING_SEEDS = (0, 1, 2, 3, 4, 5)
HELD_OUT_FROM = 100
DEFAULT_AGENTS = ["ppo", "a2c", "reinforce", "dqn"]


def tuning_seeds(agent: str) -> tuple[int, ...]:
    """The seeds ``agent``'s settings were tuned on.

    >>> tuning_seeds("dqn") == DQN_CARTPOLE_TUNING_SEEDS
    True
    """
    return TUNING_SEEDS.get(agent, DEFAULT_TUNING_SEEDS)


def held_out_seeds(n: int = 10, agents: list[str] | None = None) -> list[int]:
    """``n`` seeds from 100 upward that are a tuning seed of none of ``agents`` (default: all).

    >>> held_out_seeds(3)
    [100, 101, 102]
    """
    used = {s for a in (agents or list(TUNING_SEEDS)) for s in tuning_seeds(a)}
    out, s = [], HELD_OUT_FROM
    while len(out) < n:
        if s not in used:
            out.append(s)
        s += 1
    return out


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


def _after_crossing(returns: list[float], threshold: float = 475.0) -> tuple[float | None, float | None]:
    """``(final, lowest)`` mean of 100 returns from the first crossing of ``threshold`` on.

    >>> _after_crossing([400.0] * 100 + [500.0] * 100 + [480.0] * 10)
    (498.0, 475.0)
    >>> _after_crossing([400.0] * 100)
    (None, None)
    """
    means = [sum(returns[i - 100:i]) / 100 for i in range(100, len(returns) + 1)]
    first = next((i for i, m in enumerate(means) if m >= threshold), None)
    if first is None:
        return None, None
    return round(means[-1], 1), round(min(means[first:]), 1)


def run_benchmarks(
    agents: list[str] | None = None,
    seeds: list[int] | None = None,
    budget: int | None = None,
    verbose: bool = True,
    hold: int = 20,
) -> list[dict[str, Any]]:
    """Train each agent on each seed until mean100 >= 475 (then ``hold`` episodes more) or its budget.

    Args:
        agents: names from ``rlf.agents.ALGORITHMS`` or :data:`PRESETS` (default: all four).
        seeds: seeds to run (default :func:`held_out_seeds` ``(10)``: none a tuning seed).
        budget: override every agent's ``total_steps`` (default: the config's own budget).
        verbose: print each row as a JSON line as soon as it is measured.
        hold: episodes to keep training after the crossing (0: stop at it), so that the row
            shows whether the mean stays >= 475; the budget still ends every run.

    Returns:
        One dict per run.
    """
    rows = []
    for name in agents or DEFAULT_AGENTS:
        algo, preset = PRESETS.get(name, (name, None))
        if algo not in ALGORITHMS:
            raise ValueError(f"unknown agent {name!r}: one of {sorted(set(ALGORITHMS) | set(PRESETS))}")
        for seed in seeds if seeds is not None else held_out_seeds(10):
            cfg = replace(preset or ALGORITHMS[algo][0](), seed=seed)
            if budget is not None:
                cfg = replace(cfg, total_steps=budget)
            callback = None
            if hold > 0:
                cfg = replace(cfg, stop_at_threshold=False)
                crossed: list[int] = []

                def callback(info: dict[str, Any], crossed: list[int] = crossed, threshold: float = cfg.threshold) -> bool:
                    if not crossed and info["episode"] >= 100 and info["mean100"] >= threshold:
                        crossed.append(info["episode"])
                    return bool(crossed) and info["episode"] >= crossed[0] + hold
            res = train(algo, cfg, callback=callback)
            final, lowest = _after_crossing(res.episode_returns, cfg.threshold)
            row = {
                "agent": name,
                "seed": seed,
                "steps_to_475": res.steps_to_threshold,
                "seconds_to_475": None if res.seconds_to_threshold is None else round(res.seconds_to_threshold, 2),
                "total_steps": res.steps,
                "seconds": round(res.wall_time, 2),
                "budget": cfg.total_steps,
                "tuning_seed": seed in tuning_seeds(name),
                "best_mean100": _best_mean100(res.episode_returns),
                "final_mean100": final,
                "min_mean100_after": lowest,
            }
            rows.append(row)
            if verbose:
                print(json.dumps(row), flush=True)
    return rows


def main(argv: list[str] | None = None) -> None:
    import argparse

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--agents", default=",".join(DEFAULT_AGENTS))
    p.add_argument("--seeds", default=None, help="comma-separated (default: 10 held-out seeds)")
    p.add_argument("--budget", type=int, default=None)
    p.add_argument("--hold", type=int, default=20)
    a = p.parse_args(argv)
    seeds = None if a.seeds is None else [int(s) for s in a.seeds.split(",")]
    run_benchmarks(a.agents.split(","), seeds, a.budget, hold=a.hold)


if __name__ == "__main__":
    main()
