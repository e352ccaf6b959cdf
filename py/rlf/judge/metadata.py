"""Cell metadata schema (nbgrader schema_version 3 + ``metadata.rlf``) and its validator.

Every graded cell carries two namespaced blocks::

    metadata.nbgrader = {"grade_id": "s3-b1", "points": 2, "solution": true,
                         "grade": true, "locked": false, "schema_version": 3,
                         "cell_type": "code"}
    metadata.rlf      = {"kind": "numeric", "schema_version": 1, ...kind-specific keys}

and the notebook carries ``metadata.rlf = {"lesson": "s3", ...}``.

nbgrader semantics are kept: ``solution`` = the student edits this cell, ``grade`` = the
cell earns ``points``, ``locked`` = read-only.  rlf ``kind`` says how the cell is used, and
its *role* (:func:`cell_role`) how the build and the grader treat it.  One table,
:data:`CELL_KINDS` (a row per kind) with :data:`CELL_ROLES` (a row per role), is the source of
the validator's rules, the student build's locking and what the grader runs; this is it:

>>> print(cell_table())
kind          solution grade cell  role      locked  the grader
mcq           true     true  code  answer    no      judges the submission's cell
numeric       true     true  code  answer    no      judges the submission's cell
array         true     true  code  answer    no      judges the submission's cell
code          true     any   code  answer    no      judges the submission's cell
rubric        true     true  any   answer    no      judges the submission's cell
identity      true     false code  identity  no      runs set_student(<the submission's id>)
tests         false    false code  tests     yes     does not run it (the student's own checks)
key           false    false code  key       yes     runs the release's cell
(none)        false    false code  locked    yes     runs the release's cell
(none)        false    false code  context   no      runs the release's cell (a demo: if needed)
(none)        false    false text  markdown  no      does not run it
hidden-tests  refused: the build stops (graded functions have hidden_cases; AUTHORING.md)

``mcq``/``numeric``/``array`` assign ``variable`` (default ``ans_a1``); ``code`` defines
``function``, and with ``grade: true`` its points come from ``hidden_cases``; ``rubric`` is a
free answer marked by a human; ``key`` is the generated formative answer key.  A cell
without ``rlf.kind`` is a plain nbgrader cell: an answer with ``solution: true``, a tests
cell with ``grade: true`` (and no points: see below), else locked or context as
``locked`` says (markdown when it is not code).  ``hidden-tests`` cells and nbgrader's
``### BEGIN HIDDEN TESTS`` blocks are refused, naming the file and line: their test code
would run in the student's interpreter, where the student's code can read it, and no
points could rest on it.

Ids: ``grade_id`` matches ``^s\\d{1,2}(-[a-z0-9]+)+$`` and starts with the notebook's
lesson id; answer cells of kinds mcq/numeric/array/code/rubric use an *exercise id*
(``^s\\d{1,2}-[a-z]\\d{1,2}[a-z]?$``, e.g. ``s12-b4``) as grade_id, test cells name the
exercise they test in ``rlf.exercise`` (default: derived from the grade_id, e.g.
``s3-c1-tests`` -> ``s3-c1``).  Errors name the notebook, the cell index and the grade_id.

>>> nb = {"nbformat": 4, "nbformat_minor": 5, "metadata": {"rlf": {"lesson": "s3"}},
...       "cells": [{"cell_type": "code", "source": "x = 1", "metadata": {
...           "nbgrader": {"grade_id": "s3-b1", "solution": True, "grade": True, "points": -1,
...                        "locked": False, "schema_version": 3, "cell_type": "code"},
...           "rlf": {"kind": "numeric", "answer": 1.0}}, "outputs": [], "execution_count": None}]}
>>> for p in validate_notebook(nb, name="demo.ipynb"): print(p)
demo.ipynb: cell 1 (s3-b1): nbgrader.points must be a non-negative number, got -1
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from rlf.grading.exercises import COMMON_SPEC_KEYS, EXERCISE_KINDS, SECRET_KEYS, Exercise, resolve
from rlf.grading.ids import EXERCISE_ID_RE, GRADE_ID_RE, exercise_of, is_exercise_id, is_grade_id, is_lesson_id
from .replay import DEMO_TAG

NBGRADER_SCHEMA_VERSION = 3
RLF_CELL_SCHEMA_VERSION = 1
NOTEBOOK_SCHEMA = "rlf.notebook/1"



@dataclass(frozen=True)
class Role:
    """A row of :data:`CELL_ROLES`: how the build and the grader treat a cell of this role."""
    locked: bool   # read-only (editable/deletable: false) in both builds; the grader restores it
    grader: str    # what the grader does with it: "judge" | "identity" | "release" | "skip"


#: role -> how it is treated. "judge": the submission's cell runs and its answer is judged;
#: "identity": set_student(<the submission's id>) runs instead; "release": the release's cell
#: runs, whatever the submission holds; "skip": not run.
CELL_ROLES = {
    "answer": Role(locked=False, grader="judge"),
    "identity": Role(locked=False, grader="identity"),
    "tests": Role(locked=True, grader="skip"),
    "key": Role(locked=True, grader="release"),
    "locked": Role(locked=True, grader="release"),
    "context": Role(locked=False, grader="release"),
    "markdown": Role(locked=False, grader="skip"),
}
LOCKED_ROLES = frozenset(r for r, x in CELL_ROLES.items() if x.locked)
RESTORED_ROLES = frozenset(r for r, x in CELL_ROLES.items() if x.grader == "release")


@dataclass(frozen=True)
class Kind:
    """A row of :data:`CELL_KINDS`: what a cell of this ``rlf.kind`` must be, and its role."""
    solution: bool | None  # the nbgrader.solution it needs (None: either)
    grade: bool | None
    cell_type: str | None  # None: any
    role: str | None       # None: the kind is refused, for the reason in ``refused``
    refused: str = ""


HIDDEN_TESTS_REFUSED = (
    "kind hidden-tests is no longer supported: its test code would run in the student's interpreter, "
    "where the student's code can read it. Give the exercise hidden_cases (rlf.kind: code) "
    "instead; the judge compares them outside that interpreter (AUTHORING.md, 'Functions')")
HIDDEN_BLOCK_REFUSED = (
    "a HIDDEN TESTS block is never graded (tests cells carry no points and run where the "
    "student's code can read them): put these checks in the exercise's hidden_cases, which "
    "the judge runs")

#: rlf.kind -> its rules and role; the one table of cell kinds (see the module docstring)
CELL_KINDS = {
    "mcq": Kind(True, True, "code", "answer"),
    "numeric": Kind(True, True, "code", "answer"),
    "array": Kind(True, True, "code", "answer"),
    "code": Kind(True, None, "code", "answer"),
    "rubric": Kind(True, True, None, "answer"),
    "identity": Kind(True, False, "code", "identity"),
    "tests": Kind(False, False, "code", "tests"),
    "key": Kind(False, False, "code", "key"),
    "hidden-tests": Kind(None, None, None, None, refused=HIDDEN_TESTS_REFUSED),
}
KINDS = tuple(k for k, x in CELL_KINDS.items() if x.role is not None)  # the kinds the build accepts
GRADED_ANSWER_KINDS = tuple(k for k in KINDS if CELL_KINDS[k].role == "answer")
ANSWER_KINDS = GRADED_ANSWER_KINDS + ("identity",)
TEST_KINDS = tuple(k for k in KINDS if CELL_KINDS[k].role == "tests")

NBGRADER_KEYS = {"grade_id", "points", "solution", "grade", "locked", "schema_version",
                 "cell_type", "checksum", "task"}
# The exercise kinds' keys come from their classes (rlf.grading.exercises); the other kinds
# of cell take only the common ones.
RLF_KEYS = {kind: set(cls.SPEC_KEYS) for kind, cls in EXERCISE_KINDS.items()}
RLF_KEYS.update({k: set(COMMON_SPEC_KEYS) for k in KINDS if k not in EXERCISE_KINDS})
# Lesson headers also carry section, minutes and bloom (lessons/README.md).
NOTEBOOK_RLF_KEYS = {"lesson", "title", "schema", "mode", "release", "source", "student",
                     "section", "minutes", "bloom", "id", "content_hash", "student_id"}

__all__ = [
    "Problem", "MetadataError", "validate_notebook", "check_notebook", "cell_info",
    "exercise_specs", "notebook_lesson", "source_text", "KINDS", "ANSWER_KINDS",
    "GRADED_ANSWER_KINDS", "TEST_KINDS", "NBGRADER_SCHEMA_VERSION", "find_secrets",
    "CELL_KINDS", "CELL_ROLES", "LOCKED_ROLES", "RESTORED_ROLES", "cell_role", "cell_table",
]


@dataclass(frozen=True)
class Problem:
    notebook: str
    cell_index: int | None  # 1-based, as shown in JupyterLab's cell counter
    grade_id: str | None
    message: str
    line: int | None = None  # 1-based line inside the cell's source, when known

    def __str__(self) -> str:
        loc = self.notebook
        if self.cell_index is not None:
            loc += f": cell {self.cell_index}"
            if self.grade_id:
                loc += f" ({self.grade_id})"
            if self.line is not None:
                loc += f", line {self.line}"
        return f"{loc}: {self.message}"


class MetadataError(ValueError):
    def __init__(self, problems: list[Problem]):
        self.problems = list(problems)
        super().__init__("invalid grading metadata:\n  " + "\n  ".join(map(str, self.problems)))


def source_text(cell: dict) -> str:
    src = cell.get("source", "")
    return "".join(src) if isinstance(src, list) else str(src)


def notebook_lesson(nb: dict) -> str | None:
    md = nb.get("metadata") if isinstance(nb, dict) else None
    rlf = md.get("rlf") if isinstance(md, dict) else None
    lesson = rlf.get("lesson") if isinstance(rlf, dict) else None
    return lesson if isinstance(lesson, str) else None


def cell_info(cell: dict) -> dict:
    """Normalised view of a cell's grading metadata (missing keys filled with defaults)."""
    md = cell.get("metadata") or {}
    nbg = md.get("nbgrader") or {}
    rlf = md.get("rlf") or {}
    kind = rlf.get("kind") if isinstance(rlf, dict) else None
    grade_id = nbg.get("grade_id") if isinstance(nbg, dict) else None
    exercise = None
    if isinstance(rlf, dict) and rlf.get("exercise"):
        exercise = rlf["exercise"]
    elif isinstance(grade_id, str):
        exercise = grade_id if is_exercise_id(grade_id) else exercise_of(grade_id)
    return {
        "grade_id": grade_id,
        "kind": kind,
        "exercise": exercise,
        "solution": bool(nbg.get("solution", False)) if isinstance(nbg, dict) else False,
        "grade": bool(nbg.get("grade", False)) if isinstance(nbg, dict) else False,
        "locked": bool(nbg.get("locked", False)) if isinstance(nbg, dict) else False,
        "points": nbg.get("points", 0) if isinstance(nbg, dict) else 0,
        "has_nbgrader": bool(nbg),
        "cell_type": cell.get("cell_type"),
    }


