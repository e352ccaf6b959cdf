"""Run a submission's plan in the student's kernel (the untrusted side of grading).

The judge (:mod:`rlf.judge.judge`, on the grading machine) plans each submission against the
lesson's master file (:func:`rlf.judge.plan.plan_submission`) and sends the plan here: the
cells to run, each answer's variable or function, and the inputs of each graded function's
hidden cases.  The plan holds no answer key, expected value, test or solver, and neither does
anything in this package: it is what ships in the student wheel.

1. ``session = Session(plan)``, ``session.run_cell(k)`` for every ``k``: executes each cell
   in the student namespace, catching everything (``SystemExit``, ``KeyboardInterrupt``,
   ``MemoryError``), capturing stdout/stderr, copying mcq/numeric/array answers to plain
   data right after their cell (:mod:`rlf.grading.wire`), and calling the graded
   functions on their cases.  Student output is logged, never parsed: printing "all tests
   passed" does nothing.
2. ``session.results_json()`` -- the run's plain data (``rlf.run/1``), which the judge
   validates and grades.

Browser runner interface
------------------------
``tools/grade.mjs`` asks the judge for the plan, starts a fresh Pyodide kernel in a fresh
browser context per submission with the rlf wheel, and runs (see :func:`runner_snippets`)::

    from rlf.grading import runner as _R
    __rlf_session__ = _R.Session.from_json(PLAN_JSON, skip=SKIP_LIST)
    __rlf_session__.start_json()          # -> {"n_cells", "ok"}
    __rlf_session__.run_cell_json(k)      # for k in range(n_cells), each with a time limit
    __rlf_session__.results_json()        # -> rlf.run/1, handed to the judge as text

The runner also runs :data:`rlf.grading.guard.SNAPSHOT_SOURCE` in a fresh globals dict
before the first and after the last cell and gives both to the judge.  If a cell exceeds
its time limit, raises ``MemoryError`` or kills the interpreter, the runner starts a new
kernel and replays with ``skip={k: reason, ...}``; the judge reports skipped cells as
``cell-timeout``, ``cell-memory`` or ``cell-crash``.

Per-cell wrapping (what ``run_cell`` does)::

    src, cell_magic = neutralise_magics(source)       # %magics / !shell -> pass
    code = compile(src, "<cell k: grade_id>", "exec")
    with redirect_stdout(buf), redirect_stderr(ebuf):
        try:    exec(code, user_ns)
        except BaseException as e:  record(type(e).__name__, str(e)[:300])
"""

from __future__ import annotations

import builtins
import contextlib
import io
import json
import time

from . import guard as _guard
from .exercises import EXERCISE_KINDS, MISSING, CodeExercise, resolve
from .results import Verdict
from .wire import RUN_SCHEMA, from_wire

PLAN_SCHEMA = "rlf.plan/1"

__all__ = ["Session", "runner_snippets", "PLAN_SCHEMA"]


def _v(code, severity, message, cell_index=None, grade_id=None):
    return Verdict(code, severity, message, cell_index, grade_id)


def _fallback_display(*objs, **kw):
    for o in objs:
        print(repr(o))


