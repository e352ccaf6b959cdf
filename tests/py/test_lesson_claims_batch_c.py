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
# claim is asserted over seeds 0-2, on medians or on every seed where the measured margin is
# wide (tests/fixtures/training-spread.jsonl, claims "bug:*": the figures below are its range).
BUG_SEEDS = [0, 1, 2]
# the four tests share one module fixture (15 runs): keep them on one pytest-xdist process
pytestmark = pytest.mark.xdist_group("dqn-bug-runs")


@pytest.fixture(scope="module")
def dqn_bug_runs():
    return {v: [summary(run_bug_variant(v, s)) for s in BUG_SEEDS] for v in BUG_VARIANTS}


def _median(runs, key="mean_last100"):
    return statistics.median(r[key] for r in runs)


@pytest.mark.slow
def test_online_target_alone_stops_learning(dqn_bug_runs):
    """06b: "the online-network target alone is enough to stop learning".

    Measured: best 100-episode mean of the online-target runs 14-22 (random policy: ~22), of the
    correct DQN's last 100 episodes 90-140."""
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
