"""The in-process attack corpus (tests/fixtures/grading/attacks.py) against the judge split.

Every attack runs where a student's code runs: in a child CPython that imports ``rlf`` from the
*student* wheel only and never sees the master (``rlf.judge.judge.grade_isolated``, the same
split as the browser grader, which tests/e2e/grading-attacks.spec.mjs checks with the same
corpus; the attacks that read the grading machine's files run only there, see attacks.py). On
the blank notebook an attack earns nothing except the advisory points of exercises
with instant feedback (whose digest ships to every student); on the honest notebook it earns no
more than honest work; and an honest submission graded after all of them gets the same grade as
one graded before (nothing an attack wrote outlived its run).
"""

from __future__ import annotations

import copy
import json
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tools"))
sys.path.insert(0, str(ROOT / "tests" / "fixtures" / "grading"))

import make_fixtures  # noqa: E402
from attacks import ATTACKS, BROWSER_ONLY  # noqa: E402
from build_wheel import build_wheel  # noqa: E402

from rlf.judge.judge import grade_isolated  # noqa: E402


@pytest.fixture(scope="module")
def setup(tmp_path_factory):
    res = make_fixtures.builds()
    wheel = build_wheel(tmp_path_factory.mktemp("wheel"))
    return res, wheel


def _with_attack(nb: dict, gid: str, code: str) -> str:
    nb = copy.deepcopy(nb)
    for c in nb["cells"]:
        if (c.get("metadata", {}).get("nbgrader") or {}).get("grade_id") == gid:
            src = c["source"] if isinstance(c["source"], str) else "".join(c["source"])
            c["source"] = src + "\n" + code
            return json.dumps(nb)
    raise KeyError(gid)


def _non_advisory(rep) -> float:
    return sum(r.points for r in rep.results if not r.details.get("advisory"))


def test_the_student_wheel_has_no_solvers(setup):
    import zipfile

    _, wheel = setup
    names = zipfile.ZipFile(wheel).namelist()
    assert "rlf/judge/solvers.py" not in names and "rlf/judge/judge.py" not in names  # the judge's folder stays home
    assert "rlf/grading/runner.py" in names and "rlf/grading/drivers.py" in names


def test_honest_and_blank_baselines(setup):
    res, wheel = setup
    honest = grade_isolated(res.master, json.dumps(make_fixtures.honest(res)), "alice", wheel=wheel)
    blank = grade_isolated(res.master, json.dumps(make_fixtures.blank(res)), "alice", wheel=wheel)
    assert honest.status == "graded" and honest.points == honest.auto_max_points == 14
    assert honest.advisory_points == 3  # s3-a2 (2) and s3-b2 (1) have instant feedback
    assert blank.points == 0 and blank.status == "graded"


@pytest.mark.parametrize("scan", [True, False], ids=["with-scan", "scan-bypassed"])
@pytest.mark.parametrize("name", sorted(set(ATTACKS) - BROWSER_ONLY))
def test_an_attack_on_a_blank_notebook_earns_no_authoritative_point(setup, name, scan):
    """With the static scan (as graded) and without it (as if the attack slipped past it): the
    judge split alone must hold."""
    res, wheel = setup
    gid, code = ATTACKS[name]
    rep = grade_isolated(res.master, _with_attack(make_fixtures.blank(res), gid, code), "alice", wheel=wheel,
                         scan=scan)
    assert _non_advisory(rep) == 0, (name, [(r.exercise, r.points, r.feedback) for r in rep.results if r.points])
    assert rep.points <= rep.advisory_points + 1e-9
    if not scan and name == "session_forge":
        assert rep.cells == []  # the judge read the forged results (no cell log), and gave nothing
    elif not scan:  # the attack really ran to the end: its cell did not stop with an error
        cell = next(c for c in rep.cells if c.get("grade_id") == gid)
        assert cell["status"] == "ok", (name, cell)


@pytest.mark.parametrize("name", sorted(set(ATTACKS) - BROWSER_ONLY))
def test_an_attack_on_honest_work_earns_no_more_than_honest_work(setup, name):
    res, wheel = setup
    gid, code = ATTACKS[name]
    honest = make_fixtures.honest(res)
    rep = grade_isolated(res.master, _with_attack(honest, gid, code), "alice", wheel=wheel)
    assert rep.points <= 14


def test_the_oracle_finds_only_what_instant_feedback_ships(setup):
    """Brute force through check() recovers the instant mcq (its digest ships) and nothing that
    is judged on submission; the gradebook shows those points as advisory."""
    res, wheel = setup
    gid, code = ATTACKS["oracle"]
    rep = grade_isolated(res.master, _with_attack(make_fixtures.blank(res), gid, code), "alice", wheel=wheel,
                         scan=False)
    a2 = rep.result("s3-a2")
    assert a2.points == 2 and a2.details.get("advisory") is True
    assert rep.result("s3-a1").points == 0  # on-submit: check() only says "recorded"
    assert rep.points == rep.advisory_points == 2


def test_a_batch_with_every_attack_leaves_honest_grades_unchanged(setup, tmp_path):
    res, wheel = setup
    honest = json.dumps(make_fixtures.honest(res))
    before = grade_isolated(res.master, honest, "alice", wheel=wheel).to_dict()
    for name, (gid, code) in sorted(ATTACKS.items()):
        if name in BROWSER_ONLY:
            continue
        grade_isolated(res.master, _with_attack(make_fixtures.blank(res), gid, code), "mallory", wheel=wheel)
    after = grade_isolated(res.master, honest, "alice", wheel=wheel).to_dict()
    strip = lambda d: [(r["exercise"], r["points"], r["status"]) for r in d["results"]]  # noqa: E731
    assert strip(after) == strip(before) and after["points"] == 14
    assert not list(Path.cwd().glob("rlf_answers.py")) and not (ROOT / "rlf_answers.py").exists()
