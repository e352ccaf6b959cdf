"""The class report's item analysis (tools/class_report.py), on a made-up class whose numbers are
known by hand: difficulty, corrected point-biserial discrimination, blanks, binned wrong answers,
rubric answers to mark, the order by attention, and students' missing lessons."""

import math
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path[:0] = [str(ROOT / "tools"), str(ROOT / "py")]
from class_report import class_stats, render_html  # noqa: E402
from rlf.grading.exercises import MultipleChoice, Numeric  # noqa: E402
from rlf.grading.results import CheckResult, GradeReport  # noqa: E402

STUDENTS = [f"s{i}" for i in range(8)]


def _class():
    """Lesson L: 'good' tracks the rest of the lesson, 'odd' is answered right by exactly the
    weakest students (negative discrimination), 'hard' almost nobody gets, 'essay' is a rubric
    two answers of which await a mark. Lesson M: only s0..s3 submitted."""
    reps = []
    for i, s in enumerate(STUDENTS):
        strong = i < 4
        results = [
            CheckResult("sL-a1", "mcq", 1.0 if strong else 0.0, 1.0, "correct" if strong else "incorrect",
                        details={} if strong else {"answer": ["the discount"]}),
            CheckResult("sL-b1", "numeric", 2.0 if strong else 0.0, 2.0, "correct" if strong else "incorrect",
                        details={"answer": 9.0} if strong else {"answer": 0.9, "mistake": "no-alpha"} if i < 7 else {"answer": 90.0}),
            CheckResult("sL-b2", "numeric", 0.0 if strong else 1.0, 1.0, "incorrect" if strong else "correct",
                        details={"answer": 1.5}),
            CheckResult("sL-b3", "numeric", 1.0 if i == 0 else 0.0, 1.0, "correct" if i == 0 else ("unanswered" if i > 4 else "incorrect")),
            CheckResult("sL-r1", "rubric", 0.0 if i >= 6 else 2.0, 2.0, "manual" if i >= 6 else "correct"),
        ]
        reps.append(GradeReport("L", s, results))
        if i < 4:
            reps.append(GradeReport("M", s, [CheckResult("sM-a1", "mcq", 1.0, 1.0, "correct")]))
    return reps


def test_difficulty_discrimination_blanks_and_wrong_answers():
    stats = class_stats(_class())
    items = {i["exercise"]: i for i in stats["items"]}
    good, odd, hard = items["sL-a1"], items["sL-b2"], items["sL-b3"]
    assert good["difficulty"] == 0.5 and odd["difficulty"] == 0.5
    assert math.isclose(hard["difficulty"], 1 / 8)
    assert good["discrimination"] > 0.8 and odd["discrimination"] < -0.8  # right by the weak students only
    assert hard["unanswered"] == 3 / 8
    # wrong numbers binned to 3 significant figures, commonest first: 0.9 three times, 90 once
    assert items["sL-b1"]["wrong_answers"] == [("0.9", 3), ("90", 1)]
    assert items["sL-b1"]["mistakes"] == [("no-alpha", 3)] and "3 students made the mistake 'no-alpha'" in items["sL-b1"]["why"]
    assert good["wrong_answers"] == [("the discount", 4)]
    assert items["sL-r1"]["to_mark"] == 2
    # rubric answers awaiting a mark come first, then the exercise whose discrimination is negative
    assert [i["exercise"] for i in stats["items"][:2]] == ["sL-r1", "sL-b2"]
    assert "check the key" in " ".join(odd["why"])
    assert stats["items"][-1]["exercise"] == "sM-a1"  # everyone right, nothing to say


def test_students_missing_lessons_and_the_score_distribution():
    stats = class_stats(_class())
    who = {s["student"]: s for s in stats["students"]}
    assert who["s5"]["missing"] == ["M"] and who["s1"]["missing"] == []
    assert who["s0"]["points"] == 1 + 2 + 0 + 1 + 2 + 1
    lesson = next(x for x in stats["lessons"] if x["lesson"] == "L")
    assert lesson["students"] == 8 and sum(lesson["histogram"]) == 8 and lesson["max_points"] == 7


def test_the_grader_records_what_was_answered_for_the_report():
    mcq = MultipleChoice("s3-a1", options=["alpha", "beta", "gamma"], answer=[0], shuffle=False)
    assert mcq.grade("B").details["answer"] == ["beta"]
    num = Numeric("s3-b1", answer=10.0)
    r = num.grade(1.0)
    assert r.points == 0 and r.details == {"answer": 1.0}  # a fixed key: no ratio
    rand = Numeric("s3-b2", generator="rlf.grading.generators:discounted_return_params",
                   solver="rlf.judge.solvers:discounted_return")
    key = rand.expected("alice")
    assert math.isclose(rand.grade(key / 10, "alice").details["ratio"], 0.1)


def test_the_page_escapes_student_text_and_labels_its_charts():
    reps = _class()
    reps.append(GradeReport("L", "<img src=x onerror=alert(1)>", [CheckResult("sL-a1", "mcq", 0, 1, "incorrect",
                                                                             details={"answer": ["</script><b>"]})]))
    page = render_html(class_stats(reps), plotly_js="/* plotly */")
    assert "<img src=x" not in page and "&lt;img src=x" in page
    assert "</script><b>" not in page
    assert 'role="img" aria-label="L: 9 students' in page
    no_charts = render_html(class_stats(reps), plotly_js=None)
    assert "The charts need Plotly" in no_charts and "<script" not in no_charts
