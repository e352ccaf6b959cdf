"""The assign pipeline: one instructor source notebook -> instructor build, student build,
and the grader's master file.

Notebooks are plain nbformat-4 dicts (``json.load``); every transform is a pure
function ``transform(nb, ctx) -> new nb`` that never mutates its input.

Pipeline (in this order; :data:`PIPELINE`)
------------------------------------------
====  =====================  ========  ====================================================
 #    transform              builds    why here
====  =====================  ========  ====================================================
 1    validate_metadata      both      fail fast: later steps assume valid metadata
 2    normalise              both      str sources, complete nbgrader blocks, tests locked
 3    assign_cell_ids        both      stable ids *before* anything is removed, so the
                                       instructor build, student build and master agree
 4    insert_key_cell        both      needs the answer keys (before they are stripped)
                                       and must exist before locking and checksums
 5    strip_solutions        student   ``# BEGIN/END SOLUTION`` -> placeholders
 6    strip_answer_keys      student   drops ``rlf.answer`` / ``rlf.hidden_cases``; after 5
                                       (placeholders use metadata such as ``variable``)
 6b   guard_public_tests     student   public tests cells run ``with public_tests(id):`` so
                                       an unwritten function is reported, not raised, and
                                       Run all goes on; the master keeps the plain tests
 7    lock_cells             both      after all source edits: the locked roles (locked,
                                       tests, key: ``metadata.LOCKED_ROLES``) become
                                       ``editable: false, deletable: false``
 8    clear_outputs          both      no stale outputs (and no answers in outputs)
 9    compute_checksums      both      over final sources, so they match what ships
10    stamp                  both      notebook ``metadata.rlf`` incl. the release id,
                                       a hash of the final student cells; last, because
                                       it hashes the result of every step before it
====  =====================  ========  ====================================================

There is no step for hidden tests: ``hidden-tests`` cells and ``HIDDEN TESTS`` blocks stop
the build in step 1 (:data:`rlf.judge.metadata.CELL_KINDS`), since nothing could grade them.

The master file (:func:`build_master`) is computed from the instructor and student
builds; it must go to ``--grader-dir`` and never into the student site.

CLI::

    python -m rlf.judge.assign --mode student IN.ipynb|IN.md ... --out site/files/lessons \
        [--grader-dir build/grader] [--salt SECRET] [--no-resolve]
"""

from __future__ import annotations

import argparse
import ast
import copy
import hashlib
import json
import pprint
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path

from rlf.grading.exercises import CODE_PLACEHOLDER, EXERCISE_KINDS, SECRET_KEYS, TEXT_PLACEHOLDER, Exercise, default_variable
from rlf.grading.ids import exercise_of
from .keys import build_key
from .replay import is_demo
from .metadata import (
    GRADED_ANSWER_KINDS, HIDDEN_BLOCK_REFUSED, LOCKED_ROLES, NBGRADER_SCHEMA_VERSION, NOTEBOOK_SCHEMA,
    MetadataError, Problem, cell_info, cell_role, check_notebook, exercise_specs, find_secrets,
    notebook_lesson, source_text,
)

MASTER_SCHEMA = "rlf.master/1"
ASSIGN_VERSION = "rlf.judge.assign/1"

BEGIN_SOLUTION = re.compile(r"^\s*(?:#+|<!--)\s*BEGIN SOLUTION\s*(?:-->)?\s*$")
END_SOLUTION = re.compile(r"^\s*(?:#+|<!--)\s*END SOLUTION\s*(?:-->)?\s*$")
BEGIN_HIDDEN = re.compile(r"^\s*#+\s*BEGIN HIDDEN TESTS\s*$")
END_HIDDEN = re.compile(r"^\s*#+\s*END HIDDEN TESTS\s*$")

