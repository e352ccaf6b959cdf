"""Cooperative stop for long loops: ``stop_requested()`` and ``clear_stop()``.

The lesson page's **Stop** button writes the flag file ``.rlf-stop`` at the root of the
JupyterLite drive; in the browser's Python (Pyodide) it is ``/drive/.rlf-stop``, read
synchronously through JupyterLite's DriveFS and service worker (about 15 ms a read). Its
content is empty, or one JSON object ``{"schema": "rlf.stop/1", "token": "..."}``: a new token
is a new request. The page never deletes the file (it rewrites it empty once the kernel is
idle), and this module never writes it.

Training loops call :func:`stop_requested` as often as they like: it reads the flag at most
once every 0.25 s and otherwise answers from memory, so a check costs nanoseconds::

    from rlf.runtime import stop_requested
    for episode in range(n_episodes):
        if stop_requested():
            print(f"stopped after {episode} episodes")
            break
        ...

Outside the browser (CPython, tests) there is no flag file and it always returns False,
unless a test points :data:`STOP_PATH` somewhere else.

>>> clear_stop(); stop_requested()
False

With a flag file (what the Stop button writes):

>>> import json, os, tempfile, rlf.runtime as rt
>>> rt.STOP_PATH = os.path.join(tempfile.mkdtemp(), ".rlf-stop")
>>> _ = open(rt.STOP_PATH, "w").write(json.dumps({"schema": "rlf.stop/1", "token": "t1"}))
>>> rt._state["checked"] = float("-inf"); rt.stop_requested()
True
>>> rt.clear_stop(); rt.stop_requested()   # acknowledged
False
>>> _ = open(rt.STOP_PATH, "w").write(json.dumps({"schema": "rlf.stop/1", "token": "t2"}))
>>> rt.stop_requested()                    # within 0.25 s of the last read: answered from memory
False
>>> rt._state["checked"] -= rt.CHECK_INTERVAL; rt.stop_requested()
True
>>> try:
...     rt.raise_if_stopped()
... except rt.StopRequested as e:  # a KeyboardInterrupt: ends a cell like Ctrl+C would
...     print(e)
stopped by the Stop button
>>> rt.stop_requested()
False
>>> rt.STOP_PATH = "/drive/.rlf-stop"

**Stop is a normal ending.** A training loop that stops early says so with
:func:`training_stopped`; the lesson's checks of what training reached then use
:func:`check_claim` instead of ``assert``: after a stopped run it reports the partial run and
does not fail; after a full run it is an ``assert``::

    for step in range(1, TOTAL_STEPS + 1):
        if stop_requested():
            training_stopped(step)
            break
        ...
    check_claim(mean_return > 100, "DQN should beat the random policy")

>>> rt.training_stopped(1200)
>>> rt.check_claim(False, "DQN should beat the random policy")
training was stopped after 1200 steps; these numbers are from a partial run (not checked: DQN should beat the random policy)
False
>>> rt.partial_run()
{'steps': 1200, 'unit': 'steps'}

The first :func:`stop_requested` of a later cell (a new training run) forgets the stopped
run; so does :func:`training_finished`:

>>> rt.training_finished(); rt.partial_run() is None
True
>>> rt.check_claim(True, "fine")
True
>>> rt.check_claim(False, "DQN should beat the random policy")
Traceback (most recent call last):
AssertionError: DQN should beat the random policy
"""

from __future__ import annotations

import json
import sys
import time

__all__ = ["STOP_PATH", "CHECK_INTERVAL", "stop_requested", "clear_stop", "StopRequested",
           "raise_if_stopped", "training_stopped", "training_finished", "partial_run", "check_claim"]

STOP_SCHEMA = "rlf.stop/1"
STOP_PATH = "/drive/.rlf-stop"
CHECK_INTERVAL = 0.25  # seconds between reads of the flag

_state = {"checked": float("-inf"), "token": None, "acknowledged": None, "first_seen": {},
          "partial": None, "cell": object()}


class StopRequested(KeyboardInterrupt):
    """Raised by :func:`raise_if_stopped` when the student pressed Stop."""


def _read_token() -> str | None:
    try:
        with open(STOP_PATH, encoding="utf-8") as f:
            text = f.read()
    except OSError:  # no drive (CPython, private window) or no flag yet
        return None
    if not text.strip():
        return None
    try:
        data = json.loads(text)
    except ValueError:
        return None
    if isinstance(data, dict) and data.get("schema") == STOP_SCHEMA and isinstance(data.get("token"), str):
        return data["token"]
    return None


def _execution_count():
    """The notebook cell being run (IPython's counter), or None outside a notebook."""
    ipython = sys.modules.get("IPython")
    shell = ipython.get_ipython() if ipython is not None and hasattr(ipython, "get_ipython") else None
    return getattr(shell, "execution_count", None)


def stop_requested() -> bool:
    """True once the student has pressed Stop (until :func:`clear_stop`). Cheap: the flag is read
    at most every ``CHECK_INTERVAL`` seconds. A request seen while an earlier cell ran is stale:
    a later cell does not inherit it."""
    now = time.monotonic()
    if now - _state["checked"] >= CHECK_INTERVAL:
        _state["checked"] = now
        _state["token"] = _read_token()
        count = _execution_count()
        if count is not None and count != _state["cell"]:
            _state["cell"] = count
            _state["partial"] = None  # a new cell polls for Stop: a new run, the old stop is history
    token = _state["token"]
    if token is None or token == _state["acknowledged"]:
        return False
    count = _execution_count()
    first = _state["first_seen"].setdefault(token, count)
    return first == count


def clear_stop() -> None:
    """Acknowledge the current stop request, so :func:`stop_requested` is False until the next
    one. Call it before a loop that should not inherit an earlier Stop."""
    _state["checked"] = time.monotonic()
    _state["token"] = _read_token()
    _state["acknowledged"] = _state["token"]


def raise_if_stopped() -> None:
    """Raise :class:`StopRequested` (a KeyboardInterrupt) when Stop was pressed."""
    if stop_requested():
        clear_stop()
        raise StopRequested("stopped by the Stop button")


def training_stopped(steps: int, unit: str = "steps") -> None:
    """Record that the training run in this cell ended early (Stop) after ``steps`` ``unit``."""
    _state["partial"] = {"steps": int(steps), "unit": str(unit)}


def training_finished() -> None:
    """Forget a stopped run (the next checks are of a complete one)."""
    _state["partial"] = None


def partial_run() -> dict | None:
    """``{"steps": n, "unit": "steps"}`` when the last training run was stopped, else None."""
    return dict(_state["partial"]) if _state["partial"] else None


def check_claim(condition: object, message: str) -> bool:
    """Assert a lesson's claim about what training reached, unless that training was stopped.

    After a stopped run (:func:`training_stopped`) it prints that the numbers are from a
    partial run and returns False; otherwise it raises ``AssertionError(message)`` when
    ``condition`` is false, and returns True.
    """
    partial = _state["partial"]
    if partial:
        print(f"training was stopped after {partial['steps']} {partial['unit']}; "
              f"these numbers are from a partial run (not checked: {message})")
        return False
    if not condition:
        raise AssertionError(message)
    return True
