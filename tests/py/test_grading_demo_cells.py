"""Demo cells: a lesson's cells tagged ``demo`` are not replayed by the grader, unless the
submission needs them (rlf.judge.replay).

Both sides each time: the reference earns full marks with the demo left out (and the demo's
code provably did not run), and a submission that uses what a demo computes, changes, or reaches
the namespace dynamically gets the demo replayed and is graded on it. A student cannot make the
grader leave out anything the master does not tag.
"""

import json

import jupytext
import pytest

from rlf.judge.assign import assign_all
from rlf.judge.buildcheck import demo_problems
from rlf.judge.judge import grade_submission
from rlf.judge.metadata import validate_notebook
from rlf.judge.plan import plan_submission

HEADER = """---
jupytext:
  text_representation: {extension: .md, format_name: myst}
kernelspec: {display_name: Python, language: python, name: python}
rlf: {lesson: s98, title: "Demo cells", section: "98"}
---
"""

SETUP = """
```{code-cell} ipython3
---
nbgrader: {grade_id: s98-setup, locked: true, solution: false, grade: false, schema_version: 3}
---
from rlf.grading import check, set_student
log = []
```

```{code-cell} ipython3
---
nbgrader: {grade_id: s98-id, solution: true, grade: false, schema_version: 3}
rlf: {kind: identity}
---
# BEGIN SOLUTION
set_student("demo-student")
# END SOLUTION
```
"""

# A demo that would fail the grade if it ran: it raises, after binding a value and changing `log`.
DEMO = """
```{code-cell} ipython3
:tags: [demo]

curve = [1.0, 2.0, 4.0]
log.append("demo ran")
raise RuntimeError("the demo ran")
```
"""

ANSWER = """
```{code-cell} ipython3
---
nbgrader: {grade_id: s98-b1, solution: true, grade: true, points: 2, schema_version: 3}
rlf: {kind: numeric, answer: 0.5}
---
# BEGIN SOLUTION
ans_b1 = 0.5
# END SOLUTION
check("s98-b1", ans_b1)
```
"""


def build(text):
    nb = json.loads(jupytext.writes(jupytext.reads(HEADER + text, fmt="md:myst"), fmt="ipynb"))
    return nb, assign_all(nb, name="98-demo.md")


@pytest.fixture(scope="module")
def lesson():
    return build(SETUP + DEMO + ANSWER)


def with_answer(result, source):
    nb = json.loads(json.dumps(result.student))
    cell = next(c for c in nb["cells"] if (c.get("metadata", {}).get("nbgrader") or {}).get("grade_id") == "s98-b1")
    cell["source"] = source
    return nb


def grade(result, nb):
    return grade_submission(json.loads(json.dumps(result.master)), json.dumps(nb), "alice")


def demo_record(rep):
    return next(c for c in rep.cells if c["role"] in ("demo", "context"))


def test_the_master_tags_the_demo_and_the_reference_earns_full_marks_without_running_it(lesson):
    _, result = lesson
    assert [c.get("demo", False) for c in result.master["cells"] if c["role"] == "context"] == [True]
    rep = grade(result, result.instructor)
    assert rep.points == rep.max_points == 2, rep.text()
    assert demo_record(rep)["status"] == "not-replayed"  # its RuntimeError never happened
    assert "demo-cells-not-replayed" in rep.verdict_codes()
    assert not any(v.severity in ("error", "tamper") for v in rep.verdicts)


def test_without_the_tag_the_same_cell_runs_and_its_error_is_reported():
    _, result = build(SETUP + DEMO.replace(":tags: [demo]\n", "") + ANSWER)
    rep = grade(result, result.instructor)
    rec = demo_record(rep)
    assert rec["status"] == "error" and rec["error"] == "RuntimeError"
    assert "demo-cells-not-replayed" not in rep.verdict_codes()


