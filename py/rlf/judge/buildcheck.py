"""Build-time checks: every reference solution earns full marks against its own key, and the
untouched student version earns nothing.

The instructor build (solutions in place) is graded in CPython by the same code as students'
submissions (:func:`rlf.judge.judge.grade_submission`), under a student id that is not
the author's, so a solution that hard-codes one student's letters or numbers fails too. Every
auto-graded item (mcq, numeric, array, code, test cells) must earn its full points; rubric
items are for a human and are skipped.

To take seconds rather than the minutes a full run of the lessons' trainings would take, the
check first runs only the cells the graded cells depend on (:func:`needed_cells`: a backwards
liveness pass over the names each cell reads and binds). Slicing is only a shortcut: when the
sliced run falls short, the whole lesson is run before anything is reported, so a dependency
the slicer cannot see (an object changed in place by a cell that binds nothing) never fails
the build by mistake. Results are cached by the hash of the master file, the reference cells
and the ``rlf`` package sources.
"""

from __future__ import annotations

import copy
import hashlib
import json
from pathlib import Path

from .metadata import CELL_ROLES, Problem, cell_info, exercise_specs, source_text
from .replay import cell_names as _replay_names

CHECK_STUDENT = "rlf-build-check"
EXECUTED_ROLES = ("context", "locked")

__all__ = ["cell_names", "needed_cells", "demo_problems", "reference_problems", "untouched_problems", "cache_key", "CHECK_STUDENT"]


def cell_names(source: str) -> tuple[set[str], set[str]] | None:
    """``(bound, free)`` names of one cell: names it binds at module level, and names it reads
    that must come from an earlier cell (:func:`rlf.judge.replay.cell_names`). ``None`` if the
    cell does not parse.

    >>> [sorted(s) for s in cell_names("import numpy as np\\ndef f(x):\\n    return np.sum(x) + k\\ny = f(q)")]
    [['f', 'np', 'y'], ['k', 'q']]
    >>> [sorted(s) for s in cell_names("x = x + 1")]
    [['x'], ['x']]
    """
    names = _replay_names(source)
    return (set(names.binds), set(names.free)) if names.parsed else None


def needed_cells(sources: list[str], roots: set[int]) -> set[int]:
    """Indices of the cells that the ``roots`` need, found by a backwards liveness pass.

    >>> sorted(needed_cells(["a = 1", "b = 2", "slow = train()", "c = a + 1", "print(c)"], {4}))
    [0, 3, 4]
    """
    keep, need = set(), set()
    for k in range(len(sources) - 1, -1, -1):
        names = cell_names(sources[k])
        if names is None:  # cannot tell: keep it, and it hides nothing it might define
            keep.add(k)
            continue
        bound, free = names
        if k in roots or bound & need:
            keep.add(k)
            need = (need - bound) | free
    return keep


def _rlf_sources_hash() -> str:
    h = hashlib.sha256()
    root = Path(__file__).resolve().parent.parent
    for p in sorted(root.rglob("*.py")):
        h.update(p.relative_to(root).as_posix().encode() + b"\0" + p.read_bytes())
    return h.hexdigest()


def _sliced_master(master: dict, instructor: dict) -> dict:
    """A copy of the master that runs only the context/locked cells the graded cells need."""
    inst = {c["id"]: source_text(c) for c in instructor["cells"]}
    cells = master["cells"]
    runnable = [k for k, c in enumerate(cells) if c["cell_type"] == "code"]
    sources, roots = [], set()
    for j, k in enumerate(runnable):
        c = cells[k]
        if CELL_ROLES[c["role"]].grader == "skip":
            sources.append("")  # the student's own checks: not graded, so not needed
            continue
        if c["role"] in ("answer", "identity"):
            sources.append(inst.get(c["id"], c["source"]))
        else:
            sources.append(c["source"])
        if c["role"] not in EXECUTED_ROLES:
            roots.add(j)
    keep = needed_cells(sources, roots)
    out = copy.deepcopy(master)
    for j, k in enumerate(runnable):
        if j not in keep and out["cells"][k]["role"] in EXECUTED_ROLES:
            out["cells"][k]["source"] = ""
    return out


def _shortfalls(report) -> list:
    return [r for r in report.results if r.kind != "rubric" and r.points < r.max_points - 1e-9]


def _source_index(nb: dict) -> dict[str, int]:
    """grade id -> 1-based cell index in the lesson source."""
    return {cell_info(c)["grade_id"]: i + 1 for i, c in enumerate(nb["cells"]) if cell_info(c)["grade_id"]}


def cache_key(result, name: str, student: str = CHECK_STUDENT) -> str:
    """What a passing check depends on: the master, the reference cells, the id, ``rlf``."""
    return hashlib.sha256(json.dumps([name, result.master, [source_text(c) for c in result.instructor["cells"]],
                                      student, _rlf_sources_hash()], sort_keys=True).encode()).hexdigest()


