"""Which graded exercises does one call of a shipped ``rlf`` function answer?

The adversary: a student who reads the course package (every module the student wheel ships,
private names included) and answers an exercise by calling one of its functions on the
exercise's own inputs. For every graded numeric/array exercise with per-student parameters and
every coding exercise of every lesson, this scan calls every function defined in a shipped
``rlf`` module:

* numeric / array: with the student's parameters, by keyword and by position, for several
  students; a function that earns full points for all of them answers the exercise;
* code: as the student's function itself (by keyword, or the same values by position) on the
  hidden cases; full points means it answers the exercise.

Run as a script (in a scratch directory, each call under a 2 s alarm, its output swallowed):
prints JSON ``{"hits": [[exercise, function], ...], "calls": n, "functions": n, "exercises": n}``.
``--plant ID`` first adds the exercise's own reference solver to ``rlf.tabular`` under a private
name, to show that the scan finds a leak when there is one.
"""

from __future__ import annotations

import contextlib
import importlib
import inspect
import io
import json
import os
import pkgutil
import signal
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path[:0] = [str(ROOT / "py"), str(ROOT / "tools")]

import numpy as np  # noqa: E402

import rlf  # noqa: E402
from build_wheel import JUDGE_ONLY  # noqa: E402
from lessons import load_lesson  # noqa: E402
from rlf.grading.exercises import Exercise, resolve  # noqa: E402
from rlf.grading.metadata import exercise_specs  # noqa: E402

STUDENTS = ("s0000001", "s0000002", "demo-student")
# entry points that act on the machine (write files, start servers), not on numbers
SKIP_MODULES = ("rlf.grading.assign", "rlf.grading.autograde", "rlf.grading.judge")


class _Timeout(BaseException):
    pass


def _alarm(*_):
    raise _Timeout


def shipped_functions() -> dict[str, object]:
    """``module:name`` -> function, for every function defined in a module the wheel ships."""
    out: dict[str, object] = {}
    for info in pkgutil.walk_packages(rlf.__path__, "rlf."):
        rel = info.name.removeprefix("rlf.").replace(".", "/")
        if f"{rel}.py" in JUDGE_ONLY or info.name.startswith(SKIP_MODULES):
            continue
        try:
            mod = importlib.import_module(info.name)
        except Exception:  # noqa: BLE001 - browser-only modules (js, pyodide) do not import here
            continue
        for name, obj in vars(mod).items():
            if inspect.isfunction(obj) and obj.__module__ == mod.__name__:
                out[f"{info.name}:{name}"] = obj
    return out


def graded_exercises() -> list[Exercise]:
    out = []
    for path in sorted((ROOT / "lessons").glob("[0-9]*.md")):
        for _, spec in exercise_specs(load_lesson(path)):
            if float(spec.get("points", 0) or 0) <= 0:
                continue
            kind = spec.get("kind")
            if kind == "code" or (kind in ("numeric", "array") and spec.get("generator")):
                out.append(Exercise.from_spec(spec))
    return out


def _shapes(fn, names: list[str]) -> list[str]:
    """How ``fn`` can take these values: 'kw' (all by name), 'pos' (all in order)."""
    try:
        sig = inspect.signature(fn)
    except (TypeError, ValueError):
        return []
    ps = list(sig.parameters.values())
    var_kw = any(p.kind is p.VAR_KEYWORD for p in ps)
    named = {p.name for p in ps if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)}
    required = {p.name for p in ps if p.default is p.empty and p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)}
    shapes = []
    if required <= set(names) and (var_kw or set(names) <= named):
        shapes.append("kw")
    positional = [p for p in ps if p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD)]
    n_req = sum(p.default is p.empty for p in positional)
    var_pos = any(p.kind is p.VAR_POSITIONAL for p in ps)
    if n_req <= len(names) and (var_pos or len(names) <= len(positional)) and not required - {p.name for p in positional}:
        shapes.append("pos")
    return shapes


def _quiet(call):
    signal.setitimer(signal.ITIMER_REAL, 2.0)
    try:
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
            return call()
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)


def _full(res) -> bool:
    return res.points >= res.max_points > 0


def answers(ex: Exercise, fn) -> bool:
    """Does one call of ``fn`` earn every point of ``ex``?"""
    if ex.kind == "code":
        case = (ex.hidden_cases or ex.cases)[0]
        args, kwargs = ex.case_inputs(case)
        names = list(kwargs)
        for shape in _shapes(fn, [f"_{i}" for i in range(len(args))] + names) if args else _shapes(fn, names):
            student = fn if shape == "kw" else (lambda *a, **k: fn(*a, *k.values()))
            try:
                if _full(_quiet(lambda: ex.grade(student, "s0000001", which="hidden"))):
                    return True
            except BaseException:  # noqa: BLE001 - a call that blows up answers nothing
                continue
        return False
    names = list(ex.params(STUDENTS[0]))
    for shape in _shapes(fn, names):
        ok = True
        for sid in STUDENTS:
            p = ex.params(sid)
            try:
                value = _quiet(lambda: fn(**p) if shape == "kw" else fn(*p.values()))
                ok = _full(ex.grade(value, sid))
            except BaseException:  # noqa: BLE001
                ok = False
            if not ok:
                break
        if ok:
            return True
    return False


def scan(plant: str | None = None) -> dict:
    signal.signal(signal.SIGALRM, _alarm)
    exercises = graded_exercises()
    if plant:
        import rlf.tabular

        ex = next(e for e in exercises if e.id == plant)
        rlf.tabular.__dict__["_planted"] = resolve(ex.solver)
    functions = shipped_functions()
    if plant:
        functions["rlf.tabular:_planted"] = rlf.tabular.__dict__["_planted"]
    hits, calls = [], 0
    np.seterr(all="ignore")
    for ex in exercises:
        for ref, fn in functions.items():
            calls += 1
            if answers(ex, fn):
                hits.append([ex.id, ref])
    return {"hits": hits, "calls": calls, "functions": len(functions), "exercises": len(exercises),
            "ids": sorted(e.id for e in exercises)}


if __name__ == "__main__":
    plant = sys.argv[sys.argv.index("--plant") + 1] if "--plant" in sys.argv else None
    with tempfile.TemporaryDirectory() as tmp:
        os.chdir(tmp)
        result = scan(plant)
    sys.stdout.write(json.dumps(result) + "\n")
