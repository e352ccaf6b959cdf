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
this file fail until ``k``/``n``/budgets are changed). The figures of the latest measurement
are in each claim's ``why``.
"""

from __future__ import annotations

import json
import math
import re
import statistics
from pathlib import Path

import pytest

from training_claims import CLAIMS, spread_phrase, summary

ROOT = Path(__file__).resolve().parents[2]
SPREAD = ROOT / "tests" / "fixtures" / "training-spread.jsonl"
MAX_FALSE_FAILURE = 1e-3

# claim -> (n seeds run by the test, k that must solve within the config's budget)
PLAN = {
    "ppo": (3, 2),
    "ppo-browser": (3, 2),
    "a2c": (3, 2),
    "reinforce": (3, 2),
    "reinforce-baseline": (3, 2),
    "dqn-browser": (3, 2),
}


# lesson -> the claims whose measured spread it quotes (spread_phrase's exact words)
LESSON_QUOTES = {
    "04e-policy-gradients": ["a2c", "reinforce"],
    "04f-ppo-rlhf": ["ppo", "ppo-browser"],
    "06b-dqn-cartpole": ["dqn-browser"],
    "06c-reinforce-cartpole": ["reinforce", "reinforce-baseline"],
}


def _spread() -> list[dict]:
    return [json.loads(line) for line in SPREAD.read_text().splitlines() if line.strip()]


def _budget(claim: str) -> int:
    c = CLAIMS[claim]
    cfg = c.config() if c.config else __import__("rlf.agents", fromlist=["ALGORITHMS"]).ALGORITHMS[c.algo][0]()
    return int(c.overrides.get("total_steps", cfg.total_steps))


def miss_probability(steps: list[int | None], budget: int) -> float:
    """Log-normal tail beyond ``budget`` of the solved runs, plus the never-solved fraction."""
    solved = [s for s in steps if s is not None]
    never = (len(steps) - len(solved)) / len(steps)
    logs = [math.log(s) for s in solved]
    mu, sd = statistics.fmean(logs), statistics.stdev(logs)
    tail = 0.5 * math.erfc((math.log(budget) - mu) / (sd * math.sqrt(2)))
    return never + (1 - never) * tail


def false_failure(p: float, n: int, k: int) -> float:
    """P(more than n - k of n independent seeds miss)."""
    return sum(math.comb(n, j) * p**j * (1 - p) ** (n - j) for j in range(n - k + 1, n + 1))


def spread_of(claim: str) -> list[int | None]:
    return [r["steps_to_475"] for r in _spread() if r["claim"] == claim]


@pytest.mark.parametrize("claim", sorted(PLAN))
def test_design_false_failure_rate(claim):
    """The k-of-n rule of each claim fails falsely less than once in 1,000 runs."""
    steps = spread_of(claim)
    assert len(steps) >= 10, f"{claim}: measure at least 10 runs (measure_training_spread.py)"
    n, k = PLAN[claim]
    p = miss_probability(steps, _budget(claim))
    assert false_failure(p, n, k) < MAX_FALSE_FAILURE, (claim, p, false_failure(p, n, k))


def test_false_failure_arithmetic():
    assert false_failure(0.1, 3, 2) == pytest.approx(3 * 0.01 * 0.9 + 0.001)
    assert false_failure(0.0, 3, 3) == 0.0
    # one never-solved run of four, the rest far inside the budget: p is the never fraction
    assert miss_probability([100, 110, 120, None], 10**9) == pytest.approx(0.25, abs=1e-9)
    # the log-normal tail at the log-mean is one half
    assert miss_probability([100, 10_000], 1_000) == pytest.approx(0.5)


@pytest.mark.slow
@pytest.mark.parametrize("claim", sorted(PLAN))
def test_solves_cartpole_on_most_seeds(claim):
    n, k = PLAN[claim]
    budget = _budget(claim)
    runs = [summary(CLAIMS[claim].run(seed)) for seed in range(n)]
    solved = [r["steps_to_475"] for r in runs if r["steps_to_475"] is not None and r["steps_to_475"] <= budget]
    assert len(solved) >= k, (claim, runs)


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
