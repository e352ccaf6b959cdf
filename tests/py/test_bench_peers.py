"""The PyTorch peers' bookkeeping (bench/peers/_common.py): the same solved criterion as rlf's
Monitor and rows with deep_bench's keys. Needs no torch; the peer scripts themselves are only
smoke-checked when torch and stable-baselines3 are importable (they are not in .venv)."""

import importlib.util
import math
import sys
from pathlib import Path

import numpy as np
import pytest

from rlf.agents.common import Monitor, TrainResult

PEERS = Path(__file__).resolve().parents[2] / "bench" / "peers"


def _load(name):
    spec = importlib.util.spec_from_file_location(f"peers_{name}", PEERS / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # dataclasses look their module up there
    spec.loader.exec_module(mod)
    return mod


common = _load("_common")


def test_mean100_matches_rlf_monitor_on_the_same_episodes():
    rng = np.random.default_rng(0)
    returns = np.minimum(np.linspace(300, 540, 400) + rng.normal(0, 20, 400), 500).round().tolist()
    steps = np.cumsum(returns).astype(int).tolist()
    mon = Monitor(TrainResult(agent="x", seed=0), total_steps=10**9, stop_at_threshold=False)
    m = common.Mean100(t0=0.0)
    for r, s in zip(returns, steps):
        mon.episode(r, int(r), s)
        m.episode(r, step=s, now=1.0)
    assert m.steps_to_threshold == mon.r.steps_to_threshold is not None
    assert math.isclose(m.mean, sum(returns[-100:]) / 100)


def test_mean100_waits_for_a_full_window_and_reports_the_first_crossing_only():
    m = common.Mean100(t0=10.0)
    for i in range(99):
        assert not m.episode(500.0, step=500 * (i + 1), now=11.0)
    assert m.steps_to_threshold is None and m.best_mean is None  # 99 episodes: not yet a mean100
    assert m.episode(500.0, step=50_000, now=12.5)
    assert not m.episode(500.0, step=50_500, now=13.0)
    assert (m.steps_to_threshold, m.seconds_to_threshold, m.episodes) == (50_000, 2.5, 101)


def test_unsolved_peer_row_is_null_with_its_best_mean():
    m = common.Mean100(t0=0.0)
    for i in range(150):
        m.episode(200.0 + i, step=i + 1, now=1.0)
    row = common.peer_row("sb3-dqn", 2, m, total_steps=50_000, seconds=41.234, ours="dqn", torch_threads=2,
                          load_start=[1.0, 2.0, 3.0], versions={"torch": "x"})
    deep_keys = {"agent", "seed", "steps_to_475", "seconds_to_475", "total_steps", "seconds"}
    assert deep_keys <= row.keys()
    assert row["steps_to_475"] is None and row["seconds_to_475"] is None
    assert row["peer"] is True and row["runtime"] == "cpython-torch" and row["ours"] == "dqn"
    assert row["best_mean100"] == round(sum(range(250, 350)) / 100, 1) and row["seconds"] == 41.23


def test_peer_scripts_import_when_torch_is_installed():
    pytest.importorskip("torch")
    pytest.importorskip("stable_baselines3")
    assert _load("cleanrl_dqn").Args().total_timesteps == 500_000
    sb3 = _load("sb3_bench")
    assert sb3.model_kwargs(sb3.ZOO_PPO)["learning_rate"](0.5) == pytest.approx(0.0005)
