"""The grader core: plan a submission against the master file, run it, grade it.

Pure Python, no browser: the headless runner (Playwright + Pyodide) drives exactly
these functions, and the tests drive them in CPython.

Flow
----
1. ``plan = plan_submission(master_public, submission, student_id)``
   Structural checks, no execution.  The plan rebuilds the lesson from the *master*:
   context, locked, key and test cells come from the release; only answer cells come
   from the submission (matched by ``grade_id``); the identity cell is replaced by
   ``set_student(<authoritative id>)``; cells the student added are dropped; tests
   and hidden tests become *checkpoints*.  Each problem found (malformed JSON, another
   lesson, deleted / reordered / retyped / added cells, edited metadata or locked
   cells, suspicious code) becomes a :class:`Verdict`.  The plan holds no secrets.
2. ``session = Session(plan)`` takes an integrity snapshot (builtins, NumPy, rlf) and
   the pristine builtins *before* any student code runs.
3. ``session.run_cell(k)`` for every ``k``: executes the cell in the student namespace,
   catching everything (``SystemExit``, ``KeyboardInterrupt``, ``MemoryError``),
   capturing stdout/stderr, freezing mcq/numeric/array answers to plain data right
   after their cell, deep-copying the namespace at checkpoints, and re-checking
   integrity.  Student output is logged, never parsed: printing "all tests passed"
   does nothing.
4. ``session.collect()`` freezes remaining answers.
5. ``session.finish(master["secrets"], nonce)`` -- only now do answer keys, hidden
   cases and test sources enter the process.  Tests run in a fresh namespace built
   from the checkpoint copy: student globals minus dunders, minus names that shadow
   builtins or the checker, plus the real ``np`` and pristine builtins.  Any tamper
   verdict forces every score to 0 (``raw_points`` keeps the unpenalised total for
   review).  Returns a :class:`GradeReport` (``rlf.grade/1``) carrying the nonce.

Browser runner interface
------------------------
The runner loads ``<lesson>.master.json`` (from the grader directory, never the site)
and the submitted ``.ipynb`` text, starts a fresh Pyodide per submission with the rlf
wheel, and runs (see :func:`runner_snippets`)::

    from rlf.grading import autograde as _A
    __rlf_session__ = _A.Session.from_json(_A.plan_json(MASTER_PUBLIC_JSON, SUBMISSION_TEXT, STUDENT))
    __rlf_session__.start_json()          # -> {"n_cells", "snapshot", "ok", "verdicts"}
    __rlf_session__.run_cell_json(k)      # for k in range(n_cells), each with a time limit
    __rlf_session__.collect()
    __rlf_session__.finish_json(SECRETS_JSON, NONCE)   # -> the rlf.grade/1 report (JSON)

``MASTER_PUBLIC_JSON`` is the master without ``secrets``; ``SECRETS_JSON`` is
``master["secrets"]``, sent only in the last call.  ``NONCE`` is fresh random text the
runner generates after all student cells ran; it must come back in the report.  The
runner should also run :data:`rlf.grading.guard.SNAPSHOT_SOURCE` itself in a fresh
globals dict before the first and after the last cell, and treat changed entries as
tampering.  If a cell exceeds its time limit, raises ``MemoryError`` or kills the
interpreter, the runner restarts Pyodide and replays with
``Session.from_json(plan, skip={k: reason, ...})`` (a plain list of ``k`` means "time
limit"); skipped cells are reported as ``timeout`` with a ``cell-timeout``,
``cell-memory`` or ``cell-crash`` verdict.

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
import copy
import io
import json
import math
import time
import types

import numpy as np

from . import guard as _guard
from .assign import checksum as _checksum
from .exercises import MISSING, Exercise, _plain, _to_float_array
from .ids import is_grade_id, lesson_of, normalise_student_id
from .results import CheckResult, GradeReport, Verdict

PLAN_SCHEMA = "rlf.plan/1"
MASTER_SCHEMA = "rlf.master/1"

__all__ = ["plan_submission", "plan_json", "Session", "grade_submission", "runner_snippets",
           "public_master", "PLAN_SCHEMA"]

def public_master(master: dict) -> dict:
    """The master without its secrets (what the plan step needs)."""
    return {k: v for k, v in master.items() if k != "secrets"}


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
def plan_submission(master: dict, submission, student_id: str) -> dict:
    """Structural comparison of a submission with the master; see module docstring."""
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
            entry.update(role="checkpoint", test_role=role, source="", points=mc["points"])
            plan_cells.append(entry)
            continue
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
            if mc["cell_type"] == "code":
                for f in _guard.scan_source(entry["source"], aliases):
                    verdicts.append(_v(f.code, f.severity,
                                       f"{f.message}" + (f" (line {f.line})" if f.line else ""),
                                       j + 1, gid))
        if mc["cell_type"] != "code":
            entry["role"] = "text-answer"
        plan_cells.append(entry)
        if ex:
            answers[ex] = ans
    base.update(ok=True, cells=plan_cells, verdicts=[v.to_dict() for v in verdicts])
    return _with_answers(base, master, answers)


def _checksum_of(sc: dict, mc: dict) -> str:
    """Checksum of a submitted cell *with the master's metadata*, so that only source
    edits count here (metadata edits are reported separately)."""
    probe = {"cell_type": mc["cell_type"], "source": _src(sc), "metadata": {"nbgrader": {
        "grade_id": mc["grade_id"], "points": mc["points"], "solution": mc["solution"],
        "grade": mc["grade"], "locked": mc["locked"] or mc["role"] in ("tests", "key", "locked")}}}
    return _checksum(probe)


def _meta_check(sc, mc, verdicts, j):
    nbg = _nbg(sc)
    diffs = []
    for k in ("solution", "grade"):
        if bool(nbg.get(k, False)) != bool(mc[k]):
            diffs.append(k)
    if mc["grade"] and float(nbg.get("points", 0) or 0) != float(mc["points"]):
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
    plan["checkpoints"] = [{"grade_id": c["grade_id"], "exercise": c.get("exercise"),
                            "points": c["points"], "test_role": c["role"]}
                           for c in master["cells"] if c["role"] in ("tests", "hidden-tests")]
    return plan


def plan_json(master_public_json: str, submission_text: str, student_id: str) -> str:
    master = json.loads(master_public_json)
    return json.dumps(plan_submission(public_master(master), submission_text, student_id))


# ================================================================================= session
def _fallback_display(*objs, **kw):
    for o in objs:
        print(repr(o))


_SKIP_VERDICT = {"time limit": ("cell-timeout", "exceeded its time limit"),
                 "out of memory": ("cell-memory", "ran out of memory"),
                 "the kernel died": ("cell-crash", "crashed the kernel")}


class Session:
    """Executes a plan in one namespace; see the module docstring for the protocol."""

    def __init__(self, plan: dict, *, skip=()):
        if plan.get("schema") != PLAN_SCHEMA:
            raise ValueError(f"not an {PLAN_SCHEMA} plan")
        self.plan = plan
        self.student = plan["student"]
        # k -> why it was skipped: "time limit", "out of memory" or another runner reason
        reasons = skip if isinstance(skip, dict) else {k: "time limit" for k in skip}
        self.skip = {int(k): str(why) for k, why in reasons.items()}
        self.verdicts = [Verdict.from_dict(v) for v in plan["verdicts"]]
        self.log: list[dict] = []
        self._builtins = dict(vars(builtins))  # pristine copy, before student code
        self._snap0 = _guard.snapshot()
        self._tampered_keys: set[str] = set()
        self._frozen: dict[str, object] = {}
        self._functions: dict[str, object] = {}
        self._cell_status: dict[int, dict] = {}
        self._checkpoints: dict[str, dict] = {}
        self.ns: dict = {"__name__": "__main__", "__builtins__": builtins}
        try:
            import IPython  # noqa: F401
        except ImportError:
            self.ns["display"] = _fallback_display
        # answers by cell
        self._answers_at: dict[int, list[str]] = {}
        for eid, a in plan["answers"].items():
            if a.get("k") is not None:
                self._answers_at.setdefault(a["k"], []).append(eid)
        self._finished = False

    @classmethod
    def from_json(cls, plan_json: str, skip=()) -> "Session":
        return cls(json.loads(plan_json), skip=skip)

    @property
    def n_cells(self) -> int:
        return len(self.plan["cells"])

    def start_json(self) -> str:
        return json.dumps({"n_cells": self.n_cells, "ok": self.plan["ok"],
                           "snapshot": self._snap0, "verdicts": self.plan["verdicts"]})

    # --------------------------------------------------------------------- execution
    def run_cell(self, k: int) -> dict:
        cell = self.plan["cells"][k]
        rec = {"k": k, "role": cell["role"], "grade_id": cell.get("grade_id"), "status": "ok"}
        role = cell["role"]
        if k in self.skip:
            rec["status"] = "timeout"
            why = self.skip[k]
            code, what = _SKIP_VERDICT.get(why, ("cell-crash", why))
            self.verdicts.append(_v(code, "error",
                                    f"this cell {what}; it was skipped and the notebook replayed without it",
                                    cell.get("submission_index") and cell["submission_index"] + 1,
                                    cell.get("grade_id")))
        elif role == "checkpoint":
            self._checkpoints[cell["grade_id"]] = self._copy_namespace()
            rec["status"] = "checkpoint"
        elif role in ("text-answer",):
            rec["status"] = "recorded"
        elif cell.get("origin") == "missing":
            rec["status"] = "missing"
        else:
            rec.update(self._exec(cell["source"], f"<cell {k}: {cell.get('grade_id') or role}>", self.ns))
        self._cell_status[k] = rec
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
        kind = a["kind"]
        if kind == "code":
            fn = self.ns.get(a.get("function") or "", MISSING)
            self._functions[eid] = fn
            self._frozen[eid] = "function"
            return
        if kind == "rubric":
            return
        var = a.get("variable")
        val = self.ns.get(var, MISSING) if var else MISSING
        if val is MISSING or val is Ellipsis or val is None:
            self._frozen[eid] = MISSING
            return
        try:
            if kind == "mcq":
                if type(val) is str or isinstance(val, str):
                    frozen = str.__str__(val)
                elif isinstance(val, (list, tuple, set, frozenset)):
                    frozen = [str.__str__(x) if isinstance(x, str) else _plain(x) for x in list(val)]
                else:
                    frozen = _plain(val)
            else:
                frozen = _to_float_array(val)
        except BaseException as e:  # noqa: BLE001
            frozen = ("__unreadable__", f"{type(e).__name__}: {str(e)[:120]}")
        self._frozen[eid] = frozen

    def collect(self) -> None:
        """Freeze answers not frozen right after their cell (defined later, or re-run)."""
        for eid, a in self.plan["answers"].items():
            if a.get("available") and self._frozen.get(eid, MISSING) is MISSING:
                self._freeze(eid)

    def _copy_namespace(self) -> dict:
        snap = {}
        for k, v in list(self.ns.items()):
            if k.startswith("__"):
                continue
            if isinstance(v, (types.ModuleType, types.FunctionType, type, types.BuiltinFunctionType)):
                snap[k] = v
                continue
            try:
                snap[k] = copy.deepcopy(v)
            except BaseException:  # noqa: BLE001 - un-copyable objects are passed by reference
                snap[k] = v
        return snap

    def _test_namespace(self, snap: dict) -> dict:
        pristine = self._builtins
        ns = {"__builtins__": dict(pristine), "__name__": "__rlf_tests__"}
        for k, v in snap.items():
            if k in pristine or k in _guard.PROTECTED_NAMES:
                continue
            if isinstance(v, types.ModuleType) and _safe_module(v) is None:
                continue
            ns[k] = v
        ns["np"] = np
        ns["numpy"] = np
        ns["math"] = math
        from . import formative

        for name in ("check", "check_answer", "params", "set_student", "show_choices", "label_for"):
            ns[name] = getattr(formative, name)
        return ns

    # --------------------------------------------------------------------- grading
    def finish(self, secrets, nonce: str | None = None) -> GradeReport:
        if self._finished:
            raise RuntimeError("finish() was already called")
        self._finished = True
        if isinstance(secrets, str):
            secrets = json.loads(secrets)
        self.collect()
        plan = self.plan
        results: list[CheckResult] = []
        status = "graded"
        if not plan["ok"]:
            status = "rejected"
            for eid, a in plan["answers"].items():
                if a["points"] or a["kind"] != "code":
                    results.append(CheckResult(eid, a["kind"], 0, a["points"], "missing",
                                               ["Not graded: see the verdicts."], grade_id=a["grade_id"]))
            for c in plan.get("checkpoints", []):
                results.append(CheckResult(c["exercise"] or c["grade_id"], "tests", 0, c["points"], "missing",
                                           ["Not graded: see the verdicts."], grade_id=c["grade_id"]))
        else:
            keys = secrets.get("keys", {})
            tests = secrets.get("tests", {})
            for eid, a in plan["answers"].items():
                spec = keys.get(eid)
                if spec is None:
                    continue
                r = self._grade_exercise(eid, a, spec)
                if r is not None:
                    results.append(r)
            for c in plan["cells"]:
                if c["role"] == "checkpoint":
                    results.append(self._run_tests(c, tests.get(c["grade_id"], "")))
            self._integrity({"grade_id": None, "submission_index": None})
        report = GradeReport(lesson=plan["lesson"] or "", student=self.student, results=results,
                             verdicts=list(self.verdicts), release=plan.get("release"),
                             status=status, cells=[_slim(r) for r in self.log], nonce=nonce)
        if any(v.severity == "tamper" for v in self.verdicts):
            report.raw_points = report.points
            report.status = "tampered"
            for r in report.results:
                r.details["status_before"] = r.status
                r.points = 0.0
                r.status = "tampered"
                r.feedback = ["Not scored: the submission was flagged for review (see verdicts)."]
        return report

    def finish_json(self, secrets_json: str, nonce: str | None = None) -> str:
        return self.finish(secrets_json, nonce).to_json()

    def _answer_error(self, a) -> str | None:
        rec = self._cell_status.get(a.get("k"))
        if rec and rec.get("status") == "error":
            msg = rec.get("message", "")
            return f"Your answer cell raised {rec.get('error')}" + (f": {msg}" if msg else "") + "."
        if rec and rec.get("status") == "timeout":
            return "Your answer cell did not finish in time, or ran out of memory."
        return None

    def _grade_exercise(self, eid, a, spec) -> CheckResult | None:
        ex = Exercise.from_spec(spec)
        if ex.kind == "code" and not a["points"]:
            return None  # graded by its test cells
        if not a.get("available"):
            why = {"missing": "Your answer cell was not found (deleted, or its metadata was removed).",
                   "retyped": "Your answer cell was changed to another cell type.",
                   }.get(a.get("reason"), "No answer.")
            return CheckResult(eid, ex.kind, 0, ex.points, "missing", [why], grade_id=a["grade_id"])
        if ex.kind == "rubric":
            k = a["k"]
            text = self.plan["cells"][k]["source"] if k is not None else ""
            if text.strip() == (a.get("release_source") or "").strip():
                text = ""  # untouched template
            return ex.grade(text, self.student)
        if ex.kind == "code":
            fn = self._functions.get(eid, MISSING)
            res = ex.grade(fn if fn is not MISSING else MISSING, self.student, which="hidden")
        else:
            val = self._frozen.get(eid, MISSING)
            if isinstance(val, tuple) and len(val) == 2 and val[0] == "__unreadable__":
                res = CheckResult(eid, ex.kind, 0, ex.points, "incorrect",
                                  [f"Could not read your answer ({val[1]})."], grade_id=a["grade_id"])
            else:
                res = ex.grade(val, self.student)
        err = self._answer_error(a)
        if err and res.points == 0 and res.status in ("unanswered", "incorrect", "error"):
            res.feedback = [err[:300]] + res.feedback
            res.status = "error"
        return res

    def _run_tests(self, c, source: str) -> CheckResult:
        gid = c["grade_id"]
        ex = c.get("exercise") or gid
        snap = self._checkpoints.get(gid)
        if snap is None:
            return CheckResult(ex, "tests", 0, c["points"], "error",
                               ["The tests could not run (an earlier cell stopped the run)."], grade_id=gid)
        ns = self._test_namespace(snap)
        rec = self._exec(source, f"<tests {gid}>", ns)
        hidden = c["test_role"] == "hidden-tests"
        what = "hidden tests" if hidden else "tests"
        if rec["status"] == "ok":
            return CheckResult(ex, "tests", c["points"], c["points"], "correct", [], grade_id=gid)
        err, msg = rec.get("error"), rec.get("message", "")
        if err == "AssertionError":
            fb = [f"A check in the {what} ({gid}) failed" + (f": {msg}" if msg else ".")]
            st = "incorrect"
        elif err == "NotImplementedError":
            fb = [f"The {what} ({gid}) call code you have not written yet."]
            st = "unanswered"
        else:
            fb = [f"The {what} ({gid}) stopped with {err}" + (f": {msg}" if msg else ".")]
            st = "error"
        return CheckResult(ex, "tests", 0, c["points"], st, fb, grade_id=gid)


def _safe_module(m):
    import sys

    name = getattr(m, "__name__", None)
    return m if isinstance(name, str) and sys.modules.get(name) is m else None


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
def grade_submission(master: dict, submission, student_id: str, *, skip=(), nonce=None) -> GradeReport:
    """Plan + run + finish in this process (CPython tests, local re-grading).

    Anything the submission patched (builtins, NumPy, rlf) is put back afterwards, so
    several submissions can be graded one after another in one process."""
    restorer = _guard.Restorer()
    try:
        plan = plan_submission(public_master(master), submission, student_id)
        s = Session(plan, skip=skip)
        if plan["ok"]:
            s.run_all()
        return s.finish(master["secrets"], nonce)
    finally:
        restorer.restore()


def runner_snippets(k: int | None = None) -> dict[str, str]:
    """The Python snippets the browser runner executes (placeholders in CAPS are JSON
    string literals the runner substitutes)."""
    return {
        "start": ("from rlf.grading import autograde as _rlf_A\n"
                  "__rlf_session__ = _rlf_A.Session.from_json(_rlf_A.plan_json(MASTER_PUBLIC_JSON, "
                  "SUBMISSION_TEXT, STUDENT_ID), skip=SKIP_LIST)\n"
                  "del _rlf_A\n"
                  "__rlf_session__.start_json()"),
        "cell": f"__rlf_session__.run_cell_json({'K' if k is None else int(k)})",
        "collect": "__rlf_session__.collect()",
        "finish": "__rlf_session__.finish_json(SECRETS_JSON, NONCE)",
        "snapshot": _guard.SNAPSHOT_SOURCE + "\nimport json as _j\n_j.dumps(_rlf_snapshot())",
    }


def main(argv=None) -> int:
    """``python -m rlf.grading.autograde --master M.json --student ID NB.ipynb [--out R.json]``"""
    import argparse
    from pathlib import Path

    ap = argparse.ArgumentParser(prog="python -m rlf.grading.autograde")
    ap.add_argument("submission")
    ap.add_argument("--master", required=True)
    ap.add_argument("--student", required=True)
    ap.add_argument("--out")
    args = ap.parse_args(argv)
    master = json.loads(Path(args.master).read_text(encoding="utf-8"))
    rep = grade_submission(master, Path(args.submission).read_bytes(), args.student)
    text = rep.to_json()
    if args.out:
        Path(args.out).write_text(text + "\n", encoding="utf-8")
    print(rep.text())
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
