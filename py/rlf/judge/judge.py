"""The judge: grades what a submission's run returned, in a process that runs no student code.

Grading is split at a trust boundary, as in PrairieLearn's external grader:

1. **Plan (trusted, here).** :func:`rlf.judge.plan.plan_submission` compares the
   submission with the master file and rebuilds the lesson: locked cells from the
   release, answer cells from the student, and for each graded function the *inputs* of
   its hidden cases.  The plan holds no answer key, expected value or test.
2. **Execute (untrusted).** The browser runner (``tools/grade.mjs``) runs the plan with
   :class:`rlf.grading.runner.Session` in a fresh JupyterLite kernel, in a fresh browser
   context, and gets back plain data (``rlf.run/1``, :mod:`rlf.grading.wire`): each answer
   variable, and what each graded function returned on each case.
3. **Judge (trusted, here).** :func:`judge` validates that data and compares it with the
   master's keys; the solvers (:mod:`rlf.judge.solvers`, not in the student wheel) compute
   expected values only here.  The rules the runner used to copy (tamper zeroing, the
   kernel's volatile snapshot keys, why a cell was skipped) live here once.

Whatever the student's code does in step 2 can only change what is reported as the
student's own answer: there is nothing there to read, patch or forge into a higher grade.

The browser runner talks to this module through ``python -m rlf.judge.judge --serve
GRADER_DIR``: one JSON request per line on stdin, one JSON answer per line on stdout::

    {"id": 1, "op": "plan", "lesson": "09-gate-corner", "submission": "<ipynb text>", "student": "s1"}
    -> {"id": 1, "plan": "<rlf.plan/1 JSON text>", "n_cells": 12}
    {"id": 2, "op": "judge", "lesson": ..., "submission": ..., "student": ..., "run": "<rlf.run/1 text>",
     "skip": {"5": "time limit"}, "snapshots": ["<before>", "<after>"]}
    -> {"id": 2, "report": {<rlf.grade/1>}}

>>> from rlf.grading.wire import WireError
>>> _read_run('{"schema": "rlf.run/1", "answers": [], "calls": {}, "cells": [], "verdicts": []}')
Traceback (most recent call last):
...
rlf.grading.wire.WireError: the run's answers are not a mapping
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

from rlf.grading import guard as _guard
from rlf.grading.exercises import EXERCISE_KINDS, MISSING, Exercise
from rlf.grading.results import SEVERITIES, CheckResult, GradeReport, Verdict, clean_data
from rlf.grading.runner import Session
from rlf.grading.wire import RUN_SCHEMA, Limits, WireError, decode

from .plan import plan_submission

__all__ = ["judge", "needs_run", "grade_submission", "grade_isolated", "KERNEL_VOLATILE", "main"]

#: snapshot entries the kernel itself replaces on every execution (not tampering)
KERNEL_VOLATILE = frozenset({"builtins.input", "builtins.raw_input", "builtins.getpass", "sys.excepthook"})

SKIP_VERDICTS = {"time limit": ("cell-timeout", "exceeded its time limit"),
                 "out of memory": ("cell-memory", "ran out of memory"),
                 "the kernel died": ("cell-crash", "crashed the kernel")}

_RUN_LIMITS = Limits(depth=24, items=4_000_000, text=100_000)


def _v(code, severity, message, cell_index=None, grade_id=None):
    return Verdict(code, severity, message, cell_index, grade_id)


def _read_run(text) -> dict:
    run = decode(text, _RUN_LIMITS) if isinstance(text, str) else text
    if not isinstance(run, dict) or run.get("schema") != RUN_SCHEMA:
        raise WireError(f"not an {RUN_SCHEMA} result")
    for key, typ, what in (("answers", dict, "a mapping"), ("calls", dict, "a mapping"),
                           ("cells", list, "a list"), ("verdicts", list, "a list")):
        if not isinstance(run.get(key), typ):
            raise WireError(f"the run's {key} are not {what}")
    return run


def _run_verdicts(run) -> list[Verdict]:
    """Verdicts the untrusted side reported: believed only as far as they hurt the
    submission (a student can suppress them, and gains nothing by adding them), and marked as
    the submission's own report (``origin="submission"``): the gradebook quotes them as what
    the run said, never in the grader's voice. A tamper claim is the run's to make against
    itself, but it is not the grader's finding either."""
    out = []
    for d in run.get("verdicts", [])[:50]:
        if not isinstance(d, dict) or d.get("severity") not in SEVERITIES:
            continue
        out.append(Verdict(str(d.get("code", "runtime"))[:40], d["severity"], str(d.get("message", ""))[:300],
                           d.get("cell_index") if type(d.get("cell_index")) is int else None,
                           str(d["grade_id"])[:40] if isinstance(d.get("grade_id"), str) else None,
                           origin="submission"))
    return out