def load_cache(cache: Path | None) -> dict:
    if cache is None or not cache.exists():
        return {}
    try:
        return json.loads(cache.read_text())
    except (OSError, ValueError):
        return {}


def save_cache(cache: Path | None, seen: dict) -> None:
    if cache is not None:
        cache.parent.mkdir(parents=True, exist_ok=True)
        cache.write_text(json.dumps(seen, indent=1, sort_keys=True) + "\n")


def _check(result, source_nb: dict, submission: dict, *, name: str, entry: str, cache: Path | None,
           student: str, flawed, describe, verdicts: bool) -> list[Problem]:
    """Grade ``submission`` against ``result``'s master, sliced first; the whole lesson decides
    when the sliced run shows a flaw (``flawed(report)``: the results at fault). One Problem per
    flawed result (``describe(r)``), and per error verdict when ``verdicts``. A pass is cached
    under ``entry``."""
    from .judge import grade_submission

    seen = load_cache(cache)
    key = cache_key(result, entry, student) if cache is not None else None
    if key is not None and seen.get(entry) == key:
        return []
    bad_verdict = lambda rep: verdicts and any(v.severity in ("error", "tamper") for v in rep.verdicts)  # noqa: E731
    text = json.dumps(submission)
    report = grade_submission(_sliced_master(result.master, result.instructor), text, student)
    if flawed(report) or bad_verdict(report):
        report = grade_submission(result.master, text, student)  # the whole lesson decides
    where = _source_index(source_nb)
    specs = {spec["id"]: i + 1 for i, spec in exercise_specs(source_nb)}
    problems = []
    if verdicts:
        for v in report.verdicts:
            if v.severity in ("error", "tamper"):
                gid = getattr(v, "grade_id", None)
                problems.append(Problem(name, where.get(gid), gid, f"grading the reference solution: {v.text()}"))
    for r in flawed(report):
        gid = r.grade_id or r.exercise
        problems.append(Problem(name, where.get(gid) or specs.get(r.exercise), gid, describe(r)))
    if not problems and key is not None:
        seen[entry] = key
        save_cache(cache, seen)
    return problems


def reference_problems(result, source_nb: dict, *, name: str = "<notebook>", cache: Path | None = None,
                       student: str = CHECK_STUDENT) -> list[Problem]:
    """Grade ``result`` (an :class:`rlf.judge.assign.AssignResult`)'s instructor build against
    its master; one :class:`Problem` per auto-graded item short of full marks (or per error
    verdict). Empty when every reference earns its points. With ``cache``, a lesson that passed
    with the same :func:`cache_key` is not graded again."""
    def describe(r):
        return (f"the reference earns {r.points:g} of {r.max_points:g} points "
                f"({r.status}: {'; '.join(r.feedback)[:300]}); fix the solution or the key")

    return demo_problems(result, source_nb, name=name) + _check(
        result, source_nb, result.instructor, name=name, entry=name, cache=cache, student=student,
        flawed=_shortfalls, describe=describe, verdicts=True)


def demo_problems(result, source_nb: dict, *, name: str = "<notebook>", student: str = CHECK_STUDENT) -> list[Problem]:
    """One :class:`Problem` per cell tagged ``demo`` that grading the reference would replay all
    the same (a later cell reads what it binds or changes): the tag would only mislead. Whether
    the reference still earns full marks with the demo cells left out is the grading check's."""
    from .plan import plan_demo_decisions, plan_submission

    plan = plan_submission(result.master, json.dumps(result.instructor), student)
    why = {plan["cells"][k]["master_index"]: reason
           for k, reason in plan_demo_decisions(plan["cells"], result.master).items() if reason}
    ids = {c["id"]: i + 1 for i, c in enumerate(source_nb["cells"])}
    problems = []
    for mi, c in enumerate(result.master["cells"]):
        if mi in why:
            problems.append(Problem(name, ids.get(c["id"]), None,
                                    f"this cell is tagged demo, but grading replays it: {why[mi]}; take the tag "
                                    "off, or tag the cells that use it too"))
    return problems


def _earned(report) -> list:
    return [r for r in report.results if r.kind != "rubric" and r.points > 1e-9]


def untouched_problems(result, source_nb: dict, *, name: str = "<notebook>", cache: Path | None = None,
                       student: str = CHECK_STUDENT) -> list[Problem]:
    """Grade ``result``'s student build as handed in untouched; one :class:`Problem` per
    auto-graded item that earns points for no work (a tests cell that never calls the student's
    function, a key equal to the placeholder, ...). Empty when everything scores zero. The same
    shortcut as :func:`reference_problems` (slicing can only lose points, never add them)."""
    def describe(r):
        return (f"the untouched student version earns {r.points:g} of {r.max_points:g} points "
                f"({r.status}): a placeholder must not pass; make the check fail on it")

    return _check(result, source_nb, result.student, name=name, entry=f"untouched:{name}", cache=cache,
                  student=student, flawed=_earned, describe=describe, verdicts=False)
