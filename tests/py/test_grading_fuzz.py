"""Property-based fuzzing of the trusted side (issue 30): the wire, the judge and the gradebook.

Hypothesis generates what a hostile run, notebook or batch could hand over (any JSON, lone
controls, huge and non-finite numbers, deep nesting, tagged arrays that lie about their shape,
mutated copies of an honest run and an honest notebook) and each property says what must always
hold: the wire raises nothing but WireError, the judge and the judge server always answer with a
valid report of at most honest points, and every gradebook file is written, parses back, holds no
raw control character and no cell a spreadsheet would run.

Bounded and reproducible: ``derandomize=True`` (the same examples on every run and machine),
a fixed ``max_examples`` per property, no example database, no deadline (a loaded CI machine
must not turn a slow example into a failure). All of it adds well under 30 s to pytest.
"""

from __future__ import annotations

import copy
import csv
import functools
import io
import json
import math
import re
import sys
import tempfile
from pathlib import Path

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests" / "fixtures" / "grading"))
sys.path.insert(0, str(ROOT / "tools"))

import gradebook as GB  # noqa: E402  (tools/gradebook.py)
import make_fixtures  # noqa: E402

from rlf.grading.runner import Session  # noqa: E402
from rlf.judge.plan import plan_submission  # noqa: E402
from rlf.judge.gradebook import advisory_csv, flag_ids, gradebook_rows, lms_csv, to_csv, write_json  # noqa: E402
from rlf.judge.judge import judge, serve  # noqa: E402
from rlf.judge.marks import write_manual_exports  # noqa: E402
from rlf.grading.results import CheckResult, GradeReport, Verdict, validate_report  # noqa: E402
from rlf.grading.wire import Limits, WireError, decode, encode  # noqa: E402


def fuzz(n: int):
    return settings(max_examples=n, deadline=None, derandomize=True, database=None, print_blob=True,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                           HealthCheck.filter_too_much])


#: what no output file may hold raw: C0 but line breaks, DEL, C1, and the format characters
RAW = re.compile("[\x00-\x09\x0b-\x1f\x7f-\x9f\u061c\u200b-\u200f\u2028-\u202e\u2066-\u2069\ufeff]")

# text with the characters an attacker reaches for: controls, escapes, bidi, separators, quotes
HOSTILE = "\x00\x07\x08\t\n\r\x1b\x7f\x85\x9b\u200b\u200d\u202e\u2028\u2066\ufeff=+-@'\",|\\[]{}~ßẞıΣς"
texts = st.text(alphabet=st.characters(codec="utf-8") | st.sampled_from(list(HOSTILE)), max_size=40)

scalars = (st.none() | st.booleans() | st.integers(min_value=-(10 ** 30), max_value=10 ** 30)
           | st.sampled_from([10 ** 400, -(10 ** 400), 2 ** 63, -(2 ** 63) - 1])
           | st.floats(allow_nan=True, allow_infinity=True) | texts)


def tagged(children):
    """Arrays as the wire tags them, often lying: another kind, a shape the data does not fit."""
    return st.fixed_dictionaries({
        "__nd__": st.sampled_from(["b1", "i8", "f8", "c16", "O", ""]),
        "shape": st.lists(st.integers(min_value=-2, max_value=6), max_size=3) | children,
        "data": st.lists(scalars, max_size=12) | children,
    })


json_values = st.recursive(
    scalars,
    lambda c: st.lists(c, max_size=5) | st.dictionaries(texts, c, max_size=5) | tagged(c)
    | st.dictionaries(st.sampled_from(["__nd__", "__class__", "__reduce__", "shape", "data"]), c, max_size=3),
    max_leaves=25)


def deep(n: int, leaf="0") -> str:
    return "[" * n + leaf + "]" * n


# ======================================================================== the wire
@fuzz(300)
@given(json_values)
def test_decoding_any_json_gives_plain_data_or_a_wire_error(value):
    try:
        text = json.dumps(value, allow_nan=True)
    except (ValueError, RecursionError):
        return
    try:
        back = decode(text, Limits(depth=12, items=5000, text=1000))
    except WireError:
        return
    encode(back)  # what came back is plain data again


@fuzz(200)
@given(st.text(max_size=60) | st.sampled_from([deep(5000), deep(30), "9" * 5000, '{"__nd__": "f8"}', "[1e999]"]),
       st.integers(min_value=0, max_value=60), st.text(max_size=5))
def test_decoding_any_text_or_a_cut_and_spliced_encoding_raises_only_wire_errors(text, at, splice):
    honest = encode({"q": np.arange(6.0).reshape(2, 3), "v": [1, "x", None, True], "d": {"a": 1.5}})
    for candidate in (text, honest[:at] + splice + honest[at:], honest.replace("6", splice or "-1")):
        try:
            decode(candidate)
        except WireError:
            pass


