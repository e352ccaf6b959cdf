"""Known mistakes (an exercise's ``mistakes:``): a wrong answer that matches one gets its message
and ``details["mistake"]``; a near miss, a right answer and a blank get nothing; the list never
ships to the student; a mistake the key would accept stops the build."""

import sys
import types
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "py"))
from rlf.grading.exercises import Exercise, MultipleChoice, Numeric  # noqa: E402

NUM = {"kind": "numeric", "id": "s43-b1", "points": 1, "answer": 0.009, "rtol": 0.01,
       "mistakes": [{"id": "no-alpha", "value": 0.09, "message": "It looks as if the step size was left out."}]}


def test_a_numeric_mistake_is_named_and_a_near_miss_is_not():
    ex = Exercise.from_spec(NUM)
    r = ex.grade(0.0901)
    assert r.points == 0 and r.details["mistake"] == "no-alpha" and r.feedback[-1].startswith("It looks as if")
    near = ex.grade(0.0915)  # 1.7 % from the mistake: outside the exercise's 1 % tolerance
    assert near.points == 0 and "mistake" not in near.details and not any("step size" in f for f in near.feedback)
    assert "mistake" not in ex.grade(0.009).details and ex.grade(None).status == "unanswered"


def test_an_mcq_mistake_is_a_wrong_option_picked():
    ex = Exercise.from_spec({"kind": "mcq", "id": "s9-a1", "points": 1, "options": ["on", "off", "model"], "answer": [1],
                             "shuffle": False, "mistakes": [{"id": "on-policy", "option": 0, "message": "The max makes it off-policy."}]})
    assert ex.grade("A").details["mistake"] == "on-policy"
    assert "mistake" not in ex.grade("C").details and ex.grade("B").points == 1


def test_a_randomised_exercise_names_a_mistake_by_rule():
    rules = types.ModuleType("rlf_test_rules")
    rules.no_discount = lambda rewards, gamma: float(sum(rewards))  # called with the student's params
    sys.modules["rlf_test_rules"] = rules
    ex = Exercise.from_spec({"kind": "numeric", "id": "s3-b2", "points": 1,
                             "generator": "rlf.grading.generators:discounted_return_params",
                             "solver": "rlf.judge.solvers:discounted_return", "rtol": 1e-3,
                             "mistakes": [{"id": "no-discount", "rule": "rlf_test_rules:no_discount", "message": "No discount?"},
                                          {"id": "broken", "rule": "rlf_test_rules:missing", "message": "never"}]})
    for sid in ("alice", "bob"):
        p = ex.params(sid)
        r = ex.grade(float(sum(p["rewards"])), sid)
        assert r.points == 0 and r.details["mistake"] == "no-discount"
        assert "mistake" not in ex.grade(float(sum(p["rewards"])) * 1.01, sid).details  # near miss
    assert "mistake" not in ex.grade(ex.expected("alice"), "alice").details


def test_the_list_stays_with_the_judge_and_bad_lists_stop_the_build():
    ex = Exercise.from_spec(NUM)
    assert "mistakes" in ex.to_spec(include_key=True) and "mistakes" not in ex.student_entry()
    bad = {**NUM, "mistakes": [{"id": "same", "value": 0.00901, "message": "m"}]}
    assert any("within the tolerance of the key" in p for p in Numeric.spec_problems(bad, source=True, graded=True))
    assert any("names a correct option" in p for p in MultipleChoice.spec_problems(
        {"kind": "mcq", "id": "s9-a1", "options": ["a", "b"], "answer": [1], "mistakes": [{"id": "x", "option": 1, "message": "m"}]},
        source=True, graded=True))
    assert any("exactly one of" in p for p in Numeric.spec_problems(
        {**NUM, "mistakes": [{"id": "x", "message": "m"}]}, source=True, graded=True))
