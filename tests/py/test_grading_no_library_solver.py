"""No graded exercise is answered by one call of a function the student wheel ships, on the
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


def test_no_shipped_function_answers_a_graded_exercise() -> None:
    res = _scan()
    # the scan did look: every randomised or coding exercise of the course, hundreds of functions
    assert {"s12-b1", "s12-b4", "s12-c1", "s12-c2", "s63-c1"} <= set(res["ids"])
    assert res["functions"] > 200 and res["calls"] > 100 and res["unimported"] == []
    assert res["hits"] == [], f"exercises a student answers with one library call: {res['hits']}"


@pytest.mark.parametrize("planted", ["s12-b4", "s12-c1", "s12-c2:renamed", "s12-b1:renamed"])
def test_the_scan_finds_a_planted_solver(planted: str) -> None:
    exercise, _, how = planted.partition(":")
    res = _scan("--plant", exercise, *(["--renamed"] if how else []))
    assert [exercise, "rlf.tabular:_planted"] in res["hits"]
