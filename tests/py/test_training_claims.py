"""What the lessons say about long CartPole trainings, asserted so that it holds on every CPU.

Why statistics: a CPython training of thousands of updates follows a different path on another
CPU (OpenBLAS and numpy pick CPU-specific kernels, the last bits differ, the chaos does the
rest). So no test here checks one seed's step count. Each claim trains ``n`` seeds and passes
when at least ``k`` of them meet it. ``k`` and ``n`` come from the spread measured over seeds
*and* CPU kernels (``tests/fixtures/training-spread.jsonl``, made by
``measure_training_spread.py`` under ``OPENBLAS_CORETYPE=Haswell`` and ``Prescott``, plus the
figures measured earlier on an Intel Xeon and in Pyodide):

* ``p`` = the chance that one seed misses: the log-normal tail of the measured steps-to-475
  beyond the budget, plus the fraction of measured runs that never solved;
* a false failure needs more than ``n - k`` misses out of ``n``:
  ``P = sum_{j > n-k} C(n, j) p^j (1 - p)^(n-j)``.

``test_design_false_failure_rate`` recomputes ``p`` and ``P`` from the committed spread and
fails when ``P >= 1e-3`` (a rerun of the measurement that widens the spread therefore makes
this file fail until ``k``/``n``/budgets are changed).

Latest measurement (124 rows: AMD EPYC with the Haswell and Prescott kernels, the figures quoted
earlier for an Intel Xeon and for Pyodide, held-out Pyodide seeds from the bench; dqn-browser
and ppo-browser re-measured on 2026-12-21 for their new presets, with Pyodide seeds 100-109 of
bench/reports/deep.json):

==================  ========  =====  ==========  =========  ========
claim               budget    runs   p (miss)    k of n     P(false)
==================  ========  =====  ==========  =========  ========
dqn-browser          400,000     20     5.1e-05  3 of 3     1.5e-04
ppo                  150,000     10       0.130  1 of 4     2.8e-04
ppo-browser          200,000     30     2.8e-05  3 of 3     8.3e-05
reinforce            300,000      7       0.132  1 of 4     3.0e-04
reinforce-baseline   300,000      7       0.007  2 of 3     1.6e-04
==================  ========  =====  ==========  =========  ========

(``runs`` counts a seed that two kernels took along the same path once. A2C makes no solve
claim: one of its measured seeds never solved within the 200k budget.)
"""

from __future__ import annotations

import json
import math
import re
import statistics
from pathlib import Path

import pytest

from training_claims import CLAIMS, distinct_runs, spread_phrase, summary

ROOT = Path(__file__).resolve().parents[2]
SPREAD = ROOT / "tests" / "fixtures" / "training-spread.jsonl"
MAX_FALSE_FAILURE = 1e-3

# claim -> (n seeds run by the test, k that must solve within the config's budget)
PLAN = {
    "ppo": (4, 1),
    "ppo-browser": (3, 3),
    "reinforce": (4, 1),
    "reinforce-baseline": (3, 2),
    "dqn-browser": (3, 3),
}


# lesson -> the claims whose measured spread it quotes (spread_phrase's exact words)
LESSON_QUOTES = {
    "04e-policy-gradients": ["reinforce"],
    "04f-ppo-rlhf": ["ppo", "ppo-browser"],
    "06b-dqn-cartpole": ["dqn-browser"],
    "06c-reinforce-cartpole": ["reinforce", "reinforce-baseline"],
}


def _spread() -> list[dict]:
    return [json.loads(line) for line in SPREAD.read_text().splitlines() if line.strip()]


def _budget(claim: str) -> int:
    from rlf.agents import ALGORITHMS

    c = CLAIMS[claim]
    cfg = c.config() if c.config else ALGORITHMS[c.algo][0]()
    return int(c.overrides.get("total_steps", cfg.total_steps))


# 5% quantiles of the chi-square distribution, df = 1..30 (for an upper confidence bound on sd)
_CHI2_05 = [0.00393, 0.103, 0.352, 0.711, 1.145, 1.635, 2.167, 2.733, 3.325, 3.940, 4.575, 5.226,
            5.892, 6.571, 7.261, 7.962, 8.672, 9.390, 10.117, 10.851, 11.591, 12.338, 13.091, 13.848,
            14.611, 15.379, 16.151, 16.928, 17.708, 18.493]


def miss_probability(steps: list[int | None], budget: int) -> float:
    """The chance that one seed misses the budget, estimated so as not to flatter the test.

    A log-normal fit to the solved runs' steps, with its mean and spread each replaced by a
    one-sided 95% upper confidence bound (``mu + 1.645 sd / sqrt(m)``; ``sd * sqrt((m - 1) /
    chi2_0.05(m - 1))``), so that a handful of runs cannot make the tail look thin; plus the
    fraction of runs that never solved."""
    solved = [s for s in steps if s is not None]
    m = len(solved)
    never = (len(steps) - m) / len(steps)
    logs = [math.log(s) for s in solved]
    mu, sd = statistics.fmean(logs), statistics.stdev(logs)
    df = m - 1
    chi2 = _CHI2_05[df - 1] if df <= len(_CHI2_05) else df - 1.645 * math.sqrt(2 * df)
    mu_up, sd_up = mu + 1.645 * sd / math.sqrt(m), sd * math.sqrt(df / chi2)
    tail = 0.5 * math.erfc((math.log(budget) - mu_up) / (sd_up * math.sqrt(2)))
    return never + (1 - never) * tail


