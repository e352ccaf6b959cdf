"""Multi-armed bandits (Sutton & Barto 2nd ed., chapter 2): agents and testbed runs.

The bandit problems themselves live in :mod:`rlf.envs` (:class:`~rlf.envs.BanditTestbed`,
:class:`~rlf.envs.KArmedBandit`) and are re-exported here for convenience.
"""

from rlf.bandits.agents import (
    UCB1,
    BanditAgent,
    BoltzmannBandit,
    EpsilonGreedyBandit,
    ThompsonBernoulli,
    ThompsonGaussian,
)
from rlf.bandits.testbed import TestbedResult, compare_agents, fit_log_regret, run_testbed
from rlf.envs.bandit import BanditTestbed, KArmedBandit

__all__ = [
    "UCB1",
    "BanditAgent",
    "BanditTestbed",
    "BoltzmannBandit",
    "EpsilonGreedyBandit",
    "KArmedBandit",
    "TestbedResult",
    "ThompsonBernoulli",
    "ThompsonGaussian",
    "compare_agents",
    "fit_log_regret",
    "run_testbed",
]
