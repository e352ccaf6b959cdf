"""Claims of the deep-RL lessons (04d, 04e, 04f, 06b, 06c: batch C) stated in prose but not
printed by the lessons' own cells (they need budgets too long for the browser).

Each test names the lesson sentence it backs. All runs are seeded CPython runs of the public
``rlf`` API; long ones are asserted over several seeds (see ``test_training_claims.py``).
"""

from __future__ import annotations

import statistics

import pytest

from training_claims import BUG_VARIANTS, run_bug_variant, summary

# The full-budget solve claims of 04e, 04f, 06b and 06c live in test_training_claims.py, as
# statistics over seeds that hold on every CPU.

# ── 06b: which of the chapter's listed bugs matter ───────────────────────────
# 15,000 steps is thousands of updates, so the exact returns may differ between CPUs: each
# claim is asserted over seeds 0-5 (30 runs of ~1 s), on every seed where the measured margin is
# wide and on medians where it is not. Measured (tests/fixtures/training-spread.jsonl, claims
# "bug:*", seeds 0-5, AMD EPYC with the Haswell and Prescott kernels, which agreed exactly):
#   online_target  best 100-episode mean 19.7-22.4     chapter (all three bugs)  19.4-22.5
#   correct        mean of the last 100  110.7-126.1   no_zero_grad              86.8-107.9
#   online_and_through                   112.8-120.1   (a random policy scores ~22)
# "< 30" on every seed leaves 7.5 points over 12 runs whose sd is ~1; the medians of six seeds
# differ by ~17 (no_zero_grad vs correct) against a standard error of the difference of ~4.5,
# so a false failure (z ~ 3.8) is rarer than 1 in 10,000.
BUG_SEEDS = list(range(6))
# the tests share one module fixture (30 runs): keep them on one pytest-xdist process
pytestmark = pytest.mark.xdist_group("dqn-bug-runs")


@pytest.fixture(scope="module")
def dqn_bug_runs():
    return {v: [summary(run_bug_variant(v, s)) for s in BUG_SEEDS] for v in BUG_VARIANTS}


def _median(runs, key="mean_last100"):
    return statistics.median(r[key] for r in runs)


@pytest.mark.slow
def test_online_target_alone_stops_learning(dqn_bug_runs):
    """06b: "the online-network target alone is enough to stop learning".

    Every seed stays below 30 (a random policy: ~22); the correct DQN's median is above 80."""
    assert max(r["best_mean100"] for r in dqn_bug_runs["online_target"]) < 30, dqn_bug_runs["online_target"]
    assert _median(dqn_bug_runs["correct"]) > 80, dqn_bug_runs["correct"]


@pytest.mark.slow
def test_missing_zero_grad_only_slows(dqn_bug_runs):
    """06b: "the missing zero_grad alone only slows it down" (medians over seeds)."""
    slow, good = _median(dqn_bug_runs["no_zero_grad"]), _median(dqn_bug_runs["correct"])
    assert 50 < slow < good, (slow, good)


@pytest.mark.slow
def test_online_target_with_gradient_through_it_learns(dqn_bug_runs):
    """06b: "the online-target bug together with the missing no_grad learns again"."""
    assert _median(dqn_bug_runs["online_and_through"]) > 80, dqn_bug_runs["online_and_through"]


@pytest.mark.slow
def test_chapter_three_bugs_stay_at_random_level(dqn_bug_runs):
    """06b: the chapter's snippet (online-net target, gradient through it, no zero_grad, MSE,
    no clipping) never learns, on every seed, while the correct DQN does."""
    assert max(r["best_mean100"] for r in dqn_bug_runs["chapter"]) < 30, dqn_bug_runs["chapter"]
