"""Peer benchmark: Stable-Baselines3 PPO and DQN (PyTorch, CPU) with the RL Zoo's CartPole-v1 settings.

Hyperparameters from rl-baselines3-zoo (https://github.com/DLR-RM/rl-baselines3-zoo, MIT licence):
``hyperparams/ppo.yml`` and ``hyperparams/dqn.yml``, entry ``CartPole-v1``, copied below as
``ZOO_PPO`` / ``ZOO_DQN``. As in the zoo: ``make_vec_env`` (a ``DummyVecEnv`` of ``Monitor``-wrapped
envs) seeded with the run's seed, the model seeded the same, ``lin_X`` = ``X * progress_remaining``
(the zoo's ``linear_schedule``), its ``n_timesteps`` as the budget.

A callback reads the ``Monitor``'s finished episodes after every vector step and tracks the mean of
the last 100 training-episode returns (``_common.Mean100``, the criterion of
``bench/deep_bench.py``); the run stops when it first reaches 475. The zoo's DQN entry
("Almost Tuned") usually ends its 50k steps below 475: such a row has ``steps_to_475: null`` and
its ``best_mean100``. Timing starts at ``learn()``.

Runs in ``.venv-peers`` (``bench/peers/requirements.txt``), started by
``npm run bench -- --peers``; or ``.venv-peers/bin/python bench/peers/sb3_bench.py --agents ppo``.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path
from typing import Any, Callable

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3 import DQN, PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.env_util import make_vec_env

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import Mean100, load_average, peer_row  # noqa: E402

ZOO_PPO: dict[str, Any] = {
    # hyperparams/ppo.yml, CartPole-v1 ("# Tuned")
    "n_envs": 8,
    "n_timesteps": 1e5,
    "policy": "MlpPolicy",
    "n_steps": 32,
    "batch_size": 256,
    "gae_lambda": 0.8,
    "gamma": 0.98,
    "n_epochs": 20,
    "ent_coef": 0.0,
    "learning_rate": "lin_0.001",
    "clip_range": "lin_0.2",
}
ZOO_DQN: dict[str, Any] = {
    # hyperparams/dqn.yml, CartPole-v1 ("# Almost Tuned")
    "n_timesteps": 5e4,
    "policy": "MlpPolicy",
    "learning_rate": 2.3e-3,
    "batch_size": 64,
    "buffer_size": 100000,
    "learning_starts": 1000,
    "gamma": 0.99,
    "target_update_interval": 10,
    "train_freq": 256,
    "gradient_steps": 128,
    "exploration_fraction": 0.16,
    "exploration_final_eps": 0.04,
    "policy_kwargs": {"net_arch": [256, 256]},
}
ALGOS = {"ppo": (PPO, ZOO_PPO), "dqn": (DQN, ZOO_DQN)}


def linear_schedule(initial_value: float) -> Callable[[float], float]:
    """The zoo's ``lin_X``: ``X`` times the remaining progress (1 at the start, 0 at the end)."""

    def func(progress_remaining: float) -> float:
        return progress_remaining * initial_value

    return func


def model_kwargs(hyperparams: dict[str, Any]) -> dict[str, Any]:
    """The zoo entry as keyword arguments of the SB3 model (``lin_X`` strings become schedules)."""
    out = {k: v for k, v in hyperparams.items() if k not in ("n_envs", "n_timesteps", "policy")}
    for k, v in out.items():
        if isinstance(v, str) and v.startswith("lin_"):
            out[k] = linear_schedule(float(v[len("lin_"):]))
    return out


