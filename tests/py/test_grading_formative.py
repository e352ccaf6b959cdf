"""Formative checks: hashed keys agree with the grader and carry no plaintext answers."""

import json

import numpy as np
import pytest

from rlf.grading import formative as F
from rlf.grading.exercises import ArrayAnswer, CodeExercise, Case, MultipleChoice, Numeric
from rlf.grading.generators import discounted_return, td0_update
from rlf.grading.keys import FormativeKey, build_key, hashed_entry

MC1 = MultipleChoice("s5-a1", ["SARSA", "Q-learning", "MC control"], answer=["Q-learning"])
MC2 = MultipleChoice("s5-a2", list("abcd"), answer=[0, 2], multiple=True, points=2)
NUM = Numeric("s5-b2", answer=10.0, comparison="sigfig", digits=3)
RAND = Numeric("s5-b1", generator="rlf.grading.generators:discounted_return_params",
               solver="rlf.grading.generators:discounted_return", rtol=1e-3, points=2)
ARR = ArrayAnswer("s5-b3", answer=[[0.25, -1.5], [3.125, 0.0]], name="Q", labels=["s", "a"],
                  rtol=1e-3, atol=1e-6, points=4)
CODE = CodeExercise("s5-c1", function="td0_update", solver="rlf.grading.generators:td0_update",
                    cases=[Case(kwargs=dict(V=[0.0, 1.0], s=0, r=1.0, s_next=1, alpha=0.5, gamma=0.9))],
                    hidden_cases=[Case(kwargs=dict(V=[0.0, 1.0], s=1, r=0.0, s_next=0, alpha=1.0, gamma=1.0))],
                    array_args=["V"], points=3)
ALL = [MC1, MC2, NUM, RAND, ARR, CODE]


@pytest.fixture
def hashed():
    key = build_key(ALL, "s5", mode="hashed")
    F._STATE["keys"].clear()
    F.install_key(json.loads(json.dumps(key)))  # as shipped: plain JSON
    F.set_student("alice")
    yield key
    F._STATE["keys"].clear()
    F._STATE["student"] = None


def test_hashed_key_contains_no_answers(hashed):
    text = json.dumps(hashed)
    assert '"answer"' not in text and "hidden_cases" not in text
    assert "3.125" not in text and "10.0" not in text.replace('"points": 10.0', "")
    assert hashed["exercises"]["s5-a1"]["key"]["digest"]
    assert "cases" in hashed["exercises"]["s5-c1"]  # public cases do ship
    # salts are deterministic (reproducible builds) and differ per exercise
    assert build_key(ALL, "s5") == hashed
    assert hashed_entry(NUM, "s5")["key"]["salt"] != hashed_entry(MC1, "s5")["key"]["salt"]
    assert hashed_entry(NUM, "s5", secret="term-2")["key"] != hashed_entry(NUM, "s5")["key"]


def test_formative_mcq_agrees_with_the_grader(hashed):
    right = MC1.label_for("Q-learning", "alice")
    assert F.check_answer("s5-a1", right).status == "correct"
    assert F.check_answer("s5-a1", "Q-learning").status == "correct"
    wrong = next(lab for lab, _ in MC1.options_for("alice") if lab != right)
    assert F.check_answer("s5-a1", wrong).status == "incorrect"
    assert F.label_for("s5-a1", "Q-learning") == right
    picks = [MC2.label_for(0, "alice"), MC2.label_for(2, "alice")]
    assert F.check_answer("s5-a2", picks).status == "correct"
    half = F.check_answer("s5-a2", picks[:1])
    assert half.status == "incorrect" and "partial credit" in half.feedback[0]
    assert MC2.grade(picks[:1], "alice").points == 1.0  # the grader does give partial credit


def test_formative_numeric_hashed_and_randomised(hashed):
    assert F.check_answer("s5-b2", 10.0).status == "correct"
    assert F.check_answer("s5-b2", 10.04).status == "correct"
    assert F.check_answer("s5-b2", 10.6).status == "incorrect"
    assert F.check_answer("s5-b2", ...).status == "unanswered"
    p = F.params("s5-b1")
    assert p == RAND.params("alice")
    assert F.check_answer("s5-b1", discounted_return(**p)).status == "correct"
    assert F.check_answer("s5-b1", discounted_return(**p) + 0.5).status == "incorrect"


def test_formative_array_per_entry_feedback_matches_grader(hashed):
    right = np.array([[0.25, -1.5], [3.125, 0.0]])
    assert F.check_answer("s5-b3", right).status == "correct"
    wrong = right.copy()
    wrong[1, 0] = 3.5
    f = F.check_answer("s5-b3", wrong)
    g = ARR.grade(wrong)
    assert (f.status, f.points, f.feedback) == (g.status, g.points, g.feedback)
    assert f.feedback[0] == "1 of 4 entries are off; check Q[s=1, a=0]."
    assert "shape (2, 2)" in F.check_answer("s5-b3", right.ravel()).feedback[0]


def test_formative_code_runs_public_cases_only(hashed):
    assert F.check_answer("s5-c1", td0_update).status == "correct"
    r = F.check_answer("s5-c1", lambda V, *a, **k: V)
    assert r.status == "incorrect" and "public case 1" in r.feedback[1]


def test_check_prints_text_without_ipython(hashed, capsys):
    assert F.check("s5-b2", 10.0) is None
    out = capsys.readouterr().out
    assert out.startswith("✔ s5-b2: correct (1/1 points)")
    F.show_choices("s5-a1")
    out = capsys.readouterr().out
    assert "A. " in out and "Answer with one label" in out


def test_personalised_exercises_need_a_student_but_the_lesson_runs_without_one(hashed, capsys):
    F.set_student("alice")
    F.set_student("  ")  # the student notebook's placeholder: no error, so Run all goes on
    assert F.get_student() is None
    assert "No student id yet" in capsys.readouterr().out
    r = F.check_answer("s5-b1", 1.0)
    assert r.status == "error" and "set_student" in r.feedback[0]  # not marked without an id
    sample = F.params("s5-b1")  # sample parameters, said so, instead of an exception
    assert "sample values (no student id set)" in capsys.readouterr().out
    F.show_choices("s5-a1")
    assert "A. " in capsys.readouterr().out
    F.set_student("alice")
    assert F.params("s5-b1") == F.exercise("s5-b1").params("alice")
    F._STATE["student"] = None
    assert F.check_answer("s5-b2", 10.0).status == "correct"  # not personalised
    with pytest.raises(RuntimeError):
        F.label_for("s5-a1", 0)  # a solution's labels are never guessed from the sample order
    with pytest.raises(TypeError):
        F.set_student(1234567)
    with pytest.raises(KeyError):
        F.check_answer("s5-z9", 1)


def test_plain_key_grades_like_the_grader():
    entry = build_key([ARR], "s5", mode="plain")["exercises"]["s5-b3"]
    k = FormativeKey.from_entry(entry)
    assert k.grade(ARR.answer, "x").points == 4
    assert k.grade(np.zeros((2, 2)), "x").points == 1.0  # one entry (0.0) is right
