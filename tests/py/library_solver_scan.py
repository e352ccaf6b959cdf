"""Which graded exercises does shipped ``rlf`` code answer?

The adversary: a student who reads the course package (every module the student wheel ships,
private names included) and answers an exercise with it. For every graded numeric/array exercise
with per-student parameters and every coding exercise of every lesson, this scan tries every
function and class defined in a shipped ``rlf`` module, and every method of the classes that can
be made without arguments (each call on a new instance):

* numeric / array: called with the student's parameters, by keyword and by position, for several
  students; one that earns full points for all of them answers the exercise;
* code: as the student's function itself (by keyword, or the same values by position) on the
  hidden cases; full points means it answers the exercise;
* short compositions: called by keyword with the inputs it needs and the exercise does not give
  filled with 0 (zeros shaped like the exercise's first array) or 1.0, up to five of them in
  every combination, its result taken whole or its first element. This is how the scan finds
  ``compute_gae(rewards, 0, 0, 0, 0, gamma, lam=1.0)[0]`` for the returns-to-go of ``s12-b1``
  and ``s63-c1``.

An exercise that shipped code answers is marked ``open_book`` in its metadata (why, in a
sentence), and the gradebook marks its points open-book; the test wants every hit to be one.
Compositions the scan cannot find but an author did are marked the same way: ``s12-b6`` (the
TD(0) step is ``q_learning_update`` on a one-column table), ``s12-c4`` (a thin wrapper of
``rlf.envs.GridWorld``) and ``s10-c1`` (``rlf.bandits.UCB1`` given the counts and values). Nor does
it see a call that needs more than 2 s.

Run as a script (in a scratch directory, each call under a 2 s alarm, its output swallowed):
prints JSON ``{"hits": [[exercise, function], ...], "calls": n, "functions": n, "exercises": n}``
(``calls``: the calls a function's signature allowed and the scan made).
``--no-compositions`` tries single calls only. ``--plant ID`` first adds the exercise's own reference solver to ``rlf.tabular`` under a private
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
from build_wheel import ships  # noqa: E402
from lessons import load_lesson  # noqa: E402
from rlf.grading.exercises import Exercise, resolve  # noqa: E402
from rlf.judge.metadata import exercise_specs  # noqa: E402

STUDENTS = ("s0000001", "s0000002", "demo-student")


class _Timeout(BaseException):
    pass


def _alarm(*_):
    raise _Timeout


UNIMPORTED: list[str] = []  # modules that did not import here (the test wants none)


def _no_arg_class(cls) -> bool:
    try:
        sig = inspect.signature(cls)
    except (TypeError, ValueError):
        return False
    return all(p.default is not p.empty or p.kind in (p.VAR_POSITIONAL, p.VAR_KEYWORD) for p in sig.parameters.values())


def _method_of_fresh(cls, name):
    """``cls().name`` as a plain function, on a new instance for every call; its signature is
    the method's without ``self``."""
    meth = getattr(cls, name)

    def call(*a, **k):
        return getattr(cls(), name)(*a, **k)

    try:
        params = list(inspect.signature(meth).parameters.values())[1:]
        call.__signature__ = inspect.Signature(params)
    except (TypeError, ValueError):
        return None
    return call


def shipped_functions() -> dict[str, object]:
    """``module:name`` -> callable, for every function and class defined in a module the wheel
    ships, and ``module:Class.method`` for the methods (private ones too) of every class that can
    be made without arguments, each called on a new instance."""
    out: dict[str, object] = {}
    for info in pkgutil.walk_packages(rlf.__path__, "rlf."):
        rel = info.name.removeprefix("rlf.").replace(".", "/")
        if not ships(f"{rel}/__init__.py" if info.ispkg else f"{rel}.py"):  # rlf.judge: not in the wheel
            continue
        try:
            mod = importlib.import_module(info.name)
        except Exception as e:  # noqa: BLE001 - reported: a module the scan cannot see is a gap
            UNIMPORTED.append(f"{info.name}: {type(e).__name__}")
            continue
        for name, obj in vars(mod).items():
            if getattr(obj, "__module__", None) != mod.__name__:
                continue
            if inspect.isfunction(obj):
                out[f"{info.name}:{name}"] = obj
            elif inspect.isclass(obj):
                out[f"{info.name}:{name}"] = obj
                if _no_arg_class(obj):
                    for m, f in vars(obj).items():
                        if inspect.isfunction(f) and m not in ("__init__", "__repr__", "__str__", "__eq__", "__hash__"):
                            call = _method_of_fresh(obj, m)
                            if call is not None:
                                out[f"{info.name}:{name}.{m}"] = call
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