# A line that looks like a marker but is not one exactly (case, plural, spacing, missing
# comment sign): the build stops on it, since a misspelt HIDDEN TESTS marker would ship the test.
NEAR_MARKER = re.compile(
    r"^\s*(?:#+|<!--|//)?\s*(?:begin|end|start|stop)[\s_-]*(?:of[\s_-]*)?"
    r"(?:solutions?|hidden[\s_-]*tests?|hidden|tests?[\s_-]*hidden)\s*(?:-->)?\s*:?\s*$",
    re.IGNORECASE)
EXACT_MARKERS = (BEGIN_SOLUTION, END_SOLUTION, BEGIN_HIDDEN, END_HIDDEN)
# Calls that name an exercise of this lesson: the id must exist.
EXERCISE_CALL = re.compile(
    r"\b(show_choices|params|label_for|check|check_answer|exercise)\(\s*[\"']([^\"']+)[\"']")


__all__ = [
    "AssignContext", "AssignResult", "PIPELINE", "assign_notebook", "assign_all", "build_master",
    "cell_role", "load_notebook", "main", "MASTER_SCHEMA", "AssignError",
]


class AssignError(MetadataError):
    pass


@dataclass
class AssignContext:
    mode: str  # "student" | "instructor"
    name: str = "<notebook>"
    salt: str = ""
    resolve_refs: bool = True

    def __post_init__(self):
        if self.mode not in ("student", "instructor"):
            raise ValueError("mode must be 'student' or 'instructor'")


# ------------------------------------------------------------------------------ helpers
def _copy(nb):
    return copy.deepcopy(nb)


def _cells(nb):
    return nb["cells"]


def _md(cell):
    return cell.setdefault("metadata", {})


def _err(ctx, i, gid, msg, line=None):
    raise AssignError([Problem(ctx.name, i + 1, gid, msg, line)])


def near_miss_markers(nb, name="<notebook>") -> list[Problem]:
    """Lines that look like BEGIN/END SOLUTION or HIDDEN TESTS markers but are not exactly one.

    >>> nb = {"cells": [{"cell_type": "code", "source": "x = 1\\n### BEGIN HIDDEN TEST\\nassert x"}]}
    >>> print(near_miss_markers(nb, "demo.md")[0])
    demo.md: cell 1, line 2: '### BEGIN HIDDEN TEST' is not a marker; write '### BEGIN HIDDEN TESTS'
    """
    out = []
    for i, cell in enumerate(nb.get("cells", [])):
        for j, line in enumerate(source_text(cell).split("\n")):
            if NEAR_MARKER.match(line) and not any(m.match(line) for m in EXACT_MARKERS):
                low = line.lower()
                which = "END" if re.search(r"\b(end|stop)", low) else "BEGIN"
                want = (f"### {which} HIDDEN TESTS" if "hidden" in low
                        else (f"<!-- {which} SOLUTION -->" if cell.get("cell_type") == "markdown"
                              else f"# {which} SOLUTION"))
                out.append(Problem(name, i + 1, cell_info(cell)["grade_id"],
                                   f"{line.strip()!r} is not a marker; write {want!r}", j + 1))
    return out


def unknown_exercise_refs(nb, name="<notebook>") -> list[Problem]:
    """Calls such as ``show_choices("s16-a2")`` that name an exercise this lesson does not have."""
    known = {spec["id"] for _, spec in exercise_specs(nb)}
    out = []
    for i, cell in enumerate(nb.get("cells", [])):
        if cell.get("cell_type") != "code" or cell_info(cell)["kind"] == "key":
            continue
        for j, line in enumerate(source_text(cell).split("\n")):
            if line.lstrip().startswith("#"):
                continue
            for m in EXERCISE_CALL.finditer(line):
                if m[2] not in known:
                    have = ", ".join(sorted(known)) or "none"
                    out.append(Problem(name, i + 1, cell_info(cell)["grade_id"],
                                       f"{m[1]}({m[2]!r}) names no exercise of this lesson "
                                       f"(its exercises: {have})", j + 1))
    return out


