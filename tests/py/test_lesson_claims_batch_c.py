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
# claim is asserted over seeds, on every seed where the measured margin is wide and on medians
# where it is not. One run costs 5-6 s of a core (correct 5.2 s, online_target 6.2 s, idle AMD
# EPYC, 2026-12-22), so the 21 runs below are ~2 min of the CPython suite's CPU. Measured (tests/fixtures/training-spread.jsonl, claims
# "bug:*", seeds 0-5, AMD EPYC with the Haswell and Prescott kernels, which agreed exactly):
#   online_target  best 100-episode mean 19.7-22.4     chapter (all three bugs)  19.4-22.5
#   correct        mean of the last 100  110.7-126.1   no_zero_grad              86.8-107.9
#   online_and_through                   112.8-120.1   (a random policy scores ~22)
# The medians of six seeds differ by ~17 (no_zero_grad vs correct) against a standard error of
# the difference of ~4.5, so a false failure (z ~ 3.8) is rarer than 1 in 10,000: those two
# variants run on seeds 0-5. The other three claims have margins that three seeds (0-2) hold
# just as surely: "< 30" on every seed is 7.5 points above the highest of 12 measured runs whose
# sd is ~1 (z > 7 for each of 6 runs), and the median of online_and_through, 112.8-120.1
# measured (sd ~3), would need two of its three runs below 80 (z ~ 12 each).
BUG_SEEDS = list(range(6))
OTHER_SEEDS = list(range(3))
# Two module fixtures of 12 and 9 runs, each kept on one pytest-xdist process by its group, so
# that the two processes share the runs (one fixture of all of them was the suite's long pole).
LEARNING, NOT_LEARNING = ["correct", "no_zero_grad"], ["online_target", "online_and_through", "chapter"]
learning_group = pytest.mark.xdist_group("dqn-bug-runs-learning")
not_learning_group = pytest.mark.xdist_group("dqn-bug-runs-others")


def _runs(variants, seeds):
    return {v: [summary(run_bug_variant(v, s)) for s in seeds] for v in variants}


@pytest.fixture(scope="module")
def learning_runs():
    return _runs(LEARNING, BUG_SEEDS)


@pytest.fixture(scope="module")
def other_runs():
    return _runs(NOT_LEARNING, OTHER_SEEDS)


def _median(runs, key="mean_last100"):
    return statistics.median(r[key] for r in runs)


@pytest.mark.slow
@not_learning_group
def test_online_target_alone_stops_learning(other_runs):
    """06b: "the online-network target alone is enough to stop learning".

    Every seed stays below 30 (a random policy: ~22)."""
    assert max(r["best_mean100"] for r in other_runs["online_target"]) < 30, other_runs["online_target"]


@pytest.mark.slow
@learning_group
def test_correct_dqn_learns_and_missing_zero_grad_only_slows(learning_runs):
    """06b: the correct DQN learns (median of the last 100 returns above 80), and "the missing
    zero_grad alone only slows it down" (medians over seeds)."""
    slow, good = _median(learning_runs["no_zero_grad"]), _median(learning_runs["correct"])
    assert good > 80, learning_runs["correct"]
    assert 50 < slow < good, (slow, good)


@pytest.mark.slow
@not_learning_group
def test_online_target_with_gradient_through_it_learns(other_runs):
    """06b: "the online-target bug together with the missing no_grad learns again"."""
    assert _median(other_runs["online_and_through"]) > 80, other_runs["online_and_through"]


@pytest.mark.slow
@not_learning_group
def test_chapter_three_bugs_stay_at_random_level(other_runs):
    """06b: the chapter's snippet (online-net target, gradient through it, no zero_grad, MSE,
    no clipping) never learns, on every seed, while the correct DQN does (the test above)."""
    assert max(r["best_mean100"] for r in other_runs["chapter"]) < 30, other_runs["chapter"]


def test_the_two_fixtures_cover_every_bug_variant():
    assert sorted(LEARNING + NOT_LEARNING) == sorted(BUG_VARIANTS)