@pytest.mark.parametrize("source, why", [
    ("ans_b1 = curve[0] / 2", "reads what the demo binds"),
    ("ans_b1 = 0.5 if log else 0.0", "reads an object the demo changes"),
    ("def half(xs):\n    return xs[0] / 2\nans_b1 = half(curve)", "passes it on"),
    ("ans_b1 = globals()['curve'][0] / 2", "reaches the namespace by name"),
    ("import sys\nans_b1 = 0.5", "imports sys"),
    ("ans_b1 = (lambda: 0.5).__globals__ and 0.5", "walks to a namespace"),
    ("import IPython\nans_b1 = 0.5 if IPython.get_ipython() else 0.5", "asks IPython for its namespace"),
])
def test_a_submission_that_needs_the_demo_gets_it_replayed(lesson, source, why):
    _, result = lesson
    rep = grade(result, with_answer(result, source + '\ncheck("s98-b1", ans_b1)'))
    rec = demo_record(rep)
    assert rec["status"] == "error" and rec["error"] == "RuntimeError", why  # the demo ran
    assert "demo-cells-not-replayed" not in rep.verdict_codes(), why


def test_a_demo_the_answer_uses_is_replayed_and_graded_on_its_values():
    demo_ok = DEMO.replace('raise RuntimeError("the demo ran")\n', "")
    _, result = build(SETUP + demo_ok + ANSWER)
    # curve[1] / 4 == 0.5 only if the demo ran; otherwise a NameError and no points
    rep = grade(result, with_answer(result, 'ans_b1 = curve[1] / 4\ncheck("s98-b1", ans_b1)'))
    assert rep.points == 2, rep.text()
    assert demo_record(rep)["status"] == "ok"
    # an honest literal answer leaves the demo out and earns the same
    assert grade(result, with_answer(result, 'ans_b1 = 0.5\ncheck("s98-b1", ans_b1)')).points == 2


def test_the_submission_cannot_tag_or_untag_cells(lesson):
    _, result = lesson
    nb = json.loads(json.dumps(result.instructor))
    for c in nb["cells"]:
        tags = c.setdefault("metadata", {}).setdefault("tags", [])
        if "demo" in tags:
            tags.remove("demo")  # untagging its own copy does not make the grader run the demo
        elif c["cell_type"] == "code":
            tags.append("demo")  # tagging the setup cell does not make the grader skip it
    rep = grade(result, nb)
    assert rep.points == 2, rep.text()
    statuses = {c.get("grade_id") or c["role"]: c["status"] for c in rep.cells}
    assert statuses["demo"] == "not-replayed"
    assert statuses["s98-setup"] == "ok"


def test_only_plain_code_cells_can_be_tagged_demo():
    nb, _ = build(SETUP + DEMO + ANSWER)
    answer = next(c for c in nb["cells"] if (c["metadata"].get("nbgrader") or {}).get("grade_id") == "s98-b1")
    answer["metadata"]["tags"] = ["demo"]
    text = [p.message for p in validate_notebook(nb, name="98-demo.md")]
    assert any("only a plain code cell" in m and "'demo'" in m for m in text), text
    nb["cells"].append({"cell_type": "markdown", "metadata": {"tags": ["demo"]}, "source": "words", "id": "md-demo"})
    answer["metadata"].pop("tags")
    assert [p.message for p in validate_notebook(nb, name="98-demo.md")][-1].startswith("only a plain code cell")


def test_the_build_rejects_a_demo_tag_that_a_later_lesson_cell_needs():
    later = """
```{code-cell} ipython3
print("the last value:", curve[-1])
```
"""
    nb, result = build(SETUP + DEMO + later + ANSWER)
    problems = demo_problems(result, nb, name="98-demo.md")
    assert len(problems) == 1
    assert "tagged demo, but grading replays it" in problems[0].message and "reads curve" in problems[0].message
    nb, result = build(SETUP + DEMO + ANSWER)
    assert demo_problems(result, nb, name="98-demo.md") == []


@pytest.mark.parametrize("lesson_id", ["04e-policy-gradients", "04f-ppo-rlhf", "04g-exploration",
                                       "06b-dqn-cartpole", "12-exercises"])
def test_the_lessons_long_demos_are_left_out_for_the_reference_and_the_blank_version(lesson_id):
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    master = json.loads((root / "build" / "grader" / f"{lesson_id}.master.json").read_text())
    tagged = sum(bool(c.get("demo")) for c in master["cells"])
    assert tagged >= 1
    for path in (root / "build" / "instructor" / f"{lesson_id}.ipynb", root / "dist" / "lite" / "files" / "lessons" / f"{lesson_id}.ipynb"):
        plan = plan_submission(master, path.read_text(), "alice")
        assert sum(c["role"] == "demo" for c in plan["cells"]) == tagged, path