def _regions(lines, begin, end, ctx, i, gid, what):
    """Yield (start, stop) line index pairs of marked regions; error on imbalance."""
    out, start = [], None
    for j, line in enumerate(lines):
        if begin.match(line):
            if start is not None:
                _err(ctx, i, gid, f"nested '{what}' markers", j + 1)
            start = j
        elif end.match(line):
            if start is None:
                _err(ctx, i, gid, f"END without BEGIN for '{what}'", j + 1)
            out.append((start, j))
            start = None
    if start is not None:
        _err(ctx, i, gid, f"BEGIN without END for '{what}'", start + 1)
    return out


def _placeholder(cell) -> str:
    info = cell_info(cell)
    rlf = _md(cell).get("rlf") or {}
    if info["cell_type"] != "code":
        return TEXT_PLACEHOLDER
    kind = info["kind"]
    if kind == "identity":
        return 'set_student("")  # YOUR STUDENT ID HERE (between the quotes)'
    if kind in EXERCISE_KINDS:
        return EXERCISE_KINDS[kind].placeholder(rlf.get("variable") or default_variable(info["grade_id"]))
    return CODE_PLACEHOLDER


def _indent(line: str) -> str:
    return line[: len(line) - len(line.lstrip())]


# ------------------------------------------------------------------------------ transforms
def validate_metadata(nb, ctx):
    check_notebook(nb, ctx.name, source=True, resolve_refs=ctx.resolve_refs)
    problems = near_miss_markers(nb, ctx.name) + unknown_exercise_refs(nb, ctx.name)
    if problems:
        raise AssignError(problems)
    for i, cell in enumerate(_cells(nb)):
        src = source_text(cell)
        info = cell_info(cell)
        lines = src.split("\n")
        sol_line = next((j for j, x in enumerate(lines) if BEGIN_SOLUTION.match(x)), None)
        if not info["solution"] and sol_line is not None:
            _err(ctx, i, info["grade_id"], "solution markers in a cell that is not a solution cell",
                 sol_line + 1)
        hid_line = next((j for j, x in enumerate(lines) if BEGIN_HIDDEN.match(x)), None)
        if cell_role(cell) != "tests" and hid_line is not None:
            _err(ctx, i, info["grade_id"], "HIDDEN TESTS markers outside a tests cell", hid_line + 1)
        elif hid_line is not None:
            _err(ctx, i, info["grade_id"], HIDDEN_BLOCK_REFUSED, hid_line + 1)
        _regions(lines, BEGIN_SOLUTION, END_SOLUTION, ctx, i, info["grade_id"], "SOLUTION")
        _regions(lines, BEGIN_HIDDEN, END_HIDDEN, ctx, i, info["grade_id"], "HIDDEN TESTS")
        if info["solution"] and info["cell_type"] == "code" and sol_line is None and src.strip():
            _err(ctx, i, info["grade_id"], "a code solution cell without '# BEGIN SOLUTION' / '# END SOLUTION' "
                 "markers: the student build would replace the whole cell, its def line too, with the "
                 "placeholder; mark the lines the student writes", 1)
    _check_tests_call_their_function(nb, ctx)
    return nb


def _check_tests_call_their_function(nb, ctx):
    """A tests cell of a coding exercise must use the function it tests: one that never names it
    (a copy-paste from another exercise, a renamed function) passes for any submission."""
    functions = {}
    for cell in _cells(nb):
        info = cell_info(cell)
        fn = (_md(cell).get("rlf") or {}).get("function")
        if info["kind"] == "code" and info["solution"] and isinstance(fn, str):
            functions[info["grade_id"]] = fn
    for i, cell in enumerate(_cells(nb)):
        if cell_role(cell) != "tests" or cell["cell_type"] != "code":
            continue
        info = cell_info(cell)
        ex = (_md(cell).get("rlf") or {}).get("exercise") or exercise_of(info["grade_id"] or "")
        fn = functions.get(ex)
        if fn is None:
            continue
        try:
            tree = ast.parse(source_text(cell))
        except SyntaxError:
            continue  # not plain Python (a magic): left to the person who wrote it
        names = {n.id for n in ast.walk(tree) if isinstance(n, ast.Name)}
        names |= {n.attr for n in ast.walk(tree) if isinstance(n, ast.Attribute)}
        if fn not in names:
            _err(ctx, i, info["grade_id"], f"this tests cell never calls {fn}(), the function of {ex}: "
                 "it would pass whatever the student wrote", 1)


