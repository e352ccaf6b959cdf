"""No graded exercise is answered by shipped code unless it is marked open_book: one call of a
function, class or method the student wheel ships, or a short composition of one, on the
exercise's own inputs (what the scan does not cover is in its docstring).

The scan (``library_solver_scan.py``) runs in a subprocess, in a scratch directory: it calls
several hundred library functions on made-up inputs, and their side effects (module state,
files) must not reach the other tests.  Both sides: the lessons as they are give no hit, and a
planted leak (the exercise's own reference solver added to ``rlf.tabular`` under a private name)
is found.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

SCAN = Path(__file__).with_name("library_solver_scan.py")


def _scan(*extra: str) -> dict:
    out = subprocess.run([sys.executable, str(SCAN), *extra], capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-2000:]
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_only_open_book_exercises_are_answered_by_shipped_code() -> None:
    res = _scan()
    # the scan did look: every randomised or coding exercise of the course, hundreds of functions,
    # classes and methods
    assert {"s12-b1", "s12-b4", "s12-c1", "s12-c2", "s63-c1"} <= set(res["ids"])
    assert res["functions"] > 400 and res["calls"] > 1000 and res["unimported"] == []
    hit = {ex for ex, _ in res["hits"]}
    assert hit <= set(res["open_book"]), f"exercises shipped code answers, not marked open_book: {sorted(hit - set(res['open_book']))}"
    # and it finds the short compositions it is meant to find (zero-filled inputs, first element)
    assert ["s12-b1", "rlf.agents.advantages:compute_gae"] in res["hits"]
    assert ["s63-c1", "rlf.agents.advantages:compute_gae"] in res["hits"]
    assert {"s10-c1", "s12-b6", "s12-c4"} <= set(res["open_book"])  # found by hand, marked the same way


@pytest.mark.parametrize("planted", ["s12-b4", "s12-c1", "s12-c2:renamed", "s12-b1:renamed"])
def test_the_scan_finds_a_planted_solver(planted: str) -> None:
    exercise, _, how = planted.partition(":")
    # a planted solver is found by one call: the compositions are left out here (they cost the
    # scan half its time and the test above runs them)
    res = _scan("--plant", exercise, "--no-compositions", *(["--renamed"] if how else []))
    assert [exercise, "rlf.tabular:_planted"] in res["hits"]


def test_an_open_book_exercise_says_so_in_the_master_and_in_every_result() -> None:
    """The sentence reaches the judge through the master, and each of its results carries it."""
    sys.path[:0] = [str(SCAN.parents[2] / "tools"), str(SCAN.parents[2] / "py")]
    from lessons import load_lesson
    from rlf.judge.assign import assign_all
    from rlf.judge.judge import grade_submission

    nb = load_lesson(SCAN.parents[2] / "lessons" / "10-interview-prep.md")
    result = assign_all(nb, name="10-interview-prep.md")
    why = result.master["exercises"]["s10-c1"]["open_book"]
    assert "rlf.bandits.UCB1" in why
    assert not any("open_book" in e for k, e in result.master["exercises"].items() if k != "s10-c1")
    report = grade_submission(result.master, result.instructor, "s0000001")
    [r] = [r for r in report.results if r.exercise == "s10-c1"]
    assert r.points == r.max_points == 3 and r.details["open_book"] == why
    assert all("open_book" not in x.details for x in report.results if x.exercise != "s10-c1")