def false_failure(p: float, n: int, k: int) -> float:
    """P(more than n - k of n independent seeds miss)."""
    return sum(math.comb(n, j) * p**j * (1 - p) ** (n - j) for j in range(n - k + 1, n + 1))


def spread_of(claim: str) -> list[int | None]:
    """Steps to 475 of every distinct measured run of ``claim`` (``distinct_runs``)."""
    return distinct_runs(_spread(), claim)


@pytest.mark.parametrize("claim", sorted(PLAN))
def test_design_false_failure_rate(claim):
    """The k-of-n rule of each claim fails falsely less than once in 1,000 runs."""
    steps = spread_of(claim)
    assert len(steps) >= 5, f"{claim}: measure at least 5 runs (measure_training_spread.py)"
    n, k = PLAN[claim]
    p = miss_probability(steps, _budget(claim))
    assert false_failure(p, n, k) < MAX_FALSE_FAILURE, (claim, p, false_failure(p, n, k))


def test_false_failure_arithmetic():
    assert false_failure(0.1, 3, 2) == pytest.approx(3 * 0.01 * 0.9 + 0.001)
    assert false_failure(0.0, 3, 3) == 0.0
    # one never-solved run of four, the rest far inside the budget: p is the never fraction
    assert miss_probability([100, 110, 120, None], 10**9) == pytest.approx(0.25, abs=1e-9)
    # the bounds widen the tail: at the sample's own log-mean the estimate is above one half
    assert miss_probability([100, 10_000, 1_000], 1_000) > 0.5
    # and more runs with the same spread make it shrink
    few = miss_probability([900, 1_000, 1_100], 2_000)
    many = miss_probability([900, 1_000, 1_100] * 10, 2_000)
    assert many < few


@pytest.mark.slow
@pytest.mark.parametrize("claim", sorted(PLAN))
def test_solves_cartpole_on_enough_seeds(claim):
    """At least k of seeds 0..n-1 reach mean100 >= 475 within the config's own budget.

    Seeds are trained in order and the test stops as soon as the outcome is decided (k solved,
    or more than n - k missed): the same event as training all n, usually at a fraction of the
    cost."""
    n, k = PLAN[claim]
    budget = _budget(claim)
    runs, solved = [], 0
    for seed in range(n):
        r = summary(CLAIMS[claim].run(seed))
        runs.append(r)
        solved += r["steps_to_475"] is not None and r["steps_to_475"] <= budget
        if solved >= k or len(runs) - solved > n - k:
            break
    assert solved >= k, (claim, f"{solved} of {len(runs)} solved, needed {k} of {n}", runs)


@pytest.mark.parametrize("lesson", sorted(LESSON_QUOTES))
def test_lessons_quote_the_measured_spread(lesson):
    """A lesson states a training's spread over seeds and CPUs, never one seed's count; the
    figures it quotes are those of the committed measurement."""
    text = (ROOT / "lessons" / f"{lesson}.md").read_text(encoding="utf-8")
    assert "{{phrase:" not in text
    flat = re.sub(r"\s+", " ", text)
    for claim in LESSON_QUOTES[lesson]:
        phrase = spread_phrase(_spread(), claim)
        assert phrase in flat, f"{lesson} should say: {phrase}"


def test_04f_qualifies_ppo_with_the_statistic_the_test_uses():
    """04f states PPO's solve with the per-seed miss chance and the k of n the test asks for
    (it once said "150k reaches 475" unqualified, while the test needs 1 seed of 4)."""
    flat = re.sub(r"\s+", " ", (ROOT / "lessons" / "04f-ppo-rlhf.md").read_text(encoding="utf-8"))
    m = re.search(r"All (\w+) got there, but .*? leaves about a (\d+) % chance that a given seed needs more "
                  r"than (\d+)k steps, so the test asks only that (\d+) seeds? of (\d+) reaches 475", flat)
    assert m, "04f should qualify PPO's 150k solve with the tested statistic"
    everyone, percent, budget_k, k, n = m.groups()
    steps = spread_of("ppo")
    assert None not in steps and everyone == {10: "ten"}[len(steps)]
    assert int(budget_k) * 1000 == _budget("ppo")
    assert int(percent) == round(100 * miss_probability(steps, _budget("ppo")))
    assert (int(n), int(k)) == PLAN["ppo"]
    assert "PPO reaches a 100-episode mean of 475, the fastest" not in flat