def normalise(nb, ctx):
    nb = _copy(nb)
    for cell in _cells(nb):
        cell["source"] = source_text(cell)
        md = _md(cell)
        if cell["cell_type"] == "code":
            cell.setdefault("outputs", [])
            cell.setdefault("execution_count", None)
        nbg = md.get("nbgrader")
        if nbg is None:
            continue
        role = cell_role(cell)
        nbg.setdefault("solution", False)
        nbg.setdefault("grade", False)
        nbg.setdefault("locked", False)
        if role in LOCKED_ROLES:
            nbg["locked"] = True
        nbg.setdefault("points", 0)
        if not nbg["grade"]:
            nbg["points"] = 0
        nbg["schema_version"] = NBGRADER_SCHEMA_VERSION
        nbg["cell_type"] = cell["cell_type"]
    return nb


def assign_cell_ids(nb, ctx):
    nb = _copy(nb)
    lesson = notebook_lesson(nb)
    for i, cell in enumerate(_cells(nb)):
        gid = cell_info(cell)["grade_id"]
        cell["id"] = gid if gid else f"{lesson}-c{i:03d}"
    nb["nbformat_minor"] = max(int(nb.get("nbformat_minor", 5)), 5)
    return nb


def _exercises(nb) -> list[Exercise]:
    return [Exercise.from_spec(spec) for _, spec in exercise_specs(nb)]


def key_source(key: dict) -> str:
    lesson = key["lesson"]
    body = pprint.pformat(key, width=100, sort_dicts=True)
    note = ("no answers here: instant-feedback exercises carry salted digests, the rest are judged "
            "only when you submit" if key["mode"] == "hashed" else "INSTRUCTOR BUILD: plaintext answers")
    return (f"# Answer key for lesson {lesson}, generated by rlf.judge.assign; do not edit.\n"
            f"# ({note})\n"
            "from rlf.grading import install_key as _rlf_install_key\n"
            f"_rlf_install_key({body})\n"
            "del _rlf_install_key")


def insert_key_cell(nb, ctx):
    nb = _copy(nb)
    exs = _exercises(nb)
    if not exs:
        return nb
    lesson = notebook_lesson(nb)
    key = build_key(exs, lesson, mode="plain" if ctx.mode == "instructor" else "hashed",
                    secret=ctx.salt)
    src = key_source(key)
    cells = _cells(nb)
    for cell in cells:
        if cell_info(cell)["kind"] == "key":
            cell["source"] = src
            return nb
    first = next(i for i, c in enumerate(cells) if cell_info(c)["kind"] in GRADED_ANSWER_KINDS
                 or cell_info(c)["kind"] == "identity")
    # put it after the identity cell if that is the first exercise-related cell
    if cell_info(cells[first])["kind"] == "identity":
        first += 1
    cells.insert(first, {
        "cell_type": "code", "id": f"{lesson}-key", "execution_count": None, "outputs": [],
        "source": src,
        "metadata": {
            "nbgrader": {"grade_id": f"{lesson}-key", "solution": False, "grade": False,
                         "locked": True, "points": 0, "schema_version": NBGRADER_SCHEMA_VERSION,
                         "cell_type": "code"},
            "rlf": {"kind": "key"},
        },
    })
    return nb