plain = st.recursive(st.none() | st.booleans() | st.integers(min_value=-(2 ** 62), max_value=2 ** 62)
                     | st.floats(allow_nan=False) | texts,
                     lambda c: st.lists(c, max_size=4) | st.dictionaries(
                         texts.filter(lambda k: not (k.startswith("__") and k.endswith("__"))), c, max_size=4),
                     max_leaves=15)
arrays = st.builds(lambda kind, shape, seed: np.asarray(np.random.default_rng(seed).normal(size=shape) * 7).astype(kind),
                   st.sampled_from([np.float64, np.int64, np.bool_]),
                   st.lists(st.integers(min_value=0, max_value=4), max_size=3).map(tuple),
                   st.integers(min_value=0, max_value=10 ** 6))


@fuzz(200)
@given(plain, arrays)
def test_plain_data_and_numeric_arrays_cross_the_wire_unchanged(value, arr):
    back = decode(encode({"v": value, "a": arr}))
    assert back["v"] == value
    assert back["a"].shape == arr.shape and np.array_equal(back["a"], arr)


# ======================================================================== the judge
@functools.lru_cache(maxsize=1)
def _lesson():
    res = make_fixtures.builds()
    honest_nb = make_fixtures.honest(res)
    plan = plan_submission(res.master, json.dumps(honest_nb), "alice")
    s = Session(plan)
    s.run_all()
    return res, honest_nb, plan, json.loads(s.results_json())


def _paths(x, prefix=()):
    """Every place in a JSON-like value (for choosing one to replace)."""
    yield prefix
    if isinstance(x, dict):
        for k, v in x.items():
            yield from _paths(v, prefix + (k,))
    elif isinstance(x, list):
        for i, v in enumerate(x[:20]):
            yield from _paths(v, prefix + (i,))


#: keys where a crafted value does the most: the grader reads them (half the mutations go there)
HOT = {"points", "grade_id", "source", "cell_type", "metadata", "nbgrader", "solution", "grade", "locked", "rlf",
       "kind", "id", "cells", "k", "status", "records", "out", "answers", "calls", "verdicts", "severity"}


def _mutate(data, obj, n_max=4):
    """``obj`` with up to n_max places replaced by generated values, or removed."""
    obj = copy.deepcopy(obj)
    for _ in range(data.draw(st.integers(min_value=1, max_value=n_max))):
        paths = [p for p in _paths(obj) if p]
        if not paths:
            break
        hot = [p for p in paths if p[-1] in HOT]
        path = data.draw(st.sampled_from(hot if hot and data.draw(st.booleans()) else paths))
        parent = obj
        for k in path[:-1]:
            parent = parent[k]
        if data.draw(st.integers(min_value=0, max_value=5)) == 0:
            del parent[path[-1]]
        else:
            parent[path[-1]] = data.draw(json_values)
    return obj


def _valid(rep, ceiling):
    d = rep.to_dict()
    json.dumps(d, allow_nan=False)  # what the judge server writes
    assert validate_report(d) == [], validate_report(d)
    assert 0 <= rep.points <= ceiling + 1e-9
    assert all(r.points <= r.max_points + 1e-9 for r in rep.results)
    return d


@fuzz(150)
@given(st.data())
def test_the_judge_gives_any_mutated_run_a_valid_report_and_no_more_than_honest_points(data):
    res, _, plan, run = _lesson()
    forged = _mutate(data, run, n_max=5)
    text = data.draw(st.sampled_from(["dumps", "raw"]))
    skip = data.draw(st.dictionaries(st.integers(min_value=-3, max_value=40).map(str), texts, max_size=3))
    snaps = data.draw(st.none() | st.lists(texts | st.just(json.dumps({"builtins.abs": 1})), min_size=2, max_size=2))
    try:
        payload = json.dumps(forged, allow_nan=True) if text == "dumps" else forged
    except (ValueError, RecursionError):
        payload = forged
    rep = judge(res.master, plan, payload, skip=skip, snapshots=snaps)
    _valid(rep, 14)  # 14: the honest run's points (16, 2 of them a rubric a person marks)