def _cell_records(run) -> dict[int, dict]:
    """The run's cell log, kept to known keys of checked types (it is the student's to forge:
    a NaN duration must not reach a report that has to be valid JSON)."""
    recs = {}
    for r in run.get("cells", [])[:5000]:
        if not (isinstance(r, dict) and type(r.get("k")) is int and 0 <= r["k"] < 10**6):
            continue
        rec = {"k": r["k"]}
        for key in ("role", "grade_id", "status", "error", "message"):
            if isinstance(r.get(key), str):
                rec[key] = r[key][:300]
        if type(r.get("line")) is int and 0 <= r["line"] < 10**7:
            rec["line"] = r["line"]
        d = r.get("duration")
        if type(d) in (int, float) and math.isfinite(d) and d >= 0:
            rec["duration"] = float(d)
        recs[r["k"]] = rec
    return recs


def _answer_error(cells: dict, a) -> str | None:
    rec = cells.get(a.get("k"))
    if rec and rec.get("status") == "error":  # the run's own words: quoted as its report
        msg = str(rec.get("message", ""))[:200]
        return (f"Your answer cell raised an error, as your notebook's run reports: {str(rec.get('error'))[:60]!r}"
                + (f" ({msg!r})" if msg else "") + ".")
    if rec and rec.get("status") == "timeout":
        return "Your answer cell did not finish in time, or ran out of memory."
    return None


def judge(master: dict, plan: dict, run, *, skip=None, snapshots=None) -> GradeReport:
    """Grade one submission from its plan and its run's results (``rlf.run/1`` text or dict).

    ``skip`` maps plan cell indices to why the runner left them out (``"time limit"``, ...);
    ``snapshots`` is the runner's own pair of integrity snapshots (JSON texts, before and
    after the student's cells), compared here."""
    verdicts = [Verdict.from_dict(v) for v in plan["verdicts"]]
    skip = {int(k): str(v) for k, v in (skip or {}).items()}
    for k, why in sorted(skip.items()):
        if 0 <= k < len(plan["cells"]):
            cell = plan["cells"][k]
            code, what = SKIP_VERDICTS.get(why, ("cell-crash", why))
            where = cell.get("submission_index")
            verdicts.append(_v(code, "error", f"this cell {what}; it was skipped and the notebook replayed without it",
                               where + 1 if isinstance(where, int) else None, cell.get("grade_id")))
    try:
        run = _read_run(run) if plan["ok"] else {"answers": {}, "calls": {}, "cells": [], "verdicts": []}
    except WireError as e:
        verdicts.append(_v("run-unreadable", "error", f"the run's results could not be read ({e}); nothing is scored"))
        run = {"answers": {}, "calls": {}, "cells": [], "verdicts": []}
    verdicts += _run_verdicts(run)
    if snapshots:
        try:
            before, after = (json.loads(s) for s in snapshots)
            changed = [k for k in _guard.diff(before, after) if k not in KERNEL_VOLATILE]
        except Exception:  # noqa: BLE001 - read in the student's kernel: anything may come back
            changed = ["the runner's snapshot could not be read"]
        if changed:
            verdicts.append(_v("runtime-tamper", "tamper", "changed by the submission (seen by the runner): "
                               + ", ".join(changed[:5])))
    cells = _cell_records(run)
    student = plan["student"]
    results: list[CheckResult] = []
    status = "graded"
    keys = master["secrets"]["keys"]
    for eid, a in plan["answers"].items():
        spec = keys.get(eid)
        if spec is None:
            continue
        ex = Exercise.from_spec(spec)
        if not _counts(type(ex), ex.points):
            continue  # an ungraded function
        if not plan["ok"]:
            status = "rejected"
            results.append(CheckResult(eid, ex.kind, 0, ex.points, "missing", ["Not graded: see the verdicts."],
                                       grade_id=a["grade_id"]))
            continue
        try:
            results.append(_grade_one(ex, eid, a, plan, run, cells, student))
        except Exception as e:  # noqa: BLE001 - whatever the data, one answer never stops a report
            results.append(CheckResult(eid, ex.kind, 0, ex.points, "error",
                                       [f"Your answer could not be judged ({type(e).__name__}); a person should look at it."],
                                       grade_id=a["grade_id"]))
            verdicts.append(_v("judge-error", "error", f"{eid}: {type(e).__name__}: {str(e)[:200]}", None, a["grade_id"]))
    report = GradeReport(lesson=plan["lesson"] or "", student=student, results=results, verdicts=verdicts,
                         release=plan.get("release"), status=status,
                         cells=[{k: r[k] for k in ("k", "role", "grade_id", "status", "error", "message", "line", "duration")
                                 if k in r} for r in cells.values()][:2000])
    if any(v.severity == "tamper" for v in verdicts):
        report.raw_points = report.points
        report.status = "tampered"
        for r in report.results:
            r.details["status_before"] = r.status
            r.points = 0.0
            r.status = "tampered"
            r.feedback = ["Not scored: the submission was flagged for review (see verdicts)."]
    return report