def strip_solutions(nb, ctx):
    nb = _copy(nb)
    for i, cell in enumerate(_cells(nb)):
        info = cell_info(cell)
        if not info["solution"]:
            continue
        lines = cell["source"].split("\n")
        regions = _regions(lines, BEGIN_SOLUTION, END_SOLUTION, ctx, i, info["grade_id"], "SOLUTION")
        ph = _placeholder(cell)
        if not regions:
            cell["source"] = ph
            continue
        out, pos = [], 0
        for a, b in regions:
            out.extend(lines[pos:a])
            ind = _indent(lines[a])
            out.extend(ind + x if x else x for x in ph.split("\n"))
            pos = b + 1
        out.extend(lines[pos:])
        cell["source"] = "\n".join(out)
    return nb


def strip_answer_keys(nb, ctx):
    nb = _copy(nb)
    for cell in _cells(nb):
        rlf = _md(cell).get("rlf")
        if isinstance(rlf, dict):
            for k in SECRET_KEYS:
                rlf.pop(k, None)
    return nb


PUBLIC_TESTS_GUARD = ("from rlf.grading import public_tests\n"
                      "with public_tests({gid!r}):  # code not written yet is reported, not raised\n")


def _statements(src: str):
    return [ast.dump(n) for n in ast.parse(src).body]


def guard_public_tests(nb, ctx):
    """Wrap each public tests cell of the student build in ``with public_tests(id):``.

    A fresh student notebook's public tests call placeholders that raise
    ``NotImplementedError``; unwrapped, the first one stops "Run all". The grader never runs
    this copy: it runs the instructor's tests from the master file, where the same error
    scores "unanswered". A cell whose statements would change when indented (a multi-line
    string literal) stops the build; one that is not plain Python (a magic) is left as it is.
    """
    nb = _copy(nb)
    for i, cell in enumerate(_cells(nb)):
        if cell_role(cell) != "tests" or cell["cell_type"] != "code":
            continue
        body = cell["source"].rstrip()
        if not body.strip():
            continue
        try:
            want = _statements(body)
        except SyntaxError:
            continue
        gid = cell_info(cell)["grade_id"]
        wrapped = PUBLIC_TESTS_GUARD.format(gid=gid) + "\n".join(
            "    " + line if line.strip() else line for line in body.split("\n"))
        got = ast.parse(wrapped).body[-1]
        if not isinstance(got, ast.With) or [ast.dump(n) for n in got.body] != want:
            _err(ctx, i, gid, "this public tests cell changes meaning when indented under "
                 "`with public_tests(...)` (a multi-line string?): write it without one")
        cell["source"] = wrapped
    return nb


def lock_cells(nb, ctx):
    nb = _copy(nb)
    for cell in _cells(nb):
        role = cell_role(cell)
        md = _md(cell)
        if role in LOCKED_ROLES or (
            role == "markdown" and cell_info(cell)["locked"]
        ):
            md["editable"] = False
            md["deletable"] = False
        elif role in ("answer", "identity"):
            md.pop("editable", None)
            md["deletable"] = False
    return nb


def clear_outputs(nb, ctx):
    nb = _copy(nb)
    for cell in _cells(nb):
        if cell["cell_type"] == "code":
            cell["outputs"] = []
            cell["execution_count"] = None
        md = _md(cell)
        md.pop("execution", None)
    return nb


def checksum(cell: dict) -> str:
    info = cell_info(cell)
    parts = [str(info["grade_id"]), str(cell.get("cell_type")), repr(float(info["points"] or 0)),
             str(info["solution"]), str(info["grade"]), str(info["locked"]), source_text(cell)]
    return hashlib.sha256("\x1f".join(parts).encode("utf-8")).hexdigest()


def compute_checksums(nb, ctx):
    nb = _copy(nb)
    for cell in _cells(nb):
        nbg = _md(cell).get("nbgrader")
        if isinstance(nbg, dict):
            nbg.pop("checksum", None)
            nbg["checksum"] = checksum(cell)
    return nb