def cell_role(cell: dict) -> str:
    """The cell's role (a key of :data:`CELL_ROLES`): from its ``rlf.kind`` when it has one
    (:data:`CELL_KINDS`), else from its nbgrader flags.  Only for valid cells: a refused kind
    stops the build before any role is asked for."""
    info = cell_info(cell)
    rule = CELL_KINDS.get(info["kind"]) if isinstance(info["kind"], str) else None
    if rule is not None:
        if rule.role is None:
            raise ValueError(rule.refused)
        return rule.role
    if info["solution"]:
        return "answer"
    if info["grade"] and info["cell_type"] == "code":
        return "tests"
    if info["cell_type"] != "code":
        return "markdown"
    return "locked" if info["locked"] else "context"


_GRADER_SAYS = {"judge": "judges the submission's cell", "identity": "runs set_student(<the submission's id>)",
                "release": "runs the release's cell", "skip": "does not run it"}


def cell_table() -> str:
    """:data:`CELL_KINDS` and :data:`CELL_ROLES` as the text table of the module docstring."""
    def yn(b):
        return "any" if b is None else str(b).lower()

    def row(kind, sol, grd, ctype, role, note=""):
        r = CELL_ROLES[role]
        says = _GRADER_SAYS[r.grader] + note
        return (f"{kind:<14}{sol:<9}{grd:<6}{ctype:<6}{role:<10}{'yes' if r.locked else 'no':<8}{says}").rstrip()

    lines = [f"{'kind':<14}{'solution':<9}{'grade':<6}{'cell':<6}{'role':<10}{'locked':<8}the grader"]
    for kind, k in CELL_KINDS.items():
        if k.role is not None:
            lines.append(row(kind, yn(k.solution), yn(k.grade), k.cell_type or "any", k.role,
                             " (the student's own checks)" if k.role == "tests" else ""))
    lines.append(row("(none)", "false", "false", "code", "locked"))
    lines.append(row("(none)", "false", "false", "code", "context", " (a demo: if needed)"))
    lines.append(row("(none)", "false", "false", "text", "markdown"))
    for kind, k in CELL_KINDS.items():
        if k.role is None:
            lines.append(f"{kind:<14}refused: the build stops (graded functions have hidden_cases; AUTHORING.md)")
    return "\n".join(lines)