def _grade_one(ex, eid, a, plan, run, cells, student) -> CheckResult:
    if not a.get("available"):
        why = {"missing": "Your answer cell was not found (deleted, or its metadata was removed).",
               "retyped": "Your answer cell was changed to another cell type."}.get(a.get("reason"), "No answer.")
        return CheckResult(eid, ex.kind, 0, ex.points, "missing", [why], grade_id=a["grade_id"])
    if ex.RUN_FIELD is None:  # judged on the submitted text (rubric)
        k = a["k"]
        data = plan["cells"][k]["source"] if k is not None else ""
        if data.strip() == (a.get("release_source") or "").strip():
            data = ""  # the untouched template
    else:
        data = run[ex.RUN_FIELD].get(eid)
    res = ex.judge(data, student)
    res.grade_id = a["grade_id"]
    if ex.feedback == "instant":
        res.details["advisory"] = True  # its digest shipped to the student (rlf.judge.keys)
    if ex.open_book:
        res.details["open_book"] = ex.open_book  # shipped code answers it (AUTHORING.md)
    err = _answer_error(cells, a)
    if err and res.points == 0 and res.status in ("unanswered", "incorrect", "error"):
        res.feedback = [err[:300]] + res.feedback
        res.status = "error"
    return res


# ================================================================================ in CPython
def grade_submission(master: dict, submission, student_id: str, *, skip=()) -> GradeReport:
    """Plan, run and judge in this process (the build's reference check, tests, re-grading an
    instructor's own files).  The run goes through the same plain-data boundary as in the
    browser, but shares this interpreter: for untrusted files use :func:`grade_isolated`.

    Anything the submission patched (builtins, NumPy, rlf) is put back afterwards, so
    several submissions can be graded one after another in one process."""
    restorer = _guard.Restorer()
    try:
        plan = plan_submission(master, submission, student_id)
        s = Session(plan, skip=skip)
        if plan["ok"]:
            s.run_all()
        text = s.results_json()
    finally:
        restorer.restore()
    skips = skip if isinstance(skip, dict) else {k: "time limit" for k in skip}
    return judge(master, plan, text, skip=skips)


_CHILD = r"""
import json, sys
sys.path.insert(0, sys.argv[1])
from rlf.grading.runner import Session
plan = json.loads(sys.stdin.read())
__rlf_session__ = Session(plan)
if plan["ok"]:
    __rlf_session__.run_all()
text = __rlf_session__.results_json()
sys.__stdout__.write("\n@@rlf.run@@" + text + "\n")
sys.__stdout__.flush()
"""


