"""Plan a submission against the master file, and run it in the student's runtime.

This module holds the two halves of grading that the judge (:mod:`rlf.judge.judge`)
does not: the *plan* (trusted; it runs no student code) and the *session* (untrusted; it
runs the student's code and knows nothing it could leak).

1. ``plan = plan_submission(master, submission, student_id)``
   Structural checks, no execution.  The plan rebuilds the lesson from the *master*:
   context, locked and key cells come from the release; only answer cells come from the
   submission (matched by ``grade_id``); the identity cell is replaced by
   ``set_student(<authoritative id>)``; cells the student added are dropped; the student's
   own test cells are not run.  After the last cell come ``calls`` entries: for each
   graded function, the inputs of its hidden cases (inputs are not secrets; expected
   results are, and stay with the judge).  Each problem found (malformed JSON, another
   lesson, deleted / reordered / retyped / added cells, edited metadata or locked cells,
   suspicious code) becomes a :class:`Verdict`.  The plan holds no answer key.
2. ``session = Session(plan)``, ``session.run_cell(k)`` for every ``k``: executes each cell
   in the student namespace, catching everything (``SystemExit``, ``KeyboardInterrupt``,
   ``MemoryError``), capturing stdout/stderr, copying mcq/numeric/array answers to plain
   data right after their cell (:mod:`rlf.grading.wire`), and calling the graded
   functions on their cases.  Student output is logged, never parsed: printing "all tests
   passed" does nothing.
3. ``session.results_json()`` -- the run's plain data (``rlf.run/1``), which the judge
   validates and grades.

Browser runner interface
------------------------
``tools/grade.mjs`` asks the judge for the plan, starts a fresh Pyodide kernel in a fresh
browser context per submission with the rlf wheel, and runs (see :func:`runner_snippets`)::

    from rlf.grading import autograde as _A
    __rlf_session__ = _A.Session.from_json(PLAN_JSON, skip=SKIP_LIST)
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

import ast
import builtins
import contextlib
import io
import json
import time

from . import guard as _guard
from rlf.judge.assign import checksum as _checksum
from .exercises import EXERCISE_KINDS, MISSING, CodeExercise, Exercise, resolve
from .ids import is_grade_id, lesson_of, normalise_student_id
from rlf.judge.replay import demo_decisions
from .results import Verdict
from .wire import RUN_SCHEMA, from_wire, to_wire

PLAN_SCHEMA = "rlf.plan/1"
MASTER_SCHEMA = "rlf.master/1"

__all__ = ["plan_submission", "Session", "grade_submission", "runner_snippets", "PLAN_SCHEMA"]

def _v(code, severity, message, cell_index=None, grade_id=None):
    return Verdict(code, severity, message, cell_index, grade_id)


def _src(cell) -> str:
    s = cell.get("source", "")
    return "".join(s) if isinstance(s, list) else (s if isinstance(s, str) else "")


def _nbg(cell) -> dict:
    md = cell.get("metadata") if isinstance(cell, dict) else None
    nbg = md.get("nbgrader") if isinstance(md, dict) else None
    return nbg if isinstance(nbg, dict) else {}


def _submitted_id(source: str) -> str | None:
    try:
        tree = ast.parse(source)
    except SyntaxError:
        return None
    for node in ast.walk(tree):
        if (isinstance(node, ast.Call) and isinstance(node.func, ast.Name)
                and node.func.id == "set_student" and node.args
                and isinstance(node.args[0], ast.Constant) and isinstance(node.args[0].value, str)):
            return node.args[0].value
    return None


# ==================================================================================== plan
def plan_submission(master: dict, submission, student_id: str, *, scan: bool = True) -> dict:
    """Structural comparison of a submission with the master; see module docstring.

    ``scan=False`` leaves out the static scan of answer cells (tests use it to show that the
    judge split alone keeps the grade honest when an attack slips past the scan).  A notebook
    this cannot read (wrongly typed fields, absurd sizes or nesting) is rejected with a
    ``malformed-notebook`` verdict; it never raises."""
    if master.get("schema") != MASTER_SCHEMA:
        raise ValueError(f"not an {MASTER_SCHEMA} master file")
    try:
        return _plan(master, submission, student_id, scan)
    except Exception as e:  # noqa: BLE001 - whatever the notebook holds, it is this submission's verdict
        base = {"schema": PLAN_SCHEMA, "lesson": master.get("lesson"), "release": master.get("release"),
                "student": student_id, "ok": False, "cells": [], "answers": {},
                "verdicts": [_v("malformed-notebook", "error",
                                f"the notebook could not be read ({type(e).__name__}: {str(e)[:160]})").to_dict()]}
        return _with_answers(base, master)


def _plan(master: dict, submission, student_id: str, scan: bool) -> dict:
    verdicts: list[Verdict] = []
    lesson = master.get("lesson")
    base = {"schema": PLAN_SCHEMA, "lesson": lesson, "release": master.get("release"),
            "student": student_id, "ok": False, "cells": [], "answers": {}, "verdicts": []}
    if master.get("schema") != MASTER_SCHEMA:
        raise ValueError(f"not an {MASTER_SCHEMA} master file")
    if isinstance(submission, (bytes, bytearray)):
        try:
            submission = submission.decode("utf-8")
        except UnicodeDecodeError:
            submission = None
            verdicts.append(_v("malformed-json", "error", "the file is not UTF-8 text"))
    if isinstance(submission, str):
        try:
            submission = json.loads(submission)
        except json.JSONDecodeError as e:
            verdicts.append(_v("malformed-json", "error",
                               f"the file is not valid notebook JSON (line {e.lineno}: {e.msg})"))
            submission = None
    nb = submission
    if nb is not None and not (isinstance(nb, dict) and nb.get("nbformat") == 4
                               and isinstance(nb.get("cells"), list)
                               and all(isinstance(c, dict) and c.get("cell_type") in ("code", "markdown", "raw")
                                       for c in nb["cells"])):
        verdicts.append(_v("malformed-notebook", "error", "not an nbformat-4 notebook"))
        nb = None
    if nb is None:
        base["verdicts"] = [v.to_dict() for v in verdicts]
        return _with_answers(base, master)

    cells = nb["cells"]
    md = nb.get("metadata") if isinstance(nb.get("metadata"), dict) else {}
    rlf_md = md.get("rlf") if isinstance(md.get("rlf"), dict) else None
    sub_lesson = rlf_md.get("lesson") if rlf_md else None
    gids = [(_nbg(c).get("grade_id")) for c in cells]
    master_gids = {c["grade_id"] for c in master["cells"] if c.get("grade_id")}
    sub_lessons = set()
    for g in gids:
        if isinstance(g, str) and is_grade_id(g):
            sub_lessons.add(lesson_of(g))
    if sub_lesson is None:
        verdicts.append(_v("notebook-metadata-stripped", "warning",
                           "the notebook's rlf metadata is missing; the lesson was inferred from cell ids"))
    if (sub_lesson is not None and sub_lesson != lesson) or (
        sub_lesson is None and sub_lessons and lesson not in sub_lessons
    ) or (sub_lessons and sub_lessons != {lesson} and not (set(gids) & master_gids)):
        other = sub_lesson or ", ".join(sorted(sub_lessons))
        verdicts.append(_v("wrong-lesson", "error",
                           f"this is a notebook of lesson {other}, not {lesson}; submit the {lesson} notebook"))
        base["verdicts"] = [v.to_dict() for v in verdicts]
        return _with_answers(base, master)
    if not (set(gids) & master_gids):
        verdicts.append(_v("wrong-lesson", "error",
                           f"no graded cell of lesson {lesson} was found in this notebook"))
        base["verdicts"] = [v.to_dict() for v in verdicts]
        return _with_answers(base, master)
    if rlf_md and rlf_md.get("release") and rlf_md.get("release") != master.get("release"):
        verdicts.append(_v("stale-release", "warning",
                           "this notebook comes from an older release of the lesson; "
                           "locked and test cells are taken from the current release"))
    if rlf_md and rlf_md.get("mode") == "instructor":
        verdicts.append(_v("instructor-build", "warning", "an instructor build was submitted"))

    # index by grade id
    by_gid: dict[str, int] = {}
    for j, g in enumerate(gids):
        if not isinstance(g, str):
            continue
        if g in by_gid:
            verdicts.append(_v("duplicate-grade-id", "warning",
                               f"{g} appears more than once; the first copy (cell {by_gid[g] + 1}) is used",
                               j + 1, g))
            continue
        by_gid[g] = j
        if g not in master_gids:
            verdicts.append(_v("unknown-grade-id", "warning",
                               f"cell {j + 1} claims grade id {g!r}, which this lesson does not have; ignored",
                               j + 1, g))
    # order
    order = [g for g in gids if g in master_gids]
    master_order = [c["grade_id"] for c in master["cells"] if c.get("grade_id") in set(order)]
    dedup = list(dict.fromkeys(order))
    if dedup != [g for g in dict.fromkeys(master_order)]:
        verdicts.append(_v("cells-reordered", "warning",
                           "graded cells are not in the lesson's order; the grader runs them in "
                           "the lesson's order"))
    # added cells
    master_ids = {c["id"] for c in master["cells"]}
    added = [j for j, c in enumerate(cells)
             if not _nbg(c).get("grade_id") and c.get("id") not in master_ids]
    if added:
        verdicts.append(_v("added-cells-ignored", "info",
                           f"{len(added)} cell(s) you added are not run by the grader "
                           f"(cells {', '.join(str(j + 1) for j in added[:10])}"
                           f"{', ...' if len(added) > 10 else ''}); put all answer code in the answer cells"))
    # modules imported by cells the grader restores (for the static scan)
    aliases: dict[str, str] = {}
    for c in master["cells"]:
        if c["role"] in ("context", "locked", "key") and c["cell_type"] == "code":
            aliases.update(_guard.module_aliases(c["source"]))

    plan_cells, answers = [], {}
    for mi, mc in enumerate(master["cells"]):
        role, gid = mc["role"], mc.get("grade_id")
        j = by_gid.get(gid) if gid else None
        sc = cells[j] if j is not None else None
        entry = {"k": len(plan_cells), "role": role, "grade_id": gid, "exercise": mc.get("exercise"),
                 "kind": mc.get("kind"), "cell_type": mc["cell_type"], "master_index": mi,
                 "submission_index": j, "origin": "master", "source": mc["source"]}
        if role == "markdown":
            continue
        if gid and role not in ("answer", "identity"):
            if sc is None and role not in ("hidden-tests",):
                verdicts.append(_v("locked-cell-missing", "warning",
                                   f"the {role} cell {gid} was deleted or lost its metadata; restored",
                                   None, gid))
            elif sc is not None:
                if sc.get("cell_type") != mc["cell_type"]:
                    verdicts.append(_v("cell-retyped", "warning",
                                       f"{gid} was changed to a {sc.get('cell_type')} cell; restored",
                                       j + 1, gid))
                elif mc.get("checksum") and _checksum_of(sc, mc) != mc["checksum"]:
                    verdicts.append(_v("locked-cell-edited", "warning",
                                       f"the {role} cell {gid} was edited; the original is used",
                                       j + 1, gid))
                _meta_check(sc, mc, verdicts, j)
        if role in ("tests", "hidden-tests"):
            continue  # the student's own checks: graded cases are judged outside this run
        if role == "identity":
            if sc is not None:
                claimed = _submitted_id(_src(sc))
                if claimed and normalise_student_id(claimed) != normalise_student_id(student_id):
                    verdicts.append(_v("identity-mismatch", "warning",
                                       f"the notebook was set up for student {claimed!r}; graded as "
                                       f"{student_id!r} (randomised parameters follow the grader's id)",
                                       j + 1, gid))
            entry.update(origin="generated", source=f"set_student({student_id!r})")
            plan_cells.append(entry)
            continue
        if role != "answer":
            if mc.get("demo"):
                entry["demo"] = True
            plan_cells.append(entry)
            continue
        # ---- answer cells
        ex = mc.get("exercise") or gid
        ans = {"grade_id": gid, "kind": mc.get("kind"), "points": mc["points"], "k": entry["k"],
               "available": False, "reason": None, "release_source": mc["source"]}
        if sc is None:
            ans["reason"] = "missing"
            verdicts.append(_v("answer-cell-missing", "warning",
                               f"the answer cell {gid} is missing (deleted, or its metadata was removed); "
                               "it scores 0", None, gid))
            entry.update(origin="missing", source="")
        elif sc.get("cell_type") != mc["cell_type"]:
            ans["reason"] = "retyped"
            verdicts.append(_v("answer-cell-retyped", "warning",
                               f"the answer cell {gid} was changed from {mc['cell_type']} to "
                               f"{sc.get('cell_type')}; it scores 0", j + 1, gid))
            entry.update(origin="missing", source="")
        else:
            _meta_check(sc, mc, verdicts, j)
            ans["available"] = True
            entry.update(origin="submission", source=_src(sc))
            if mc["cell_type"] == "code" and scan:
                for f in _guard.scan_source(entry["source"], aliases):
                    verdicts.append(_v(f.code, f.severity,
                                       f"{f.message}" + (f" (line {f.line})" if f.line else ""),
                                       j + 1, gid))
        if mc["cell_type"] != "code":
            entry["role"] = "text-answer"
        plan_cells.append(entry)
        if ex:
            answers[ex] = ans
    # the graded functions' cases, called after every cell has run (inputs only: the
    # expected results stay with the judge)
    keys = (master.get("secrets") or {}).get("keys", {})
    for eid, spec in keys.items():
        a = answers.get(eid)
        if spec.get("kind") != "code" or not a or not a.get("available") or not float(spec.get("points", 0) or 0):
            continue
        ex = Exercise.from_spec(spec)
        cases, _ = ex.cases_for("hidden")
        wired = []
        for case in cases:
            args, kwargs = ex.case_inputs(case)
            wired.append({"args": to_wire(args), "kwargs": to_wire(kwargs)})
        plan_cells.append({"k": len(plan_cells), "role": "calls", "grade_id": a["grade_id"], "exercise": eid,
                           "kind": "code", "cell_type": "code", "origin": "master", "source": "",
                           "function": ex.function, "driver": spec.get("driver"),
                           "check_args": list(ex.check_args), "forbid_mutation": ex.forbid_mutation,
                           "cases": wired})
    _leave_out_demos(plan_cells, master, verdicts)
    base.update(ok=True, cells=plan_cells, verdicts=[v.to_dict() for v in verdicts])
    return _with_answers(base, master, answers)


def plan_demo_decisions(plan_cells: list[dict], master: dict) -> dict[int, str | None]:
    """:func:`rlf.judge.replay.demo_decisions` for a plan: cells named as the student's
    notebook numbers them (their place in the release), and the answers' variables and functions
    read after the last cell."""
    final = {x for e in master.get("exercises", {}).values() for x in (e.get("variable"), e.get("function")) if x}
    return demo_decisions(plan_cells, final, lambda k: _release_label(plan_cells, master, k))


def _release_label(plan_cells: list[dict], master: dict, k: int) -> str:
    mi = plan_cells[k].get("master_index")
    ri = master["cells"][mi].get("release_index") if mi is not None else None
    return f"cell {ri + 1}" if isinstance(ri, int) else f"grader cell {k}"


def _leave_out_demos(plan_cells: list[dict], master: dict, verdicts: list) -> None:
    """Give the demo cells that this submission does not need the role ``demo``: the session
    records them without running them (:mod:`rlf.judge.replay` decides, here, on the
    judge's side)."""
    if not any(c.get("demo") for c in plan_cells):
        return
    try:
        decisions = plan_demo_decisions(plan_cells, master)
    except (RecursionError, MemoryError, ValueError, TypeError):  # a pathological answer cell: replay everything
        return
    left_out = [k for k, why in decisions.items() if why is None]
    for k in left_out:
        plan_cells[k]["role"] = "demo"
    if left_out:
        cells = ", ".join(_release_label(plan_cells, master, k) for k in left_out)
        verdicts.append(_v("demo-cells-not-replayed", "info",
                           f"{len(left_out)} demonstration cell(s) of the lesson were not rerun for grading "
                           f"({cells}): no graded answer uses what they compute"))


def _checksum_of(sc: dict, mc: dict) -> str:
    """Checksum of a submitted cell *with the master's metadata*, so that only source
    edits count here (metadata edits are reported separately)."""
    probe = {"cell_type": mc["cell_type"], "source": _src(sc), "metadata": {"nbgrader": {
        "grade_id": mc["grade_id"], "points": mc["points"], "solution": mc["solution"],
        "grade": mc["grade"], "locked": mc["locked"] or mc["role"] in ("tests", "key", "locked")}}}
    return _checksum(probe)


def _same_points(claimed, points) -> bool:
    """Whether a submitted cell's ``points`` metadata says what the master says (any value: a
    string, 10**400, a list is simply an edit)."""
    try:
        return type(claimed) is not bool and float(claimed or 0) == float(points)
    except (TypeError, ValueError, OverflowError):
        return False


def _meta_check(sc, mc, verdicts, j):
    nbg = _nbg(sc)
    diffs = []
    for k in ("solution", "grade"):
        if bool(nbg.get(k, False)) != bool(mc[k]):
            diffs.append(k)
    if mc["grade"] and not _same_points(nbg.get("points", 0), mc["points"]):
        diffs.append("points")
    if bool(nbg.get("locked", False)) != bool(mc["locked"]):
        diffs.append("locked")
    if diffs:
        verdicts.append(_v("metadata-edited", "warning",
                           f"grading metadata of {mc['grade_id']} was changed ({', '.join(diffs)}); "
                           "the lesson's metadata is used", j + 1, mc["grade_id"]))


def _with_answers(plan, master, answers=None):
    answers = dict(answers or {})
    for eid, info in master.get("exercises", {}).items():
        answers.setdefault(eid, {"grade_id": info.get("grade_id", eid), "kind": info["kind"],
                                 "points": info.get("points", 0), "k": None, "available": False,
                                 "reason": "missing" if plan["ok"] else "rejected"})
    for eid, info in answers.items():
        meta = master.get("exercises", {}).get(eid, {})
        info["variable"] = meta.get("variable")
        info["function"] = meta.get("function")
    plan["answers"] = answers
    return plan


# ================================================================================= session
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


# ================================================================================ helpers
def grade_submission(master: dict, submission, student_id: str, *, skip=()):
    """Plan, run and judge in this process; see :func:`rlf.judge.judge.grade_submission`."""
    from rlf.judge.judge import grade_submission as _grade

    return _grade(master, submission, student_id, skip=skip)


def runner_snippets(k: int | None = None) -> dict[str, str]:
    """The Python snippets the browser runner executes (placeholders in CAPS are Python
    literals the runner substitutes).  None of them carries a key, a test or a nonce."""
    return {
        "start": ("from rlf.grading import autograde as _rlf_A\n"
                  "__rlf_session__ = _rlf_A.Session.from_json(PLAN_JSON, skip=SKIP_LIST)\n"
                  "del _rlf_A\n"
                  "__rlf_session__.start_json()"),
        "cell": f"__rlf_session__.run_cell_json({'K' if k is None else int(k)})",
        "results": "__rlf_session__.results_json()",
        "snapshot": _guard.SNAPSHOT_SOURCE + "\nimport json as _j\n_j.dumps(_rlf_snapshot())",
    }