def release_id(student_nb: dict) -> str:
    h = hashlib.sha256()
    for cell in student_nb["cells"]:
        nbg = (cell.get("metadata") or {}).get("nbgrader") or {}
        h.update(json.dumps([cell.get("cell_type"), source_text(cell), nbg], sort_keys=True).encode())
    return h.hexdigest()[:16]


def stamp(nb, ctx):
    nb = _copy(nb)
    rlf = nb["metadata"].setdefault("rlf", {})
    rlf["schema"] = NOTEBOOK_SCHEMA
    rlf["mode"] = ctx.mode
    rlf["source"] = Path(ctx.name).name
    rlf.pop("release", None)
    if ctx.mode == "student":
        rlf["release"] = release_id(nb)
    return nb


PIPELINE = [
    ("validate_metadata", validate_metadata, ("student", "instructor")),
    ("normalise", normalise, ("student", "instructor")),
    ("assign_cell_ids", assign_cell_ids, ("student", "instructor")),
    ("insert_key_cell", insert_key_cell, ("student", "instructor")),
    ("strip_solutions", strip_solutions, ("student",)),
    ("strip_answer_keys", strip_answer_keys, ("student",)),
    ("guard_public_tests", guard_public_tests, ("student",)),
    ("lock_cells", lock_cells, ("student", "instructor")),
    ("clear_outputs", clear_outputs, ("student", "instructor")),
    ("compute_checksums", compute_checksums, ("student", "instructor")),
    ("stamp", stamp, ("student", "instructor")),
]


def assign_notebook(nb: dict, mode: str = "student", *, name: str = "<notebook>", salt: str = "",
                    resolve_refs: bool = True) -> dict:
    """Run the pipeline for one build; returns a new notebook dict."""
    ctx = AssignContext(mode, name, salt, resolve_refs)
    for _, fn, modes in PIPELINE:
        if mode in modes:
            nb = fn(nb, ctx)
    if mode == "student":
        leaks = find_secrets(nb)
        if leaks:  # pragma: no cover - a pipeline bug, never an authoring error
            raise AssertionError(f"{name}: secrets left in the student build: {leaks}")
    return nb


@dataclass
class AssignResult:
    instructor: dict
    student: dict
    master: dict
    lesson: str = field(default="")


def assign_all(nb: dict, *, name: str = "<notebook>", salt: str = "",
               resolve_refs: bool = True) -> AssignResult:
    inst = assign_notebook(nb, "instructor", name=name, salt=salt, resolve_refs=resolve_refs)
    stud = assign_notebook(nb, "student", name=name, salt=salt, resolve_refs=False)
    inst["metadata"]["rlf"]["release"] = stud["metadata"]["rlf"]["release"]
    master = build_master(inst, stud, name=name)
    return AssignResult(inst, stud, master, notebook_lesson(nb) or "")