def grade_isolated(master: dict, submission, student_id: str, *, wheel: str, timeout: float = 300.0,
                   scan: bool = True) -> GradeReport:
    """Like :func:`grade_submission`, but the submission runs in a child CPython (``-I``) that
    imports ``rlf`` from the *student* wheel only (no solvers), gets only the plan, and starts in
    an empty working directory: the same split as the browser grader, for tests and for
    re-grading an instructor's own files.

    It is **not** a security boundary: the child runs as this user and can read any file this
    user can (the solvers in ``py/``, a master file). Grade untrusted submissions with the
    browser runner (``npm run grade``), whose kernel has only its own drive and the site."""
    import subprocess
    import tempfile

    plan = plan_submission(master, submission, student_id, scan=scan)
    with tempfile.TemporaryDirectory(prefix="rlf-run-") as cwd:  # an empty drive of its own
        try:
            p = subprocess.run([sys.executable, "-I", "-c", _CHILD, str(Path(wheel).resolve())],
                               input=json.dumps(plan), capture_output=True, text=True, timeout=timeout, cwd=cwd)
            out = p.stdout
        except subprocess.TimeoutExpired as e:
            out = e.stdout.decode() if isinstance(e.stdout, bytes) else (e.stdout or "")
    lines = [ln for ln in out.splitlines() if ln.startswith("@@rlf.run@@")]
    text = lines[-1][len("@@rlf.run@@"):] if lines else "{}"
    return judge(master, plan, text)


# ================================================================================ the server
class _Masters:
    def __init__(self, grader_dir: Path):
        self.dir = Path(grader_dir)
        self.cache: dict[str, dict] = {}

    def get(self, lesson: str) -> dict:
        if lesson not in self.cache:
            if not isinstance(lesson, str) or "/" in lesson or "\\" in lesson or lesson.startswith("."):
                raise ValueError(f"bad lesson name {lesson!r}")
            path = self.dir / f"{lesson}.master.json"
            self.cache[lesson] = json.loads(path.read_text(encoding="utf-8"))
        return self.cache[lesson]


def _counts(kind, points) -> bool:
    """Whether an exercise of class `kind` is judged at all: all are, but an ungraded function."""
    return bool(points) or kind.RUN_FIELD != "calls"


def needs_run(master: dict, plan: dict) -> bool:
    """Whether grading this plan needs the submission to run at all: some exercise that earns
    points is judged on what the run returns. A rejected plan, or a lesson whose graded
    exercises are all judged on their text (rubrics), is judged without running a cell.

    >>> rubric = {"id": "s9-r1", "kind": "rubric", "points": 5}
    >>> needs_run({"secrets": {"keys": {"r1": rubric}}}, {"ok": True, "answers": {"r1": {}}})
    False
    >>> numeric = {"id": "s9-n1", "kind": "numeric", "points": 1, "answer": 0.5}
    >>> needs_run({"secrets": {"keys": {"r1": rubric, "n1": numeric}}}, {"ok": True, "answers": {"r1": {}, "n1": {}}})
    True
    """
    if not plan["ok"]:
        return False
    keys = master["secrets"]["keys"]
    for eid in plan["answers"]:
        spec = keys.get(eid)
        if spec is None:
            continue
        kind = EXERCISE_KINDS.get(spec.get("kind"))
        if kind is None or (kind.RUN_FIELD is not None and _counts(kind, float(spec.get("points", 1.0)))):
            return True  # (an unknown kind: the judge reports it after a run, as before)
    return False


#: the run of a submission that did not need one (:func:`needs_run`)
NOT_RUN = {"schema": RUN_SCHEMA, "answers": {}, "calls": {}, "cells": [], "verdicts": []}


def _unjudged(master: dict, plan: dict, student: str, e: BaseException) -> GradeReport:
    """The report of a submission the judge failed on: every graded exercise at 0 of its points,
    and a verdict that says so (one submission's failure is that submission's, not the batch's)."""
    results = []
    for eid, spec in (master.get("secrets") or {}).get("keys", {}).items():
        try:
            ex = Exercise.from_spec(spec)
            if _counts(type(ex), ex.points):
                results.append(CheckResult(eid, ex.kind, 0, ex.points, "error",
                                           ["Not judged: the grader failed on this submission; a person should look at it."],
                                           grade_id=spec.get("grade_id")))
        except Exception:  # noqa: BLE001, S112 - a master the judge cannot read: no rows, the verdict stands
            continue
    verdict = _v("judge-error", "error", f"the judge failed on this submission ({type(e).__name__}: {str(e)[:200]}); "
                 "nothing is scored: a person should look at it")
    return GradeReport(lesson=plan.get("lesson") or master.get("lesson") or "", student=student, results=results,
                       verdicts=[Verdict.from_dict(v) for v in plan.get("verdicts", [])] + [verdict],
                       release=master.get("release"), status="rejected")


