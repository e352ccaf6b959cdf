"""Peer benchmark: CleanRL's ``dqn.py`` (PyTorch, CPU) on CartPole-v1, to compare with ``rlf``'s DQN.

The algorithm, network, hyperparameters and loop order of CleanRL's ``cleanrl/dqn.py``
(https://github.com/vwxyzjn/cleanrl, MIT licence, (c) 2019 CleanRL developers; docs:
https://docs.cleanrl.dev/rl-algorithms/dqn/#dqnpy), re-typed here without tensorboard, wandb,
video, model saving and the command line. Nothing about the learning is changed:

* Q-network 4 -> 120 -> ReLU -> 84 -> ReLU -> 2, Adam 2.5e-4, MSE TD loss, no gradient clipping;
* a one-env ``SyncVectorEnv`` with ``RecordEpisodeStatistics``, SB3's ``ReplayBuffer`` of 10,000
  with ``handle_timeout_termination=False`` (the true final observation is stored on a time-limit
  truncation and only terminations stop the bootstrap), batch 128;
* epsilon 1 -> 0.05 linearly over half of the 500,000-step budget, learning from step 10,000, one
  gradient step every 10 env steps, hard target copy (tau = 1) every 500 steps;
* seeding with ``random``, ``numpy`` and ``torch``, the env reset with the seed and the action
  space seeded.

What is added: the mean of the last 100 *training* episode returns (``_common.Mean100``, the
criterion of ``bench/deep_bench.py``) is tracked, and the run stops when it first reaches 475
(the 500,000-step budget still sets the epsilon schedule, as in CleanRL). Each (seed, thread
count) is one row; ``torch_threads=None`` keeps torch's default (one thread per core).

Runs in ``.venv-peers`` (``bench/peers/requirements.txt``), started by
``npm run bench -- --peers``; or ``.venv-peers/bin/python bench/peers/cleanrl_dqn.py --seeds 0``.
"""

from __future__ import annotations

import json
import random
import sys
import time
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch
import torch.nn as nn
import torch.nn.functional as F
import torch.optim as optim
from stable_baselines3.common.buffers import ReplayBuffer

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import Mean100, load_average, peer_row  # noqa: E402


@dataclass(frozen=True)
class Args:
    """CleanRL ``dqn.py`` defaults (its ``Args`` dataclass), minus logging and video."""

    seed: int = 1
    """seed of the experiment"""
    torch_deterministic: bool = True
    """``torch.backends.cudnn.deterministic``"""
    env_id: str = "CartPole-v1"
    """the id of the environment"""
    total_timesteps: int = 500_000
    """total timesteps of the experiment (also sets the epsilon schedule)"""
    learning_rate: float = 2.5e-4
    """the learning rate of the optimizer"""
    num_envs: int = 1
    """the number of parallel game environments"""
    buffer_size: int = 10_000
    """the replay memory buffer size"""
    gamma: float = 0.99
    """the discount factor gamma"""
    tau: float = 1.0
    """the target network update rate"""
    target_network_frequency: int = 500
    """the timesteps it takes to update the target network"""
    batch_size: int = 128
    """the batch size of sample from the replay memory"""
    start_e: float = 1.0
    """the starting epsilon for exploration"""
    end_e: float = 0.05
    """the ending epsilon for exploration"""
    exploration_fraction: float = 0.5
    """the fraction of ``total_timesteps`` it takes from start_e to go end_e"""
    learning_starts: int = 10_000
    """timestep to start learning"""
    train_frequency: int = 10
    """the frequency of training"""


def make_env(env_id: str, seed: int):
    def thunk() -> gym.Env:
        env = gym.make(env_id)
        env = gym.wrappers.RecordEpisodeStatistics(env)
        env.action_space.seed(seed)
        return env

    return thunk


# ALGO LOGIC: initialize agent here:
class QNetwork(nn.Module):
    def __init__(self, envs: gym.vector.VectorEnv) -> None:
        super().__init__()
        self.network = nn.Sequential(
            nn.Linear(int(np.array(envs.single_observation_space.shape).prod()), 120),
            nn.ReLU(),
            nn.Linear(120, 84),
            nn.ReLU(),
            nn.Linear(84, envs.single_action_space.n),
        )

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.network(x)


def linear_schedule(start_e: float, end_e: float, duration: float, t: int) -> float:
    slope = (end_e - start_e) / duration
    return max(slope * t + start_e, end_e)