class Mean100Callback(BaseCallback):
    """Feeds every finished training episode (the ``Monitor``'s ``info["episode"]``) to a tracker."""

    def __init__(self, tracker: Mean100, stop_at_threshold: bool = True, verbose_every: int = 0,
                 tag: str = "sb3") -> None:
        super().__init__()
        self.tracker = tracker
        self.stop_at_threshold = stop_at_threshold
        self.verbose_every = verbose_every
        self.tag = tag

    def _on_step(self) -> bool:
        for info in self.locals["infos"]:
            ep = info.get("episode")
            if ep is None:
                continue
            self.tracker.episode(float(ep["r"]), step=self.num_timesteps)
            if self.verbose_every and self.tracker.episodes % self.verbose_every == 0:
                print(f"[{self.tag}] step {self.num_timesteps} mean100 {self.tracker.mean:.1f}",
                      file=sys.stderr, flush=True)
        return not (self.stop_at_threshold and self.tracker.solved)


def train(algo: str, seed: int, *, verbose: bool = False) -> tuple[Mean100, int, float, dict[str, Any]]:
    """One zoo-configured run; returns the tracker, steps taken, seconds in ``learn()``, the config."""
    cls, hyper = ALGOS[algo]
    env = make_vec_env("CartPole-v1", n_envs=hyper.get("n_envs", 1), seed=seed)
    model = cls(hyper["policy"], env, seed=seed, device="cpu", verbose=0, **model_kwargs(hyper))
    t0 = time.perf_counter()
    tracker = Mean100(t0=t0)
    callback = Mean100Callback(tracker, verbose_every=200 if verbose else 0, tag=f"sb3-{algo} seed {seed}")
    model.learn(total_timesteps=int(hyper["n_timesteps"]), callback=callback)
    seconds = time.perf_counter() - t0
    env.close()
    return tracker, int(model.num_timesteps), seconds, hyper


def versions() -> dict[str, str]:
    import stable_baselines3

    return {"torch": torch.__version__, "stable_baselines3": stable_baselines3.__version__,
            "gymnasium": gym.__version__, "numpy": np.__version__}


def run_benchmarks(
    agents: list[str] | None = None,
    seeds: list[int] | None = None,
    torch_threads: list[int | None] | None = None,
    verbose: bool = True,
) -> list[dict[str, Any]]:
    """Run SB3 PPO / DQN with the zoo's CartPole-v1 settings until mean100 >= 475 or the zoo budget.

    Args:
        agents: ``"ppo"``, ``"dqn"`` (default both).
        seeds: seeds to run (default ``[0, 1, 2]``).
        torch_threads: thread counts for ``torch.set_num_threads``; ``None`` = torch's default
            (default ``[1, None]``).
        verbose: progress and each row (as JSON) on stderr.

    Returns:
        One row per (agent, threads, seed): the keys of ``bench/deep_bench.py`` rows plus
        ``peer``, ``runtime`` ("cpython-torch"), ``ours`` (the rlf agent it is compared with),
        ``torch_threads``, load averages, versions and the zoo hyperparameters.
    """
    default_threads = torch.get_num_threads()
    rows = []
    for algo in agents or ["ppo", "dqn"]:
        for threads in torch_threads if torch_threads is not None else [1, None]:
            torch.set_num_threads(default_threads if threads is None else threads)
            for seed in seeds if seeds is not None else [0, 1, 2]:
                load = load_average()
                tracker, steps, seconds, hyper = train(algo, seed, verbose=verbose)
                row = peer_row(f"sb3-{algo}", seed, tracker, total_steps=steps, seconds=seconds, ours=algo,
                               torch_threads=torch.get_num_threads(), torch_threads_default=threads is None,
                               load_start=load, versions=versions(), config={"zoo": hyper})
                rows.append(row)
                if verbose:
                    print(json.dumps(row), file=sys.stderr, flush=True)
    torch.set_num_threads(default_threads)
    return rows


def main(argv: list[str] | None = None) -> None:
    import argparse

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--agents", default="ppo,dqn")
    p.add_argument("--seeds", default="0,1,2")
    p.add_argument("--threads", default="1,default", help="comma list of thread counts or 'default'")
    a = p.parse_args(argv)
    threads = [None if t == "default" else int(t) for t in a.threads.split(",")]
    for row in run_benchmarks(a.agents.split(","), [int(s) for s in a.seeds.split(",")], threads):
        print(json.dumps(row))


if __name__ == "__main__":
    main()
