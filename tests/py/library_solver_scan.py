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

What it does not look for: answers that take more than one call, or extra arguments the
exercise does not give. Two such compositions are known and left in on purpose, since finding
them is the understanding the exercise asks for: the return-to-go of ``s12-b1`` / ``s63-c1`` is
``compute_gae(r, 0, 0, 0, 0, gamma, lam=1.0)[0]``, and ``s12-b6``'s TD(0) step is
``q_learning_update`` on a one-column table. Nor does it see methods, or a call that needs more
than 2 s.

Run as a script (in a scratch directory, each call under a 2 s alarm, its output swallowed):
prints JSON ``{"hits": [[exercise, function], ...], "calls": n, "functions": n, "exercises": n}``
(``calls``: the calls a function's signature allowed and the scan made).
``--plant ID`` first adds the exercise's own reference solver to ``rlf.tabular`` under a private
name, to show that the scan finds a leak when there is one; with ``--renamed`` the planted
function's parameters have other names, so only the call by position can find it.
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


UNIMPORTED: list[str] = []  # modules that did not import here (the test wants none)


def shipped_functions() -> dict[str, object]:
    """``module:name`` -> function, for every function defined in a module the wheel ships."""
    out: dict[str, object] = {}
    for info in pkgutil.walk_packages(rlf.__path__, "rlf."):
        rel = info.name.removeprefix("rlf.").replace(".", "/")
        if f"{rel}.py" in JUDGE_ONLY or info.name.startswith(SKIP_MODULES):
            continue
        try:
            mod = importlib.import_module(info.name)
        except Exception as e:  # noqa: BLE001 - reported: a module the scan cannot see is a gap
            UNIMPORTED.append(f"{info.name}: {type(e).__name__}")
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


def _order(ex: Exercise, names: list[str]) -> list[str]:
    """The inputs in the order the exercise's function takes them (its reference solver's
    signature; a case's keywords come in any order)."""
    try:
        params = list(inspect.signature(resolve(ex.solver)).parameters) if ex.solver else []
    except (TypeError, ValueError, ImportError):
        params = []
    return [n for n in params if n in names] + [n for n in names if n not in params]


def answers(ex: Exercise, fn) -> tuple[bool, int]:
    """Does one call of ``fn`` earn every point of ``ex``? And how many ways were tried."""
    tried = 0
    if ex.kind == "code":
        case = (ex.hidden_cases or ex.cases)[0]
        args, kwargs = ex.case_inputs(case)
        names = _order(ex, list(kwargs))
        for shape in _shapes(fn, [f"_{i}" for i in range(len(args))] + names) if args else _shapes(fn, names):
            tried += 1
            if shape == "kw":
                student = fn
            else:  # the same values by position, in the function's own order
                student = (lambda *a, _n=tuple(names), **k: fn(*a, *[k[n] for n in _n if n in k]))
            try:
                if _full(_quiet(lambda: ex.grade(student, "s0000001", which="hidden"))):
                    return True, tried
            except BaseException:  # noqa: BLE001 - a call that blows up answers nothing
                continue
        return False, tried
    names = _order(ex, list(ex.params(STUDENTS[0])))
    for shape in _shapes(fn, names):
        tried += 1
        ok = True
        for sid in STUDENTS:
            p = ex.params(sid)
            try:
                value = _quiet(lambda: fn(**p) if shape == "kw" else fn(*[p[n] for n in names]))
                ok = _full(ex.grade(value, sid))
            except BaseException:  # noqa: BLE001
                ok = False
            if not ok:
                break
        if ok:
            return True, tried
    return False, tried


def _renamed(fn):
    """``fn`` behind a function whose parameters have other names (found only by position)."""
    params = list(inspect.signature(fn).parameters.values())
    names = [f"x{i}" for i in range(len(params))]
    ns = {"_fn": fn, **{f"_d{i}": p.default for i, p in enumerate(params)}}
    heads = [n if p.default is p.empty else f"{n}=_d{i}" for i, (n, p) in enumerate(zip(names, params))]
    exec(f"def _planted({', '.join(heads)}):\n    return _fn({', '.join(names)})\n", ns)  # noqa: S102
    return ns["_planted"]


def scan(plant: str | None = None, renamed: bool = False) -> dict:
    signal.signal(signal.SIGALRM, _alarm)
    exercises = graded_exercises()
    if plant:
        import rlf.tabular

        ex = next(e for e in exercises if e.id == plant)
        solver = resolve(ex.solver)
        rlf.tabular.__dict__["_planted"] = _renamed(solver) if renamed else solver
    functions = shipped_functions()
    if plant:
        functions["rlf.tabular:_planted"] = rlf.tabular.__dict__["_planted"]
    hits, calls = [], 0
    np.seterr(all="ignore")
    for ex in exercises:
        for ref, fn in functions.items():
            hit, tried = answers(ex, fn)
            calls += tried
            if hit:
                hits.append([ex.id, ref])
    return {"hits": hits, "calls": calls, "functions": len(functions), "exercises": len(exercises),
            "ids": sorted(e.id for e in exercises), "unimported": UNIMPORTED}


if __name__ == "__main__":
    plant = sys.argv[sys.argv.index("--plant") + 1] if "--plant" in sys.argv else None
    with tempfile.TemporaryDirectory() as tmp:
        os.chdir(tmp)
        result = scan(plant, renamed="--renamed" in sys.argv)
    sys.stdout.write(json.dumps(result) + "\n")