def train(args: Args, *, stop_at_threshold: bool = True, verbose: bool = False) -> tuple[Mean100, int, float]:
    """One CleanRL DQN run; returns the mean-100 tracker, the steps taken and the wall time."""
    # TRY NOT TO MODIFY: seeding
    random.seed(args.seed)
    np.random.seed(args.seed)
    torch.manual_seed(args.seed)
    torch.backends.cudnn.deterministic = args.torch_deterministic
    device = torch.device("cpu")

    # env setup
    envs = gym.vector.SyncVectorEnv([make_env(args.env_id, args.seed + i) for i in range(args.num_envs)])
    assert isinstance(envs.single_action_space, gym.spaces.Discrete), "only discrete action space is supported"

    q_network = QNetwork(envs).to(device)
    optimizer = optim.Adam(q_network.parameters(), lr=args.learning_rate)
    target_network = QNetwork(envs).to(device)
    target_network.load_state_dict(q_network.state_dict())

    rb = ReplayBuffer(
        args.buffer_size,
        envs.single_observation_space,
        envs.single_action_space,
        device,
        handle_timeout_termination=False,
    )
    start_time = time.perf_counter()
    tracker = Mean100(t0=start_time)
    steps = 0

    # TRY NOT TO MODIFY: start the game
    obs, _ = envs.reset(seed=args.seed)
    for global_step in range(args.total_timesteps):
        # ALGO LOGIC: put action logic here
        epsilon = linear_schedule(args.start_e, args.end_e, args.exploration_fraction * args.total_timesteps, global_step)
        if random.random() < epsilon:
            actions = np.array([envs.single_action_space.sample() for _ in range(envs.num_envs)])
        else:
            q_values = q_network(torch.Tensor(obs).to(device))
            actions = torch.argmax(q_values, dim=1).cpu().numpy()

        # TRY NOT TO MODIFY: execute the game and log data.
        next_obs, rewards, terminations, truncations, infos = envs.step(actions)
        steps = (global_step + 1) * envs.num_envs

        # record the training returns (CleanRL writes them to tensorboard; here: mean100)
        if "final_info" in infos:
            for info in infos["final_info"]:
                if info and "episode" in info:
                    tracker.episode(float(np.asarray(info["episode"]["r"]).item()), step=steps)
                    if verbose and tracker.episodes % 100 == 0:
                        print(f"[cleanrl-dqn] seed {args.seed} step {steps} mean100 {tracker.mean:.1f} "
                              f"eps {epsilon:.3f}", file=sys.stderr, flush=True)

        # TRY NOT TO MODIFY: save data to replay buffer; handle `final_observation`
        real_next_obs = next_obs.copy()
        for idx, trunc in enumerate(truncations):
            if trunc:
                real_next_obs[idx] = infos["final_observation"][idx]
        rb.add(obs, real_next_obs, actions, rewards, terminations, infos)

        # TRY NOT TO MODIFY: CRUCIAL step easy to overlook
        obs = next_obs

        # ALGO LOGIC: training.
        if global_step > args.learning_starts:
            if global_step % args.train_frequency == 0:
                data = rb.sample(args.batch_size)
                with torch.no_grad():
                    target_max, _ = target_network(data.next_observations).max(dim=1)
                    td_target = data.rewards.flatten() + args.gamma * target_max * (1 - data.dones.flatten())
                old_val = q_network(data.observations).gather(1, data.actions).squeeze()
                loss = F.mse_loss(td_target, old_val)

                # optimize the model
                optimizer.zero_grad()
                loss.backward()
                optimizer.step()

            # update target network
            if global_step % args.target_network_frequency == 0:
                for target_param, q_param in zip(target_network.parameters(), q_network.parameters()):
                    target_param.data.copy_(args.tau * q_param.data + (1.0 - args.tau) * target_param.data)

        if stop_at_threshold and tracker.solved:
            break

    envs.close()
    return tracker, steps, time.perf_counter() - start_time


def versions() -> dict[str, str]:
    import stable_baselines3

    return {"torch": torch.__version__, "stable_baselines3": stable_baselines3.__version__,
            "gymnasium": gym.__version__, "numpy": np.__version__}


def run_benchmarks(
    seeds: list[int] | None = None,
    torch_threads: list[int | None] | None = None,
    total_timesteps: int | None = None,
    verbose: bool = True,
) -> list[dict[str, Any]]:
    """Run CleanRL's DQN on each seed and each torch thread count until mean100 >= 475.

    Args:
        seeds: seeds to run (default ``[0, 1, 2]``).
        torch_threads: thread counts for ``torch.set_num_threads``; ``None`` = torch's default
            (default ``[1, None]``).
        total_timesteps: override CleanRL's 500,000 (also shortens the epsilon schedule: only for
            smoke tests).
        verbose: progress on stderr, each row as a JSON line on stderr when measured.

    Returns:
        One row per (threads, seed) with the keys of ``bench/deep_bench.py`` rows plus
        ``peer``, ``runtime`` ("cpython-torch"), ``ours`` ("dqn"), ``torch_threads``, the load
        averages at start and end, and versions.
    """
    default_threads = torch.get_num_threads()
    rows = []
    for threads in torch_threads if torch_threads is not None else [1, None]:
        torch.set_num_threads(default_threads if threads is None else threads)
        for seed in seeds if seeds is not None else [0, 1, 2]:
            args = replace(Args(), seed=seed)
            if total_timesteps is not None:
                args = replace(args, total_timesteps=total_timesteps)
            load = load_average()
            tracker, steps, seconds = train(args, verbose=verbose)
            row = peer_row("cleanrl-dqn", seed, tracker, total_steps=steps, seconds=seconds, ours="dqn",
                           torch_threads=torch.get_num_threads(), torch_threads_default=threads is None,
                           load_start=load, versions=versions(), config=asdict(args))
            rows.append(row)
            if verbose:
                print(json.dumps(row), file=sys.stderr, flush=True)
    torch.set_num_threads(default_threads)
    return rows


def main(argv: list[str] | None = None) -> None:
    import argparse

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", default="0,1,2")
    p.add_argument("--threads", default="1,default", help="comma list of thread counts or 'default'")
    p.add_argument("--total-timesteps", type=int, default=None)
    a = p.parse_args(argv)
    threads = [None if t == "default" else int(t) for t in a.threads.split(",")]
    for row in run_benchmarks([int(s) for s in a.seeds.split(",")], threads, a.total_timesteps):
        print(json.dumps(row))


if __name__ == "__main__":
    main()
