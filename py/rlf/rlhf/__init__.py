"""RLHF in miniature (section 19.6): Bradley-Terry reward model, KL-penalised policy gradient, DPO.

Example:
    >>> from rlf.rlhf import RLHFConfig, run_rlhf
    >>> s = run_rlhf(RLHFConfig(rm_steps=100, pg_steps=50, dpo_steps=50)).summary
    >>> s["pg_learned_reward_final"] > s["pg_learned_reward_start"]
    True
"""

from .toy import (
    PreferenceData,
    RewardModel,
    RLHFConfig,
    RLHFResult,
    dpo,
    dpo_loss,
    fit_reward_model,
    kl_divergence,
    kl_policy_gradient,
    make_preference_data,
    pair_accuracy,
    run_rlhf,
)

__all__ = [
    "RLHFConfig",
    "RLHFResult",
    "PreferenceData",
    "RewardModel",
    "make_preference_data",
    "fit_reward_model",
    "pair_accuracy",
    "kl_divergence",
    "kl_policy_gradient",
    "dpo_loss",
    "dpo",
    "run_rlhf",
]
