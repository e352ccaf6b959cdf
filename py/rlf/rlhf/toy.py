"""RLHF in miniature: preferences -> Bradley-Terry reward model -> KL-penalised policy gradient,
and DPO on the same preferences.

The "language model" is a categorical policy over a finite set of ``n_responses`` canned
responses to one prompt; each response is a feature vector ``phi_y`` and a hidden true reward
``r*(y) = phi_y . w*`` decides (noisily) which of two responses an annotator prefers:
``P(y_i > y_j) = sigmoid(r*(y_i) - r*(y_j))`` (Bradley & Terry 1952). Everything is small enough
to compute exactly: expected rewards and ``KL(pi || pi_ref)`` are sums over the response set, so
a student can watch them move step by step.

Pipeline (Ouyang et al. 2022, "InstructGPT"; Rafailov et al. 2023, "DPO"):

1. :func:`make_preference_data` -- responses, true reward, reference ("SFT") policy, pairs.
2. :func:`fit_reward_model` -- maximise ``log sigmoid(r(y_w) - r(y_l))`` (logistic regression).
3. :func:`kl_policy_gradient` -- maximise ``E_pi[r(y)] - beta KL(pi || pi_ref)`` by REINFORCE
   on the shaped reward ``r(y) - beta (log pi(y) - log pi_ref(y))``.
4. :func:`dpo` -- minimise ``-log sigmoid(beta [(log pi - log pi_ref)(y_w) - (log pi - log pi_ref)(y_l)])``
   directly on the pairs, no reward model and no sampling.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..nn import Adam, Categorical, Linear, log_softmax, mlp
from ..nn.layers import Module

__all__ = [
    "RLHFConfig",
    "PreferenceData",
    "make_preference_data",
    "RewardModel",
    "fit_reward_model",
    "kl_divergence",
    "kl_policy_gradient",
    "dpo_loss",
    "dpo",
    "run_rlhf",
    "RLHFResult",
    "pair_accuracy",
]


def _sigmoid(x: np.ndarray) -> np.ndarray:
    return 0.5 * (1.0 + np.tanh(0.5 * x))  # overflow-free


def _log_sigmoid(x: np.ndarray) -> np.ndarray:
    return -np.logaddexp(0.0, -x)


@dataclass
class RLHFConfig:
    """Sizes and hyperparameters of the toy RLHF pipeline."""

    seed: int = 0
    """Seed of the synthetic data and of all sampling."""
    n_responses: int = 40
    """Size of the finite response set (the policy's action space)."""
    n_features: int = 6
    """Dimension of a response's feature vector."""
    reward_scale: float = 4.0
    """Std of the hidden true reward across responses (higher = less label noise)."""
    ref_logit_std: float = 1.0
    """Std of the reference policy's logits (the 'SFT model', unrelated to the reward)."""
    n_pairs: int = 800
    """Labelled preference pairs (train + held out)."""
    holdout_fraction: float = 0.25
    """Fraction of pairs kept out of training for evaluation."""
    rm_hidden: tuple[int, ...] = ()
    """Hidden widths of the reward model (empty = linear, which matches the true reward)."""
    rm_steps: int = 300
    """Full-batch Adam steps of reward-model training."""
    rm_lr: float = 0.05
    """Reward-model step size."""
    beta: float = 2.0
    """KL coefficient of the policy-gradient objective."""
    kl_bound: float = 1.5
    """KL(pi || pi_ref) the penalised policy must stay below (reported per step)."""
    target_kl: float | None = None
    """If set, adapt beta toward this KL (Ziegler et al. 2019's proportional controller)."""
    pg_steps: int = 300
    """Policy-gradient steps."""
    pg_batch: int = 64
    """Responses sampled per policy-gradient step."""
    pg_lr: float = 0.05
    """Policy step size (Adam)."""
    dpo_beta: float = 0.5
    """DPO's beta (strength of the implicit KL regularisation)."""
    dpo_steps: int = 300
    """Full-batch DPO steps."""
    dpo_lr: float = 0.05
    """DPO step size (Adam)."""


@dataclass
class PreferenceData:
    """Synthetic responses, hidden reward, reference policy and labelled pairs."""

    features: np.ndarray
    """(K, d) feature vector of each response."""
    true_reward: np.ndarray
    """(K,) hidden reward r*(y)."""
    ref_logits: np.ndarray
    """(K,) logits of the reference policy pi_ref."""
    chosen: np.ndarray
    """(P,) index of the preferred response of each pair."""
    rejected: np.ndarray
    """(P,) index of the other response."""
    train: np.ndarray
    """Indices of training pairs."""
    test: np.ndarray
    """Indices of held-out pairs."""


def make_preference_data(cfg: RLHFConfig) -> PreferenceData:
    """Draw responses, the hidden reward, the reference policy and Bradley-Terry labels.

    Example:
        >>> d = make_preference_data(RLHFConfig(n_pairs=10))
        >>> d.features.shape, len(d.train), len(d.test)
        ((40, 6), 8, 2)
    """
    rng = np.random.default_rng(cfg.seed)
    k, dim = cfg.n_responses, cfg.n_features
    phi = rng.standard_normal((k, dim))
    w = rng.standard_normal(dim)
    w *= cfg.reward_scale / np.linalg.norm(w)  # so that std_y r*(y) ~ reward_scale
    r = phi @ w
    ref_logits = cfg.ref_logit_std * rng.standard_normal(k)
    i = rng.integers(0, k, cfg.n_pairs)
    j = (i + rng.integers(1, k, cfg.n_pairs)) % k  # j != i
    i_wins = rng.random(cfg.n_pairs) < _sigmoid(r[i] - r[j])
    chosen, rejected = np.where(i_wins, i, j), np.where(i_wins, j, i)
    perm = rng.permutation(cfg.n_pairs)
    n_test = int(round(cfg.holdout_fraction * cfg.n_pairs))
    return PreferenceData(phi, r, ref_logits, chosen, rejected, perm[n_test:], perm[:n_test])


class RewardModel:
    """Scalar reward ``r_psi(phi)``: a linear map or a small MLP on response features."""

    def __init__(self, n_features: int, hidden: tuple[int, ...], rng: np.random.Generator) -> None:
        self.net: Module = mlp([n_features, *hidden, 1], rng=rng) if hidden else Linear(n_features, 1, rng=rng)

    def __call__(self, features: np.ndarray) -> np.ndarray:
        return self.net.forward(features)[:, 0]


def pair_accuracy(scores: np.ndarray, chosen: np.ndarray, rejected: np.ndarray) -> float:
    """Fraction of pairs whose chosen response scores strictly higher."""
    return float(np.mean(scores[chosen] > scores[rejected]))


def fit_reward_model(cfg: RLHFConfig, data: PreferenceData) -> tuple[RewardModel, dict[str, list[float]]]:
    """Fit a Bradley-Terry reward model: minimise ``-mean log sigmoid(r(y_w) - r(y_l))``.

    Returns:
        ``(model, history)`` with per-step ``loss``, ``train_acc`` and ``test_acc``.
    """
    rng = np.random.default_rng(cfg.seed + 1)
    rm = RewardModel(cfg.n_features, cfg.rm_hidden, rng)
    opt = Adam(rm.net, lr=cfg.rm_lr)
    w, l = data.chosen[data.train], data.rejected[data.train]
    x = np.concatenate([data.features[w], data.features[l]])
    n = len(w)
    hist: dict[str, list[float]] = {"loss": [], "train_acc": [], "test_acc": []}
    for _ in range(cfg.rm_steps):
        # ALGO LOGIC: Bradley-Terry negative log-likelihood and its gradient
        out = rm.net.forward(x)[:, 0]
        margin = out[:n] - out[n:]
        loss = -float(np.mean(_log_sigmoid(margin)))
        g = -(1.0 - _sigmoid(margin)) / n  # dloss/dmargin
        opt.zero_grad()
        rm.net.backward(np.concatenate([g, -g])[:, None])
        opt.step()
        scores = rm(data.features)
        hist["loss"].append(loss)
        hist["train_acc"].append(pair_accuracy(scores, w, l))
        hist["test_acc"].append(pair_accuracy(scores, data.chosen[data.test], data.rejected[data.test]))
    return rm, hist


def kl_divergence(logits: np.ndarray, ref_logits: np.ndarray) -> float:
    """Exact ``KL(pi || pi_ref) = sum_y pi(y) (log pi(y) - log pi_ref(y))`` for 1-D logits.

    Example:
        >>> kl_divergence(np.zeros(3), np.zeros(3))
        0.0
    """
    lp, lq = log_softmax(logits), log_softmax(ref_logits)
    return float(np.sum(np.exp(lp) * (lp - lq)))


def kl_policy_gradient(
    cfg: RLHFConfig, data: PreferenceData, reward: np.ndarray
) -> tuple[np.ndarray, dict[str, list[float]]]:
    """KL-penalised REINFORCE of a categorical policy against a learned reward.

    Starts from ``pi_ref``. Each step samples ``pg_batch`` responses ``y ~ pi``, scores them
    with the shaped reward ``R(y) = reward(y) - beta (log pi(y) - log pi_ref(y))`` (the per-sample
    KL penalty of InstructGPT's PPO stage), subtracts the batch mean as a baseline and ascends
    ``mean((R - b) grad log pi(y))`` with Adam.

    Args:
        cfg: hyperparameters (``beta``, ``target_kl``, ``pg_*``).
        data: the preference data (for the reference policy and evaluation).
        reward: ``(K,)`` learned reward of every response.

    Returns:
        ``(logits, history)``; history has per-step ``learned_reward`` and ``true_reward``
        (exact expectations under pi), ``kl``, ``kl_ok`` (kl <= kl_bound), ``beta`` and
        ``pref_acc`` (held-out pairs ranked correctly by ``log pi - log pi_ref``).
    """
    rng = np.random.default_rng(cfg.seed + 2)
    logits = data.ref_logits.copy()[None, :]  # (1, K): a "batch" of one prompt
    ref_lp = log_softmax(data.ref_logits)
    beta = cfg.beta
    grad = np.zeros_like(logits)
    opt = Adam(_ArrayParams(logits, grad), lr=cfg.pg_lr)
    test_w, test_l = data.chosen[data.test], data.rejected[data.test]
    hist: dict[str, list[float]] = {k: [] for k in ("learned_reward", "true_reward", "kl", "kl_ok", "beta", "pref_acc")}

    def record() -> None:
        lp = log_softmax(logits[0])
        p = np.exp(lp)
        kl = float(np.sum(p * (lp - ref_lp)))
        hist["learned_reward"].append(float(p @ reward))
        hist["true_reward"].append(float(p @ data.true_reward))
        hist["kl"].append(kl)
        hist["kl_ok"].append(float(kl <= cfg.kl_bound))
        hist["beta"].append(beta)
        hist["pref_acc"].append(pair_accuracy(lp - ref_lp, test_w, test_l))

    record()
    for _ in range(cfg.pg_steps):
        # ALGO LOGIC: sample responses, shape the reward with the KL penalty, REINFORCE
        dist = Categorical(np.repeat(logits, cfg.pg_batch, axis=0))
        y = dist.sample(rng)
        shaped = reward[y] - beta * (dist.log_prob(y) - ref_lp[y])
        adv = shaped - shaped.mean()
        grad[...] = dist.log_prob_grad(y, -adv / cfg.pg_batch).sum(axis=0, keepdims=True)
        opt.step()  # descends -J
        record()
        if cfg.target_kl is not None:  # Ziegler et al. (2019), eq. 2, with K_beta = 0.1
            err = np.clip(hist["kl"][-1] / cfg.target_kl - 1.0, -0.2, 0.2)
            beta *= 1.0 + 0.1 * err
    return logits[0].copy(), hist


def dpo_loss(
    logits: np.ndarray, ref_logits: np.ndarray, chosen: np.ndarray, rejected: np.ndarray, beta: float
) -> tuple[float, np.ndarray]:
    """DPO loss of a categorical policy and its gradient w.r.t. the (1-D) logits.

    ``L = -mean log sigmoid(beta [(log pi(y_w) - log pi_ref(y_w)) - (log pi(y_l) - log pi_ref(y_l))])``

    Example:
        >>> loss, g = dpo_loss(np.zeros(2), np.zeros(2), np.array([0]), np.array([1]), 1.0)
        >>> round(loss, 4), np.round(g, 4).tolist()   # log 2 at pi = pi_ref; push y_0 up
        (0.6931, [-0.5, 0.5])
    """
    n = len(chosen)
    lp, ref_lp = log_softmax(logits), log_softmax(ref_logits)
    z = beta * ((lp[chosen] - ref_lp[chosen]) - (lp[rejected] - ref_lp[rejected]))
    loss = -float(np.mean(_log_sigmoid(z)))
    dz = -(1.0 - _sigmoid(z)) * beta / n
    dist = Categorical(np.broadcast_to(logits, (2 * n, len(logits))))
    g = dist.log_prob_grad(np.concatenate([chosen, rejected]), np.concatenate([dz, -dz])).sum(axis=0)
    return loss, g


def dpo(cfg: RLHFConfig, data: PreferenceData) -> tuple[np.ndarray, dict[str, list[float]]]:
    """Direct preference optimisation from ``pi_ref`` on the training pairs.

    Returns:
        ``(logits, history)`` with per-step ``loss``, ``train_acc``/``test_acc`` (implicit reward
        ``beta (log pi - log pi_ref)`` ranks the chosen response higher), ``margin`` (mean
        implicit-reward margin on held-out pairs), ``kl`` and ``true_reward``.
    """
    logits = data.ref_logits.copy()
    grad = np.zeros_like(logits)
    opt = Adam(_ArrayParams(logits, grad), lr=cfg.dpo_lr)
    ref_lp = log_softmax(data.ref_logits)
    w, l = data.chosen[data.train], data.rejected[data.train]
    tw, tl = data.chosen[data.test], data.rejected[data.test]
    hist: dict[str, list[float]] = {k: [] for k in ("loss", "train_acc", "test_acc", "margin", "kl", "true_reward")}
    for _ in range(cfg.dpo_steps):
        loss, g = dpo_loss(logits, data.ref_logits, w, l, cfg.dpo_beta)
        grad[...] = g
        opt.step()
        implicit = cfg.dpo_beta * (log_softmax(logits) - ref_lp)
        hist["loss"].append(loss)
        hist["train_acc"].append(pair_accuracy(implicit, w, l))
        hist["test_acc"].append(pair_accuracy(implicit, tw, tl))
        hist["margin"].append(float(np.mean(implicit[tw] - implicit[tl])))
        hist["kl"].append(kl_divergence(logits, data.ref_logits))
        hist["true_reward"].append(float(np.exp(log_softmax(logits)) @ data.true_reward))
    return logits.copy(), hist


@dataclass
class RLHFResult:
    """Everything :func:`run_rlhf` produces."""

    data: PreferenceData
    reward_model: RewardModel
    rm_history: dict[str, list[float]]
    policy_logits: np.ndarray
    pg_history: dict[str, list[float]]
    dpo_logits: np.ndarray
    dpo_history: dict[str, list[float]]
    summary: dict[str, float] = field(default_factory=dict)


def run_rlhf(cfg: RLHFConfig | None = None) -> RLHFResult:
    """Run the whole toy pipeline and summarise it.

    Example:
        >>> res = run_rlhf(RLHFConfig(rm_steps=50, pg_steps=20, dpo_steps=20))
        >>> res.summary["pg_kl_max"] >= 0.0, len(res.pg_history["kl"])
        (True, 21)
    """
    cfg = cfg or RLHFConfig()
    data = make_preference_data(cfg)
    rm, rm_hist = fit_reward_model(cfg, data)
    learned = rm(data.features)
    logits, pg_hist = kl_policy_gradient(cfg, data, learned)
    dlogits, dpo_hist = dpo(cfg, data)
    ref_p = np.exp(log_softmax(data.ref_logits))
    summary = {
        "rm_test_acc": rm_hist["test_acc"][-1],
        "pg_learned_reward_start": pg_hist["learned_reward"][0],
        "pg_learned_reward_final": pg_hist["learned_reward"][-1],
        "pg_true_reward_start": pg_hist["true_reward"][0],
        "pg_true_reward_final": pg_hist["true_reward"][-1],
        "pg_kl_final": pg_hist["kl"][-1],
        "pg_kl_max": max(pg_hist["kl"]),
        "dpo_test_acc": dpo_hist["test_acc"][-1],
        "dpo_margin": dpo_hist["margin"][-1],
        "dpo_true_reward_final": dpo_hist["true_reward"][-1],
        "ref_true_reward": float(ref_p @ data.true_reward),
    }
    return RLHFResult(data, rm, rm_hist, logits, pg_hist, dlogits, dpo_hist, summary)


class _ArrayParams(Module):
    """Wrap a raw parameter array (tabular logits) so the rlf.nn optimisers can update it."""

    def __init__(self, param: np.ndarray, grad: np.ndarray) -> None:
        super().__init__()
        self.params = {"theta": param}
        self.grads = {"theta": grad}