def _num(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def validate_notebook(nb: object, name: str = "<notebook>", *, source: bool = True,
                      resolve_refs: bool = False) -> list[Problem]:
    """Check a notebook dict; return a list of problems (empty if valid).

    ``source=True`` checks an instructor source (answer keys must be present);
    ``source=False`` checks a built student notebook (answer keys must be absent).
    ``resolve_refs`` also imports every generator/solver reference.
    """
    P: list[Problem] = []

    def err(i, gid, msg):
        P.append(Problem(name, None if i is None else i + 1, gid, msg))

    if not isinstance(nb, dict):
        return [Problem(name, None, None, "not a JSON object")]
    if nb.get("nbformat") != 4:
        err(None, None, f"nbformat must be 4, got {nb.get('nbformat')!r}")
    cells = nb.get("cells")
    if not isinstance(cells, list):
        err(None, None, "'cells' must be a list")
        return P
    md = nb.get("metadata", {})
    rlf_nb = md.get("rlf") if isinstance(md, dict) else None
    lesson = None
    if not isinstance(rlf_nb, dict):
        err(None, None, "notebook metadata.rlf is missing (it must name the lesson, e.g. {lesson: s3})")
    else:
        lesson = rlf_nb.get("lesson")
        if not is_lesson_id(lesson):
            err(None, None, f"metadata.rlf.lesson must be a lesson id like 's3', got {lesson!r}")
            lesson = None
        for k in set(rlf_nb) - NOTEBOOK_RLF_KEYS:
            err(None, None, f"unknown key metadata.rlf.{k}")

    seen: dict[str, int] = {}
    for i, cell in enumerate(cells):
        if not isinstance(cell, dict):
            err(i, None, "cell is not an object")
            continue
        ctype = cell.get("cell_type")
        if ctype not in ("code", "markdown", "raw"):
            err(i, None, f"bad cell_type {ctype!r}")
            continue
        src = cell.get("source", "")
        if not (isinstance(src, str) or (isinstance(src, list) and all(isinstance(s, str) for s in src))):
            err(i, None, "source must be a string or a list of strings")
        cmd = cell.get("metadata", {})
        if not isinstance(cmd, dict):
            err(i, None, "cell metadata must be an object")
            continue
        nbg, rlf = cmd.get("nbgrader"), cmd.get("rlf")
        tags = cmd.get("tags")
        if isinstance(tags, list) and DEMO_TAG in tags and (ctype != "code" or nbg is not None or rlf is not None):
            err(i, nbg.get("grade_id") if isinstance(nbg, dict) else None,
                f"only a plain code cell (no nbgrader or rlf metadata) can be tagged {DEMO_TAG!r}: "
                "the grader leaves demo cells out, and graded, locked and answer cells always run")
        if nbg is None and rlf is None:
            continue
        gid = nbg.get("grade_id") if isinstance(nbg, dict) else None
        gid_s = gid if isinstance(gid, str) else None
        if rlf is not None and nbg is None:
            err(i, None, "metadata.rlf without metadata.nbgrader (add grade_id, solution, grade, locked ...)")
            continue
        if not isinstance(nbg, dict):
            err(i, None, "metadata.nbgrader must be an object")
            continue
        # ---- nbgrader block
        for k in set(nbg) - NBGRADER_KEYS:
            err(i, gid_s, f"unknown key nbgrader.{k}")
        if nbg.get("schema_version", NBGRADER_SCHEMA_VERSION) != NBGRADER_SCHEMA_VERSION:
            err(i, gid_s, f"nbgrader.schema_version must be {NBGRADER_SCHEMA_VERSION}, "
                          f"got {nbg.get('schema_version')!r}")
        for k in ("solution", "grade", "locked", "task"):
            if k in nbg and not isinstance(nbg[k], bool):
                err(i, gid_s, f"nbgrader.{k} must be true or false, got {nbg[k]!r}")
        if nbg.get("task"):
            err(i, gid_s, "nbgrader task cells are not supported")
        sol, grd, lck = bool(nbg.get("solution")), bool(nbg.get("grade")), bool(nbg.get("locked"))
        if "cell_type" in nbg and nbg["cell_type"] != ctype:
            err(i, gid_s, f"nbgrader.cell_type is {nbg['cell_type']!r} but the cell is a {ctype} cell")
        if not isinstance(gid, str) or not gid:
            err(i, None, "nbgrader.grade_id is missing")
        elif not is_grade_id(gid):
            err(i, gid, f"grade_id {gid!r} does not match {GRADE_ID_RE.pattern} (e.g. 's3-b4', 's3-b4-tests')")
        else:
            if lesson and gid.split("-", 1)[0] != lesson:
                err(i, gid, f"grade_id {gid!r} does not belong to lesson {lesson!r}")
            if gid in seen:
                err(i, gid, f"duplicate grade_id (also cell {seen[gid] + 1})")
            seen[gid] = i
        if grd:
            if not _num(nbg.get("points")) or nbg["points"] < 0:
                err(i, gid_s, f"nbgrader.points must be a non-negative number, got {nbg.get('points')!r}")
        elif "points" in nbg and nbg["points"] not in (0, 0.0):
            err(i, gid_s, "nbgrader.points given but grade is false")
        if sol and lck:
            err(i, gid_s, "a cell cannot be both solution and locked")
        if sol and not grd and ctype != "code":
            err(i, gid_s, "an autograded answer (solution without grade) must be a code cell")
        if grd and not sol and ctype != "code":
            err(i, gid_s, "a test cell (grade without solution) must be a code cell")
        # ---- rlf block
        if rlf is None:
            if grd and not sol and ctype == "code":
                err(i, gid_s, "an nbgrader test cell (grade without solution) cannot carry points here: it "
                              "would run in the student's interpreter, where the student's code can read and "
                              "change it. Give the points to an exercise's hidden_cases (AUTHORING.md)")
            continue
        if not isinstance(rlf, dict):
            err(i, gid_s, "metadata.rlf must be an object")
            continue
        kind = rlf.get("kind")
        if isinstance(kind, str) and kind in CELL_KINDS and CELL_KINDS[kind].role is None:
            err(i, gid_s, CELL_KINDS[kind].refused)
            continue
        if kind not in KINDS:
            err(i, gid_s, f"rlf.kind must be one of {', '.join(KINDS)}, got {kind!r}")
            continue
        if rlf.get("schema_version", RLF_CELL_SCHEMA_VERSION) != RLF_CELL_SCHEMA_VERSION:
            err(i, gid_s, f"rlf.schema_version must be {RLF_CELL_SCHEMA_VERSION}")
        if kind == "tests" and grd:
            err(i, gid_s, "a tests cell cannot carry points: it runs in the student's interpreter, where "
                          "the student's code can read and change it. Set nbgrader.grade: false and give the "
                          "points to the exercise's hidden_cases (AUTHORING.md, 'Functions')")
            continue
        for k in sorted(set(rlf) - RLF_KEYS[kind]):
            err(i, gid_s, f"unknown key rlf.{k} for kind {kind}")
        rule = CELL_KINDS[kind]
        want = (rule.solution, rule.grade, rule.cell_type)
        if want[0] is not None and sol != want[0]:
            err(i, gid_s, f"kind {kind} needs nbgrader.solution: {str(want[0]).lower()}")
        if want[1] is not None and grd != want[1]:
            err(i, gid_s, f"kind {kind} needs nbgrader.grade: {str(want[1]).lower()}")
        if want[2] and ctype != want[2]:
            err(i, gid_s, f"kind {kind} must be a {want[2]} cell")
        if kind == "key" and not lck:
            err(i, gid_s, "the key cell must be locked")
        if kind in GRADED_ANSWER_KINDS and isinstance(gid, str) and not is_exercise_id(gid):
            err(i, gid, f"the grade_id of a {kind} answer cell must be an exercise id "
                        f"({EXERCISE_ID_RE.pattern}, e.g. 's3-b4')")
        ex_id = rlf.get("exercise")
        if ex_id is not None and not is_exercise_id(ex_id):
            err(i, gid_s, f"rlf.exercise {ex_id!r} is not an exercise id like 's3-b4'")
        if kind in TEST_KINDS and isinstance(gid, str) and ex_id is None and exercise_of(gid) is None:
            err(i, gid, "a test cell needs rlf.exercise or a grade_id like 's3-c1-tests'")
        if kind in GRADED_ANSWER_KINDS and isinstance(gid, str) and is_exercise_id(gid):
            for k in SECRET_KEYS:
                if not source and k in rlf:
                    err(i, gid, f"answer key rlf.{k} must not be in a student notebook")
            P.extend(_check_spec(cell, name, i, source=source, resolve_refs=resolve_refs))
    return P


def _spec_of(cell: dict) -> dict:
    md = cell["metadata"]
    nbg, rlf = md["nbgrader"], md["rlf"]
    spec = {k: v for k, v in rlf.items() if k not in ("schema_version", "exercise")}
    spec["id"] = nbg["grade_id"]
    spec["points"] = float(nbg.get("points", 0)) if nbg.get("grade") else 0.0
    return spec


def _check_spec(cell, name, i, *, source, resolve_refs) -> list[Problem]:
    P = []
    spec = _spec_of(cell)
    gid = spec["id"]
    kind = spec["kind"]

    def err(msg):
        P.append(Problem(name, i + 1, gid, msg))

    try:
        ex = Exercise.from_spec(spec)
    except Exception as e:  # noqa: BLE001 - report any construction failure
        err(f"invalid {kind} spec: {type(e).__name__}: {e}")
        return P
    for msg in EXERCISE_KINDS[kind].spec_problems(spec, source=source,
                                                  graded=bool(cell["metadata"]["nbgrader"].get("grade"))):
        err(msg)
    for ref_key in ("generator", "solver"):
        ref = spec.get(ref_key)
        if ref is None:
            continue
        if not isinstance(ref, str) or ":" not in ref:
            err(f"rlf.{ref_key} must be 'package.module:function', got {ref!r}")
        elif ref_key == "generator" and ref.startswith("rlf.judge."):
            err(f"rlf.generator {ref!r} runs in the student's interpreter too (params() draws the "
                "parameters there): it cannot come from rlf.judge, which the student wheel leaves out")
        elif resolve_refs:
            try:
                resolve(ref)
            except Exception as e:  # noqa: BLE001
                err(f"rlf.{ref_key} {ref!r} cannot be imported: {type(e).__name__}: {e}")
    if resolve_refs and ex.randomised and not P:
        try:
            ex.expected("validator")
        except Exception as e:  # noqa: BLE001
            err(f"generator/solver fail on a sample student: {type(e).__name__}: {e}")
    return P


def check_notebook(nb, name="<notebook>", **kw) -> None:
    """Like :func:`validate_notebook` but raise :class:`MetadataError` on problems."""
    problems = validate_notebook(nb, name, **kw)
    if problems:
        raise MetadataError(problems)


def exercise_specs(nb: dict) -> list[tuple[int, dict]]:
    """``(cell_index, spec)`` for every graded answer cell (mcq/numeric/array/code/rubric)."""
    out = []
    for i, cell in enumerate(nb.get("cells", [])):
        info = cell_info(cell)
        if info["kind"] in GRADED_ANSWER_KINDS and info["solution"]:
            out.append((i, _spec_of(cell)))
    return out


def find_secrets(nb: dict) -> list[str]:
    """Describe any answer key or hidden test left in a (student) notebook."""
    found = []
    for i, cell in enumerate(nb.get("cells", [])):
        info = cell_info(cell)
        src = source_text(cell)
        rlf = (cell.get("metadata") or {}).get("rlf") or {}
        where = f"cell {i + 1} ({info['grade_id']})"
        for k in SECRET_KEYS:
            if k in rlf:
                found.append(f"{where}: rlf.{k}")
        if info["kind"] in CELL_KINDS and CELL_KINDS[info["kind"]].role is None:
            found.append(f"{where}: {info['kind']} cell")
        low = src.lower()  # any spelling: a misspelt marker must not hide a leak from this check
        if re.search(r"(begin|start)[\s_-]*hidden|hidden[\s_-]*tests?[\s_-]*(begin|start)", low):
            found.append(f"{where}: hidden test block")
        if re.search(r"(begin|start)[\s_-]*solutions?\b", low):
            found.append(f"{where}: solution block")
        if info["kind"] == "key":
            found.extend(f"{where}: {leak}" for leak in key_leaks(src))
    return found


# Fields of a key entry that carry an answer in plaintext (``Exercise.to_spec(include_key=True)``
# adds them; a hashed entry never has them).
PLAINTEXT_KEY_FIELDS = ("answer", "hidden_cases", "expected", "solver")


def key_leaks(src: str) -> list[str]:
    """What the source of a key cell gives away: a key whose mode is not ``hashed``, an entry with
    a plaintext answer field, or a key that is not a plain literal (and so cannot be checked).

    Reads the ``install_key(...)`` argument as a Python literal (``assign.key_source`` writes it
    with ``pprint``, so in single quotes: a text search for ``"mode": "plain"`` never matched).
    """
    import ast

    try:
        tree = ast.parse(src)
    except SyntaxError:
        return ["key cell that is not valid Python (cannot be checked for plaintext answers)"]
    leaks = []
    for node in ast.walk(tree):
        if not (isinstance(node, ast.Call) and node.args):
            continue
        f = node.func
        name = f.id if isinstance(f, ast.Name) else f.attr if isinstance(f, ast.Attribute) else ""
        if not name.endswith("install_key"):
            continue
        try:
            key = ast.literal_eval(node.args[0])
        except (ValueError, SyntaxError, TypeError, MemoryError, RecursionError):
            leaks.append("key that is not a plain literal (cannot be checked for plaintext answers)")
            continue
        if not isinstance(key, dict):
            leaks.append("key that is not a dict")
            continue
        if key.get("mode") != "hashed":
            leaks.append(f"plaintext key (mode {key.get('mode')!r})")
        for eid, entry in (key.get("exercises") or {}).items():
            for field in PLAINTEXT_KEY_FIELDS:
                if isinstance(entry, dict) and field in entry:
                    leaks.append(f"plaintext {field} for {eid}")
            if isinstance(entry, dict) and "key" in entry and entry.get("feedback") != "instant":
                leaks.append(f"a digest for {eid}, whose feedback is on submission")
    return leaks
