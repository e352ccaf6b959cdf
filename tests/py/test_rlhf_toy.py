"""RLHF toy: reward model, KL-penalised policy gradient and DPO move the right way."""

import numpy as np
import pytest

from rlf.nn import gradcheck
from rlf.rlhf import (
    RLHFConfig,
    dpo,
    dpo_loss,
    fit_reward_model,
    kl_divergence,
    kl_policy_gradient,
    make_preference_data,
    pair_accuracy,
)

CFG = RLHFConfig(seed=0)


@pytest.fixture(scope="module")
def pipeline():
    data = make_preference_data(CFG)
    rm, hist = fit_reward_model(CFG, data)
    return data, rm, hist


def test_labels_follow_bradley_terry(pipeline):
    data, _, _ = pipeline
    # labels are noisy but mostly agree with the hidden reward
    agree = pair_accuracy(data.true_reward, data.chosen, data.rejected)
    assert 0.85 < agree < 1.0
    assert len(set(data.train) & set(data.test)) == 0


def test_reward_model_heldout_accuracy(pipeline):
    data, rm, hist = pipeline
    assert hist["test_acc"][-1] >= 0.9
    assert hist["loss"][-1] < hist["loss"][0]
    assert np.corrcoef(rm(data.features), data.true_reward)[0, 1] > 0.95


def test_kl_penalised_policy_gradient(pipeline):
    data, rm, _ = pipeline
    learned = rm(data.features)
    _, hist = kl_policy_gradient(CFG, data, learned)
    assert hist["learned_reward"][-1] > hist["learned_reward"][0] + 3.0
    assert hist["true_reward"][-1] > hist["true_reward"][0] + 3.0
    assert max(hist["kl"]) <= CFG.kl_bound and all(hist["kl_ok"])
    # without the penalty the same optimiser drifts far beyond the bound
    _, free = kl_policy_gradient(RLHFConfig(seed=0, beta=0.0), data, learned)
    assert max(free["kl"]) > 2 * CFG.kl_bound


def test_adaptive_kl_controller_tracks_target(pipeline):
    data, rm, _ = pipeline
    cfg = RLHFConfig(seed=0, beta=0.1, target_kl=0.5, pg_steps=400)
    _, hist = kl_policy_gradient(cfg, data, rm(data.features))
    assert abs(np.mean(hist["kl"][-50:]) - 0.5) < 0.25
    assert hist["beta"][-1] > 0.1


def test_dpo_prefers_chosen(pipeline):
    data, _, _ = pipeline
    logits, hist = dpo(CFG, data)
    assert hist["loss"][-1] < hist["loss"][0]
    assert hist["train_acc"][-1] >= 0.9
    assert hist["test_acc"][-1] >= 0.8 and hist["margin"][-1] > 0
    # probabilities: chosen responses gained log-probability relative to the reference
    lp = logits - np.logaddexp.reduce(logits)
    ref = data.ref_logits - np.logaddexp.reduce(data.ref_logits)
    gain = lp - ref
    tr = data.train
    assert np.mean(gain[data.chosen[tr]] > gain[data.rejected[tr]]) >= 0.9
    assert hist["true_reward"][-1] > hist["true_reward"][0]


def test_dpo_loss_gradient_and_kl():
    rng = np.random.default_rng(0)
    ref = rng.normal(size=6)
    w, l = rng.integers(0, 6, 20), rng.integers(0, 6, 20)
    assert gradcheck(lambda z: dpo_loss(z, ref, w, l, 0.7), rng.normal(size=6)) < 1e-6
    assert kl_divergence(ref, ref) == pytest.approx(0.0, abs=1e-12)
    assert kl_divergence(ref + np.arange(6), ref) > 0
