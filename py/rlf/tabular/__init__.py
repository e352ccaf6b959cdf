"""Tabular RL kernels: dynamic programming, TD control, exploration, evaluation.

Planning with a model (Sutton & Barto 2nd ed., chapter 4)::

    from rlf.envs import tabular_model
    model = tabular_model(gymnasium.make("FrozenLake-v1"))
    res = value_iteration(model, gamma=0.99)
    success_probability(model, res.pi, horizon=100)     # exact, no Monte Carlo

Learning from experience (chapter 6)::

    res = q_learning(FastFrozenLake(), 10_000, seed=0, **ROBUST_FROZEN_LAKE)
"""

from rlf.tabular.dp import (
    PolicyEvaluationResult,
    PolicyIterationResult,
    ValueIterationResult,
    bellman_expectation_backup,
    bellman_optimality_backup,
    greedy_policy,
    policy_evaluation,
    policy_evaluation_exact,
    policy_iteration,
    policy_matrix,
    q_from_v,
    value_iteration,
)
from rlf.tabular.evaluation import (
    FiniteHorizonResult,
    MonteCarloResult,
    discounted_return,
    greedy_path,
    monte_carlo_evaluate,
    optimal_success_probability,
    success_probability,
)
from rlf.tabular.exploration import (
    UCB,
    Boltzmann,
    Constant,
    EpsilonGreedy,
    ExponentialDecay,
    LinearDecay,
    VisitCountDecay,
    as_schedule,
    softmax_probs,
)
from rlf.tabular.td import (
    CHAPTER_RECIPE,
    ROBUST_FROZEN_LAKE,
    Snapshot,
    TDResult,
    TraceRecord,
    expected_sarsa,
    expected_sarsa_update,
    moving_average,
    q_learning,
    q_learning_update,
    sarsa,
    td_control,
)

__all__ = [
    "CHAPTER_RECIPE",
    "ROBUST_FROZEN_LAKE",
    "UCB",
    "Boltzmann",
    "Constant",
    "EpsilonGreedy",
    "ExponentialDecay",
    "FiniteHorizonResult",
    "LinearDecay",
    "MonteCarloResult",
    "PolicyEvaluationResult",
    "PolicyIterationResult",
    "Snapshot",
    "TDResult",
    "TraceRecord",
    "ValueIterationResult",
    "VisitCountDecay",
    "as_schedule",
    "bellman_expectation_backup",
    "bellman_optimality_backup",
    "discounted_return",
    "expected_sarsa",
    "expected_sarsa_update",
    "greedy_path",
    "greedy_policy",
    "monte_carlo_evaluate",
    "moving_average",
    "optimal_success_probability",
    "policy_evaluation",
    "policy_evaluation_exact",
    "policy_iteration",
    "policy_matrix",
    "q_from_v",
    "q_learning",
    "q_learning_update",
    "sarsa",
    "softmax_probs",
    "success_probability",
    "td_control",
    "value_iteration",
]