def build_master(instructor: dict, student: dict, *, name: str = "<notebook>") -> dict:
    """The grader's master file: structure + release sources (public part) and the
    instructor's answer keys, solvers and hidden cases (``secrets``, read only by the judge)."""
    rel = {c["id"]: (j, c) for j, c in enumerate(student["cells"])}
    cells, exercises = [], {}
    for cell in instructor["cells"]:
        info = cell_info(cell)
        role = cell_role(cell)
        j, rc = rel.get(cell["id"], (None, None))
        entry = {
            "id": cell["id"], "role": role, "cell_type": cell["cell_type"],
            "grade_id": info["grade_id"], "kind": info["kind"], "exercise": info["exercise"],
            "points": float(info["points"] or 0) if info["grade"] else 0.0,
            "solution": info["solution"], "grade": info["grade"], "locked": role in LOCKED_ROLES,
            "release_index": j,
            "source": source_text(rc) if rc is not None else "",
            "checksum": ((rc.get("metadata") or {}).get("nbgrader") or {}).get("checksum")
            if rc is not None else None,
        }
        if role == "context" and is_demo(cell):
            entry["demo"] = True  # the grader leaves it out unless a submission needs it (replay.py)
        cells.append(entry)
    for _, spec in exercise_specs(instructor):
        ex = Exercise.from_spec(spec)
        exercises[ex.id] = ex.to_spec(include_key=True)
    public = {
        eid: {k: spec[k] for k in ("kind", "points", "grade_id") if k in spec}
        | ({"variable": spec["variable"]} if "variable" in spec else {})
        | ({"function": spec["function"]} if "function" in spec else {})
        | ({"open_book": spec["open_book"]} if "open_book" in spec else {})
        for eid, spec in exercises.items()
    }
    total = sum(c["points"] for c in cells)
    return {
        "schema": MASTER_SCHEMA,
        "generator": ASSIGN_VERSION,
        "lesson": notebook_lesson(instructor),
        "release": student["metadata"]["rlf"]["release"],
        "source": Path(name).name,
        "total_points": total,
        "cells": cells,
        "exercises": public,
        "secrets": {"keys": exercises},
    }


# ------------------------------------------------------------------------------ CLI
def load_notebook(path: str | Path) -> dict:
    """Load ``.ipynb`` (json) or a jupytext MyST ``.md`` source (needs jupytext)."""
    path = Path(path)
    text = path.read_text(encoding="utf-8")
    if path.suffix == ".ipynb":
        return json.loads(text)
    import jupytext  # build-time dependency only

    return json.loads(jupytext.writes(jupytext.reads(text, fmt="md:myst"), fmt="ipynb"))


def _dump(nb) -> str:
    return json.dumps(nb, indent=1, ensure_ascii=False, sort_keys=True) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m rlf.judge.assign", description=__doc__.split("\n")[0])
    ap.add_argument("inputs", nargs="+", help="source notebooks (.ipynb or MyST .md)")
    ap.add_argument("--mode", choices=("student", "instructor", "both"), default="student")
    ap.add_argument("--out", required=True, help="directory for the built notebooks (release dir)")
    ap.add_argument("--instructor-out", help="directory for instructor builds with --mode both")
    ap.add_argument("--grader-dir", help="directory for <lesson>.master.json (NOT the student site)")
    ap.add_argument("--salt", default="", help="secret mixed into formative-key salts")
    ap.add_argument("--no-resolve", action="store_true", help="do not import generators/solvers")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    if args.grader_dir and Path(args.grader_dir).resolve() == out.resolve():
        ap.error("--grader-dir must differ from --out: the master file holds the answer keys")
    status = 0
    for inp in args.inputs:
        try:
            nb = load_notebook(inp)
            res = assign_all(nb, name=str(inp), salt=args.salt, resolve_refs=not args.no_resolve)
        except (MetadataError, json.JSONDecodeError, OSError) as e:
            print(f"error: {inp}: {e}", file=sys.stderr)
            status = 1
            continue
        stem = Path(inp).stem
        if args.mode in ("student", "both"):
            (out / f"{stem}.ipynb").write_text(_dump(res.student), encoding="utf-8")
        if args.mode == "instructor":
            (out / f"{stem}.ipynb").write_text(_dump(res.instructor), encoding="utf-8")
        if args.mode == "both":
            iout = Path(args.instructor_out or out / "instructor")
            iout.mkdir(parents=True, exist_ok=True)
            (iout / f"{stem}.ipynb").write_text(_dump(res.instructor), encoding="utf-8")
        if args.grader_dir:
            g = Path(args.grader_dir)
            g.mkdir(parents=True, exist_ok=True)
            (g / f"{res.lesson}.master.json").write_text(
                json.dumps(res.master, indent=1, sort_keys=True) + "\n", encoding="utf-8")
        print(f"{inp}: lesson {res.lesson}, release {res.master['release']}, "
              f"{res.master['total_points']:g} points")
    return status


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
