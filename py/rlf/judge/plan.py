"""Plan a submission against the master file (the trusted side; it runs no student code).

``plan = plan_submission(master, submission, student_id)`` makes structural checks, no
execution.  The plan rebuilds the lesson from the *master*: context, locked and key cells
come from the release; only answer cells come from the submission (matched by
``grade_id``); the identity cell is replaced by ``set_student(<authoritative id>)``; cells
the student added are dropped; the student's own test cells are not run; demonstration
cells no graded answer needs are left out (:mod:`rlf.judge.replay`).  After the last cell
come ``calls`` entries: for each graded function, the inputs of its hidden cases (inputs are
not secrets; expected results are, and stay with the judge).  Each problem found (malformed
JSON, another lesson, deleted / reordered / retyped / added cells, edited metadata or locked
cells, suspicious code) becomes a :class:`~rlf.grading.results.Verdict`.  The plan holds no
answer key.

The plan (``rlf.plan/1``) is what crosses into the student's kernel, where
:class:`rlf.grading.runner.Session` runs it and returns plain data; :mod:`rlf.judge.judge`
validates that data and compares it with the master's keys.
"""

from __future__ import annotations

import ast
import json

from rlf.grading import guard as _guard
from rlf.grading.exercises import Exercise
from rlf.grading.ids import is_grade_id, lesson_of, normalise_student_id
from rlf.grading.results import Verdict
from rlf.grading.runner import PLAN_SCHEMA
from rlf.grading.wire import to_wire

from .assign import MASTER_SCHEMA
from .assign import checksum as _checksum
from .metadata import CELL_ROLES, LOCKED_ROLES, RESTORED_ROLES
from .replay import demo_decisions

__all__ = ["plan_submission", "plan_demo_decisions", "PLAN_SCHEMA"]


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
        if c["role"] in RESTORED_ROLES and c["cell_type"] == "code":
            aliases.update(_guard.module_aliases(c["source"]))

    plan_cells, answers = [], {}
    for mi, mc in enumerate(master["cells"]):
        role, gid = mc["role"], mc.get("grade_id")
        j = by_gid.get(gid) if gid else None
        sc = cells[j] if j is not None else None
        entry = {"k": len(plan_cells), "role": role, "grade_id": gid, "exercise": mc.get("exercise"),
                 "kind": mc.get("kind"), "cell_type": mc["cell_type"], "master_index": mi,
                 "submission_index": j, "origin": "master", "source": mc["source"]}
        if role == "markdown":  # nothing to run (a text answer is role "answer")
            continue
        if gid and role not in ("answer", "identity"):
            if sc is None:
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
        if CELL_ROLES[role].grader == "skip":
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
        "grade": mc["grade"], "locked": mc["locked"] or mc["role"] in LOCKED_ROLES}}}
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