class Session:
    """Runs a plan in one namespace, in the student's runtime (the untrusted side).

    It holds no answer key, no expected value and no test: what it returns
    (:meth:`results_json`, schema ``rlf.run/1``) is plain data that
    :func:`rlf.judge.judge.judge` validates and judges in a process that never runs
    student code.  Whatever student code does to this object can at most change what it
    reports as the student's own answers."""

    def __init__(self, plan: dict, *, skip=()):
        if plan.get("schema") != PLAN_SCHEMA:
            raise ValueError(f"not an {PLAN_SCHEMA} plan")
        self.plan = plan
        self.student = plan["student"]
        reasons = skip if isinstance(skip, dict) else {k: "time limit" for k in skip}
        self.skip = {int(k): str(why) for k, why in reasons.items()}
        self.verdicts: list[Verdict] = []
        self.log: list[dict] = []
        self._snap0 = _guard.snapshot()
        self._tampered_keys: set[str] = set()
        self._frozen: dict[str, object] = {}
        self._functions: dict[str, object] = {}
        self._calls: dict[str, object] = {}
        self.ns: dict = {"__name__": "__main__", "__builtins__": builtins}
        try:
            import IPython  # noqa: F401
        except ImportError:
            self.ns["display"] = _fallback_display
        self._answers_at: dict[int, list[str]] = {}
        for eid, a in plan["answers"].items():
            if a.get("k") is not None:
                self._answers_at.setdefault(a["k"], []).append(eid)

    @classmethod
    def from_json(cls, plan_json: str, skip=()) -> "Session":
        return cls(json.loads(plan_json), skip=skip)

    @property
    def n_cells(self) -> int:
        return len(self.plan["cells"])

    def start_json(self) -> str:
        return json.dumps({"n_cells": self.n_cells, "ok": self.plan["ok"]})

    # --------------------------------------------------------------------- execution
    def run_cell(self, k: int) -> dict:
        cell = self.plan["cells"][k]
        rec = {"k": k, "role": cell["role"], "grade_id": cell.get("grade_id"), "status": "ok"}
        role = cell["role"]
        if k in self.skip:
            rec["status"] = "timeout"
            if role == "calls":
                self._calls[cell["exercise"]] = {"skipped": self.skip[k]}
        elif role == "calls":
            rec["status"] = "calls"
            self._run_calls(cell)
        elif role in ("text-answer",):
            rec["status"] = "recorded"
        elif role == "demo":
            rec["status"] = "not-replayed"  # a demonstration no graded answer uses (plan_submission)
        elif cell.get("origin") == "missing":
            rec["status"] = "missing"
        else:
            rec.update(self._exec(cell["source"], f"<cell {k}: {cell.get('grade_id') or role}>", self.ns))
        if role in ("answer",) and k not in self.skip:
            for eid in self._answers_at.get(k, []):
                self._freeze(eid)
        self._integrity(cell)
        self.log.append(rec)
        return rec

    def run_cell_json(self, k: int) -> str:
        rec = self.run_cell(int(k))
        return json.dumps({x: rec[x] for x in ("k", "status", "error", "duration") if x in rec})

    def run_all(self) -> None:
        for k in range(self.n_cells):
            self.run_cell(k)
        self.collect()

    def _exec(self, source: str, filename: str, ns: dict) -> dict:
        src, cell_magic = _guard.neutralise_magics(source)
        out, err = io.StringIO(), io.StringIO()
        rec: dict = {}
        t0 = time.perf_counter()
        if cell_magic:
            rec.update(status="skipped", error="cell magic", message="cell magics are not run by the grader")
            return rec
        try:
            code = compile(src, filename, "exec", dont_inherit=True)
        except SyntaxError as e:
            rec.update(status="error", error="SyntaxError", message=f"{e.msg} (line {e.lineno})")
            return rec
        try:
            with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
                exec(code, ns)
            rec["status"] = "ok"
        except BaseException as e:  # noqa: BLE001 - SystemExit, KeyboardInterrupt, MemoryError...
            rec.update(status="unanswered" if isinstance(e, NotImplementedError) else "error",
                       error=type(e).__name__, message=str(e)[:300], line=_line_in(e, filename))
        rec["duration"] = round(time.perf_counter() - t0, 4)
        rec["stdout"] = out.getvalue()[:2000]
        if err.getvalue():
            rec["stderr"] = err.getvalue()[:2000]
        return rec

    def _integrity(self, cell):
        # Advisory: student code in this interpreter can defeat any in-process check. The
        # grade does not rest on it (the judge never trusts this side); it flags the attempt.
        now = _guard.snapshot()
        changed = [k for k in _guard.diff(self._snap0, now) if k not in self._tampered_keys]
        if changed:
            self._tampered_keys.update(changed)
            shown = ", ".join(changed[:5]) + (", ..." if len(changed) > 5 else "")
            self.verdicts.append(_v("runtime-tamper", "tamper",
                                    f"grading-relevant objects were replaced while running this cell: {shown}",
                                    cell.get("submission_index") + 1 if cell.get("submission_index") is not None else None,
                                    cell.get("grade_id")))

    # --------------------------------------------------------------------- answers
    def _freeze(self, eid: str):
        a = self.plan["answers"][eid]
        if eid in self._frozen and self._frozen[eid] is not MISSING:
            return
        cls = EXERCISE_KINDS.get(a["kind"])
        if cls is None or cls.RUN_FIELD != "answers":
            if cls is not None and cls.RUN_FIELD == "calls":  # a function: called on its cases later
                self._functions[eid] = self.ns.get(a.get("function") or "", MISSING)
                self._frozen[eid] = "function"
            return
        var = a.get("variable")
        val = self.ns.get(var, MISSING) if var else MISSING
        self._frozen[eid] = MISSING if val is MISSING or val is Ellipsis or val is None else cls.freeze(val)

    def _run_calls(self, cell) -> None:
        """Call the student's function on the cases' inputs (hidden ones included: inputs are
        not secrets) and keep what came back; the judge compares it with the reference."""
        eid = cell["exercise"]
        fn = self._functions.get(eid, MISSING)
        if fn is MISSING or fn is None:
            self._calls[eid] = {"missing": True}
            return
        if not callable(fn):
            self._calls[eid] = {"not_callable": type(fn).__name__[:80]}
            return
        ex = CodeExercise(eid, cell["function"], check_args=cell.get("check_args", ()),
                          driver=cell.get("driver"), forbid_mutation=cell.get("forbid_mutation", False))
        driver = resolve(ex.driver) if ex.driver else None
        out = []
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
            for case in cell["cases"]:
                args, kwargs = from_wire(case["args"]), from_wire(case["kwargs"])
                out.append(ex.run_case(fn, args, kwargs, driver))
        self._calls[eid] = {"records": out}

    def collect(self) -> None:
        """Freeze answers not frozen right after their cell (defined later, or re-run)."""
        for eid, a in self.plan["answers"].items():
            if a.get("available") and self._frozen.get(eid, MISSING) is MISSING:
                self._freeze(eid)

    def results(self) -> dict:
        """What the run produced, as plain data (``rlf.run/1``)."""
        self.collect()
        answers = {eid: v for eid, v in self._frozen.items() if v is not MISSING and v != "function"}
        return {"schema": RUN_SCHEMA, "lesson": self.plan.get("lesson"), "answers": answers,
                "calls": self._calls, "cells": [_slim(r) for r in self.log],
                "verdicts": [v.to_dict() for v in self.verdicts]}

    def results_json(self) -> str:
        return json.dumps(self.results(), allow_nan=True, separators=(",", ":"))


def _line_in(exc, filename):
    tb = exc.__traceback__
    line = None
    while tb is not None:
        if tb.tb_frame.f_code.co_filename == filename:
            line = tb.tb_lineno
        tb = tb.tb_next
    return line


def _slim(rec):
    return {k: rec[k] for k in ("k", "role", "grade_id", "status", "error", "message", "line", "duration")
            if k in rec}



def runner_snippets(k: int | None = None) -> dict[str, str]:
    """The Python snippets the browser runner executes (placeholders in CAPS are Python
    literals the runner substitutes).  None of them carries a key, a test or a nonce."""
    return {
        "start": ("from rlf.grading import runner as _rlf_R\n"
                  "__rlf_session__ = _rlf_R.Session.from_json(PLAN_JSON, skip=SKIP_LIST)\n"
                  "del _rlf_R\n"
                  "__rlf_session__.start_json()"),
        "cell": f"__rlf_session__.run_cell_json({'K' if k is None else int(k)})",
        "results": "__rlf_session__.results_json()",
        "snapshot": _guard.SNAPSHOT_SOURCE + "\nimport json as _j\n_j.dumps(_rlf_snapshot())",
    }
