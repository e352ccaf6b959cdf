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
"""

from __future__ import annotations

import json
import sys
import time

__all__ = ["STOP_PATH", "CHECK_INTERVAL", "stop_requested", "clear_stop", "StopRequested",
           "raise_if_stopped"]

STOP_SCHEMA = "rlf.stop/1"
STOP_PATH = "/drive/.rlf-stop"
CHECK_INTERVAL = 0.25  # seconds between reads of the flag

_state = {"checked": float("-inf"), "token": None, "acknowledged": None, "first_seen": {}}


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
