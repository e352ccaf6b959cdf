"""Environments with the Gymnasium API, plus their tabular models.

* FrozenLake-v1, CliffWalking-v1, CartPole-v1 are gymnasium's own -- use
  ``gymnasium.make``; :func:`tabular_model` turns a toy-text env's ``P`` into arrays.
* :class:`FastFrozenLake` -- gymnasium's FrozenLake, identical outputs, ~10x faster steps.
* :class:`GridWorld` and its presets -- the small MDPs of the course chapter.
* :class:`BanditTestbed` / :class:`KArmedBandit` -- k-armed bandits (vectorised / gym).
"""

from rlf.envs.bandit import BanditTestbed, KArmedBandit
from rlf.envs.fast_frozen_lake import FastFrozenLake
from rlf.envs.gridworld import (
    DIRECTIONS,
    GridWorld,
    b2_path,
    corridor,
    five_by_five,
    three_state_chain,
    two_by_two,
)
from rlf.envs.model import TabularModel, model_from_transitions, tabular_model

__all__ = [
    "DIRECTIONS",
    "BanditTestbed",
    "FastFrozenLake",
    "GridWorld",
    "KArmedBandit",
    "TabularModel",
    "b2_path",
    "corridor",
    "five_by_five",
    "model_from_transitions",
    "tabular_model",
    "three_state_chain",
    "two_by_two",
]