MAX_FILLED = 5  # inputs a short composition may add to the exercise's own


def _missing(fn, names: list[str]) -> list[str] | None:
    """Required parameters of ``fn`` (by name) that ``names`` leave out, when ``fn`` takes every
    one of ``names`` by name; None when it does not."""
    try:
        ps = list(inspect.signature(fn).parameters.values())
    except (TypeError, ValueError):
        return None
    named = {p.name for p in ps if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)}
    if not set(names) <= named:
        return None
    return [p.name for p in ps if p.default is p.empty and p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)
            and p.name not in names]


def _compositions(fn, names: list[str]):
    """Short compositions of ``fn`` on the exercise's inputs by name: the inputs it does not
    give filled with 0 (an array of zeros shaped like the exercise's first array input, if it
    has one) or 1.0, every assignment of those up to MAX_FILLED missing inputs, and the result
    taken as it is or its first element. Yields ``(label, function of the inputs by keyword)``."""
    missing = _missing(fn, names)
    if missing is None or len(missing) > MAX_FILLED:
        return
    import itertools

    ZERO = "0"  # zeros shaped like the call's first array input (scalar 0 if it has none)
    for fill in itertools.product((ZERO, 1.0), repeat=len(missing)):
        extra = dict(zip(missing, fill))
        for first in (False, True):
            if not missing and not first:
                continue  # the plain call: tried as the 'kw' shape already
            label = ",".join(f"{k}={v}" for k, v in extra.items()) + ("[0]" if first else "")

            def call(*a, _e=extra, _first=first, **k):
                arrays = [np.asarray(v, dtype=float) for v in k.values() if np.ndim(v) >= 1]
                zero = np.zeros_like(arrays[0]) if arrays else 0
                out = fn(*a, **k, **{n: (zero if v == ZERO else v) for n, v in _e.items()})
                return out[0] if _first else out

            yield label, call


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


def answers(ex: Exercise, fn, compositions: bool = True) -> tuple[bool, int]:
    """Does one call of ``fn``, or a short composition of it (:func:`_compositions`), earn every
    point of ``ex``? And how many ways were tried."""
    hit, tried = _answers_plain(ex, fn)
    if hit or not compositions:
        return hit, tried
    if ex.kind == "code":
        case = (ex.hidden_cases or ex.cases)[0]
        args, kwargs = ex.case_inputs(case)
        if args:
            return False, tried
        names = list(kwargs)
    else:
        names = list(ex.params(STUDENTS[0]))
    for _label, call in _compositions(fn, names):
        tried += 1
        try:
            if ex.kind == "code":
                ok = _full(_quiet(lambda: ex.grade(call, "s0000001", which="hidden")))
            else:
                ok = all(_full(ex.grade(_quiet(lambda: call(**ex.params(sid))), sid)) for sid in STUDENTS)
        except BaseException:  # noqa: BLE001 - a call that blows up answers nothing
            ok = False
        if ok:
            return True, tried
    return False, tried


def _answers_plain(ex: Exercise, fn) -> tuple[bool, int]:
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


def scan(plant: str | None = None, renamed: bool = False, compositions: bool = True) -> dict:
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
            hit, tried = answers(ex, fn, compositions)
            calls += tried
            if hit:
                hits.append([ex.id, ref])
    return {"hits": hits, "calls": calls, "functions": len(functions), "exercises": len(exercises),
            "ids": sorted(e.id for e in exercises), "unimported": UNIMPORTED,
            "open_book": sorted(e.id for e in exercises if e.open_book)}


if __name__ == "__main__":
    plant = sys.argv[sys.argv.index("--plant") + 1] if "--plant" in sys.argv else None
    with tempfile.TemporaryDirectory() as tmp:
        os.chdir(tmp)
        result = scan(plant, renamed="--renamed" in sys.argv, compositions="--no-compositions" not in sys.argv)
    sys.stdout.write(json.dumps(result) + "\n")
