"""Test-wide settings. One BLAS thread: on small shared machines threaded OpenBLAS made the
agents' small matmuls tens of times slower (npm test sets the same variables)."""

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

# Shared test helpers next to this file (training_claims) import by name; pytest's importlib
# mode does not put the test folder on sys.path by itself.
import sys as _sys
from pathlib import Path as _Path

_sys.path.insert(0, str(_Path(__file__).resolve().parent))

import pytest as _pytest


@_pytest.fixture(autouse=True)
def _no_leftover_ipython_shell():
    """Lesson code that displays things creates IPython's InteractiveShell singleton; left
    behind, it changes how later tests' check()/display() output looks (HTML instead of text).
    Clearing it after every test keeps the result independent of test order and of how
    pytest-xdist spreads the tests over processes."""
    yield
    import sys

    if "IPython" in sys.modules:
        from IPython.core.interactiveshell import InteractiveShell

        InteractiveShell.clear_instance()


CALLS_BEFORE_STOP = 15


@_pytest.fixture
def stop_after_a_few_calls(monkeypatch):
    """A student who pressed Stop a few episodes into a training: ``rlf.runtime.stop_requested()``
    answers True after CALLS_BEFORE_STOP calls. Reset ``calls["n"] = 0`` before each cell to
    stop each cell's training a few episodes in."""
    import rlf.runtime as rt

    calls = {"n": 0}

    def stop_requested():
        calls["n"] += 1
        return calls["n"] > CALLS_BEFORE_STOP

    monkeypatch.setattr(rt, "stop_requested", stop_requested)
    rt.training_finished()
    yield calls
    rt.training_finished()