@fuzz(80)
@given(st.data())
def test_the_judge_server_answers_any_mutated_notebook_with_that_submissions_report(data):
    """plan and judge requests for a mutated honest notebook (metadata, sources, cell types,
    points of any size): the server never answers with an error, and the report is valid."""
    res, honest_nb, _, run = _lesson()
    nb = _mutate(data, honest_nb, n_max=3)
    cells = nb.get("cells") if isinstance(nb.get("cells"), list) else []
    graded = [c for c in cells if isinstance(c, dict) and isinstance(c.get("metadata"), dict)
              and isinstance(c["metadata"].get("nbgrader"), dict)]
    for _ in range(data.draw(st.integers(min_value=0, max_value=2)) if graded else 0):  # the grading metadata
        cell = data.draw(st.sampled_from(graded))
        key = data.draw(st.sampled_from(["points", "points", "points", "grade", "solution", "locked", "grade_id"]))
        odd = st.sampled_from([10 ** 400, -(10 ** 400), 10 ** 309, -(2 ** 1100), float("inf"), float("nan"), "1",
                               None, [], True])
        cell["metadata"]["nbgrader"][key] = data.draw(odd if data.draw(st.booleans()) else json_values)
    student = data.draw(texts)
    with tempfile.TemporaryDirectory() as d:
        (Path(d) / "s3.master.json").write_text(json.dumps(res.master))
        try:
            sub = json.dumps(nb, allow_nan=True)
        except (ValueError, RecursionError):
            sub = "{"
        reqs = [{"id": 1, "op": "plan", "lesson": "s3", "submission": sub, "student": student},
                {"id": 2, "op": "judge", "lesson": "s3", "submission": sub, "student": student,
                 "run": json.dumps(run)}]
        out = io.StringIO()
        serve(d, io.StringIO("".join(json.dumps(r) + "\n" for r in reqs)), out)
    answers = [json.loads(line) for line in out.getvalue().splitlines()]
    assert [a["id"] for a in answers] == [1, 2] and not [a for a in answers if "error" in a], answers
    rep = GradeReport.from_dict(answers[1]["report"])
    _valid(rep, 14)


# ======================================================================== the gradebook
def _result(i):
    return st.builds(
        lambda kind, max_points, frac, status, feedback, advisory, response: CheckResult(
            f"s3-b{i}", kind, round(max_points * frac, 3), max_points, status, feedback,
            details={"advisory": advisory, **({"response": response} if kind == "rubric" else {})}),
        st.sampled_from(["numeric", "mcq", "rubric", "code"]),
        st.floats(min_value=0, max_value=1e6), st.floats(min_value=0, max_value=1),
        st.sampled_from(["correct", "partial", "incorrect", "error", "manual", "tampered"]),
        st.lists(texts, max_size=3), st.booleans(), texts)


verdicts = st.builds(Verdict, texts, st.sampled_from(["info", "warning", "error", "tamper"]), texts,
                     st.none() | st.integers(min_value=0, max_value=99), st.none() | texts,
                     st.sampled_from([None, "submission"]))
reports = st.builds(
    lambda student, lesson, results, vs, status: GradeReport(lesson, student, results, vs, status=status),
    st.sampled_from(["ross", "roß", "ROSS", "alice", "", " ", "a.b@uni-x", "x" * 300]) | texts,
    st.sampled_from(["s3", "s12", "=s3", "lab (11)"]),
    st.tuples(*[_result(i) for i in range(3)]).map(list) | st.just([]),
    st.lists(verdicts, max_size=3),
    st.sampled_from(["graded", "rejected", "tampered"]))


def _csv_ok(text, name):
    rows = list(csv.reader(io.StringIO(text)))
    for row in rows:
        for cell in row:
            assert cell[:1] not in ("=", "+", "-", "@", "\t", "\r"), (name, cell)
    assert not RAW.search(text), (name, RAW.search(text))
    return rows


@fuzz(80)
@given(st.lists(reports, min_size=1, max_size=5))
def test_every_gradebook_file_is_written_parses_back_and_holds_no_raw_control_or_formula(reps):
    reps = flag_ids(reps, [f"f{i}.ipynb" for i in range(len(reps))])
    n_rows = sum(max(1, len(r.results)) for r in reps)
    assert len(_csv_ok(to_csv(gradebook_rows(reps)), "gradebook.csv")) == n_rows + 1
    for points in ("authoritative", "all"):
        for shape in ("canvas", "moodle"):
            rows = _csv_ok(lms_csv(reps, shape, points), shape)
            if shape == "canvas":  # no title Canvas would read as "title (assignment id)"
                assert not [t for t in rows[0][5:] if re.match(r"\A(.*)\s\((\d+)\)\Z", t, re.S)], rows[0]
    _csv_ok(advisory_csv(reps), "advisory")
    with tempfile.TemporaryDirectory() as d:
        out = Path(d)
        write_json(reps, out / "gradebook.json")
        text = (out / "gradebook.json").read_text(encoding="utf-8")
        assert not RAW.search(text.replace("\n", ""))
        back = json.loads(text)
        assert [r["student"] for r in back["rows"]] == [r["student"] for r in gradebook_rows(reps)]
        for p in write_manual_exports(reps, out / "manual"):
            _csv_ok(p.read_text(encoding="utf-8"), p.name)
        assert GB.write_feedback([{"file": f"f{i}"} for i in range(len(reps))], reps, out / "feedback") == []
        files = sorted((out / "feedback").iterdir())
        assert len(files) == len(reps) and all(len(p.name) < 120 for p in files)
        for p in files:
            assert not RAW.search(p.read_text(encoding="utf-8")), p.name
    for rep in reps:  # what a report's text says of the submission's own run is quoted as its report
        for v in rep.verdicts:
            assert "\n" not in v.text() and (v.origin != "submission" or "the submission's run reports: " in v.text())
    assert all(math.isfinite(r.points) for r in reps)
