"""bench/deep_bench.py cannot flatter the presets: its default seeds are none they were tuned on,
a run on a tuning seed says so, and every row carries the budget a failure counts as."""

from __future__ import annotations

import runpy
from pathlib import Path

from rlf.agents.dqn import DQN_CARTPOLE_TUNING_SEEDS
from rlf.agents.ppo import PPO_CARTPOLE_TUNING_SEEDS

BENCH = runpy.run_path(str(Path(__file__).resolve().parents[2] / "bench" / "deep_bench.py"), run_name="bench")


def test_presets_name_their_tuning_seeds_and_the_default_seeds_avoid_them():
    assert len(DQN_CARTPOLE_TUNING_SEEDS) >= 3 and len(PPO_CARTPOLE_TUNING_SEEDS) >= 3
    seeds = BENCH["held_out_seeds"](10)
    assert len(seeds) == len(set(seeds)) == 10
    for agent in ("dqn", "ppo", "ppo-zoo", "a2c"):
        assert not set(seeds) & set(BENCH["tuning_seeds"](agent)), agent
    # the seeds are fixed, so two runs (and the peers) meet the same ones
    assert seeds == BENCH["held_out_seeds"](10) and BENCH["held_out_seeds"](3) == seeds[:3]


def test_rows_mark_tuning_seeds_and_carry_the_budget():
    rows = BENCH["run_benchmarks"](agents=["dqn"], seeds=[0, 100], budget=300, verbose=False)
    assert [(r["seed"], r["tuning_seed"]) for r in rows] == [(0, True), (100, False)]
    for r in rows:  # unsolved in 300 steps: no crossing, the budget is what it counts as
        assert r["steps_to_475"] is None and r["final_mean100"] is None
        assert r["budget"] == 300 and r["total_steps"] == 300


def test_after_crossing_reports_a_fall_back_below_475():
    final, lowest = BENCH["_after_crossing"]([400.0] * 100 + [500.0] * 100 + [300.0] * 30)
    assert lowest < 475 and final < 475
    assert BENCH["_after_crossing"]([500.0] * 120) == (500.0, 500.0)