def _answer(masters: _Masters, req: dict) -> dict:
    master = masters.get(req["lesson"])  # (a bad request or a missing master: the grader's failure)
    submission, student = clean_data(req["submission"]), clean_data(req["student"])
    if req["op"] not in ("plan", "judge"):
        raise ValueError(f"unknown op {req['op']!r}")
    # From here on, whatever the submission holds ends in an answer about it: an exception is
    # its verdict (plan_submission rejects what it cannot read; this catches the rest).
    try:
        plan = plan_submission(master, submission, student, scan=req.get("scan", True) is not False)
    except Exception as e:  # noqa: BLE001
        rep = _unjudged(master, {}, student, e)
        if req["op"] == "plan":
            return {"plan": {"ok": False, "cells": [], "verdicts": [v.to_dict() for v in rep.verdicts]},
                    "n_cells": 0, "ok": False, "needs_run": False}
        return {"report": clean_data(rep.to_dict())}
    if req["op"] == "plan":
        return {"plan": plan, "n_cells": len(plan["cells"]), "ok": plan["ok"], "needs_run": needs_run(master, plan)}
    try:
        run = req.get("run")
        if run is None and not needs_run(master, plan):
            run = NOT_RUN  # decided here, from the master: a runner cannot skip a run that counts
        rep = judge(master, plan, run or "{}", skip=req.get("skip") or {},
                    snapshots=req.get("snapshots"))
    except Exception as e:  # noqa: BLE001
        rep = _unjudged(master, plan, student, e)
    return {"report": clean_data(rep.to_dict())}


def serve(grader_dir, stdin=None, stdout=None) -> None:
    """Answer JSON-lines requests until stdin closes (see the module docstring)."""
    stdin, stdout = stdin or sys.stdin, stdout or sys.stdout
    masters = _Masters(Path(grader_dir))
    for line in stdin:
        if not line.strip():
            continue
        rid = None
        try:
            req = json.loads(line)
            rid = req.get("id")
            ans = _answer(masters, req)
        except Exception as e:  # noqa: BLE001 - one bad request must not end the batch
            ans = {"error": f"{type(e).__name__}: {str(e)[:500]}"}
        ans["id"] = rid
        try:
            line = json.dumps(ans, allow_nan=False, default=str)
        except (ValueError, TypeError, RecursionError) as e:
            line = json.dumps({"id": rid, "error": f"the answer could not be written: {type(e).__name__}: {str(e)[:200]}"})
        stdout.write(line + "\n")
        stdout.flush()


def main(argv=None) -> int:
    """``python -m rlf.judge.judge --serve GRADER_DIR`` or
    ``python -m rlf.judge.judge --master M.json --student ID NB.ipynb [--wheel W] [--out R.json]``"""
    import argparse

    ap = argparse.ArgumentParser(prog="python -m rlf.judge.judge")
    ap.add_argument("--serve", metavar="GRADER_DIR")
    ap.add_argument("submission", nargs="?")
    ap.add_argument("--master")
    ap.add_argument("--student")
    ap.add_argument("--wheel", help="run the submission in a child process from this student wheel (tests and "
                    "trusted files only: the child can read this machine's files)")
    ap.add_argument("--out")
    args = ap.parse_args(argv)
    if args.serve:
        serve(args.serve)
        return 0
    if not (args.submission and args.master and args.student):
        ap.error("give --serve DIR, or a submission with --master and --student")
    master = json.loads(Path(args.master).read_text(encoding="utf-8"))
    data = Path(args.submission).read_bytes()
    rep = (grade_isolated(master, data.decode("utf-8", "replace"), args.student, wheel=args.wheel) if args.wheel
           else grade_submission(master, data, args.student))
    if args.out:
        Path(args.out).write_text(rep.to_json() + "\n", encoding="utf-8")
    print(rep.text())
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
