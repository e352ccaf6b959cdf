"""Formative checks: what ships to the student, and what check() may say.

Exercises with ``feedback: instant`` ship a salted digest and check() says right or wrong at
once (in agreement with the grader); those judged on submission (the default) ship nothing
about the answer, and check() only says whether the answer can be read ("recorded")."""

import copy
import json
import sys

import numpy as np
import pytest

from rlf.grading import formative as F
from rlf.judge.assign import key_source
from rlf.grading.exercises import ArrayAnswer, CodeExercise, Case, MultipleChoice, Numeric
from rlf.grading.formative import FormativeKey
from rlf.judge.keys import build_key, hashed_entry
from rlf.judge.metadata import key_leaks
from rlf.judge.solvers import discounted_return, td0_update

# instant: a digest ships, check() says right or wrong
MC2 = MultipleChoice("s5-a2", list("abcd"), answer=[0, 2], multiple=True, points=2, feedback="instant")
NUM = Numeric("s5-b2", answer=10.0, comparison="sigfig", digits=3, feedback="instant")
ARR = ArrayAnswer("s5-b3", answer=[[0.25, -1.5], [3.125, 0.0]], name="Q", labels=["s", "a"],
                  rtol=1e-3, atol=1e-6, points=4, feedback="instant")
# on submission (the default): nothing about the answer ships, check() says "recorded"
MC1 = MultipleChoice("s5-a1", ["SARSA", "Q-learning", "MC control"], answer=["Q-learning"])
NUM4 = Numeric("s5-b4", answer=2.718, rtol=1e-3)
ARR5 = ArrayAnswer("s5-b5", answer=[[1.5, 2.5, 3.5]], name="V", points=2)
RAND = Numeric("s5-b1", generator="rlf.grading.generators:discounted_return_params",
               solver="rlf.judge.solvers:discounted_return", rtol=1e-3, points=2)
CODE = CodeExercise("s5-c1", function="td0_update", solver="rlf.judge.solvers:td0_update",
                    cases=[Case(kwargs=dict(V=[0.0, 1.0], s=0, r=1.0, s_next=1, alpha=0.5, gamma=0.9))],
                    hidden_cases=[Case(kwargs=dict(V=[0.0, 7.25], s=1, r=0.0, s_next=0, alpha=1.0, gamma=1.0))],
                    array_args=["V"], points=3)
INSTANT = [MC2, NUM, ARR]
ON_SUBMIT = [MC1, NUM4, ARR5, RAND]
ALL = INSTANT + ON_SUBMIT + [CODE]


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
    assert '"answer"' not in text and "hidden_cases" not in text and "7.25" not in text
    assert "solver" not in text  # not on any exercise: solvers stay with the judge
    assert "3.125" not in text and "2.718" not in text and "10.0" not in text.replace('"points": 10.0', "")
    ents = hashed["exercises"]
    for ex in INSTANT:
        assert ents[ex.id]["feedback"] == "instant" and ents[ex.id]["key"]["salt"], ex.id
    for ex in ON_SUBMIT + [CODE]:
        assert "key" not in ents[ex.id] and "feedback" not in ents[ex.id], ex.id
        assert not {"digest", "digests"} & set(json.dumps(ents[ex.id]).replace('"', " ").split()), ex.id
    assert ents["s5-b1"]["generator"] == "rlf.grading.generators:discounted_return_params"
    # public cases do ship, with their expected results worked out at build time
    assert ents["s5-c1"]["cases"] == [{"kwargs": {"V": [0.0, 1.0], "s": 0, "r": 1.0, "s_next": 1,
                                                  "alpha": 0.5, "gamma": 0.9}, "expected": [0.95, 1.0]}]
    # salts are deterministic (reproducible builds) and differ per exercise
    assert build_key(ALL, "s5") == hashed
    assert hashed_entry(NUM, "s5")["key"]["salt"] != hashed_entry(MC2, "s5")["key"]["salt"]
    assert hashed_entry(NUM, "s5", secret="term-2")["key"] != hashed_entry(NUM, "s5")["key"]


def test_key_leaks_finds_a_digest_of_an_on_submit_exercise_and_a_solver(hashed):
    assert key_leaks(key_source(hashed)) == []
    digest = copy.deepcopy(hashed)
    digest["exercises"]["s5-a1"]["key"] = hashed_entry(
        MultipleChoice("s5-a1", MC1.options, answer=["Q-learning"], feedback="instant"), "s5")["key"]
    assert key_leaks(key_source(digest)) == ["a digest for s5-a1, whose feedback is on submission"]
    solver = copy.deepcopy(hashed)
    solver["exercises"]["s5-b1"]["solver"] = "rlf.judge.solvers:discounted_return"
    assert key_leaks(key_source(solver)) == ["plaintext solver for s5-b1"]
    expected = copy.deepcopy(hashed)  # an expected value at the top of an entry is a plaintext answer
    expected["exercises"]["s5-b4"]["expected"] = 2.718
    assert key_leaks(key_source(expected)) == ["plaintext expected for s5-b4"]


def test_formative_mcq_instant_agrees_with_the_grader_on_submit_is_recorded(hashed):
    picks = [MC2.label_for(0, "alice"), MC2.label_for(2, "alice")]
    assert F.check_answer("s5-a2", picks).status == "correct"
    half = F.check_answer("s5-a2", picks[:1])
    assert half.status == "incorrect" and "partial credit" in half.feedback[0]
    assert MC2.grade(picks[:1], "alice").points == 1.0  # the grader does give partial credit
    assert F.check_answer("s5-a2", [MC2.label_for(1, "alice")]).status == "incorrect"
    # on submission: right and wrong look alike, apart from the label echoed back
    right = MC1.label_for("Q-learning", "alice")
    wrong = next(lab for lab, _ in MC1.options_for("alice") if lab != right)
    r, w = F.check_answer("s5-a1", right), F.check_answer("s5-a1", wrong)
    assert (r.status, r.points, w.status, w.points) == ("recorded", 0, "recorded", 0)
    assert r.feedback[0].replace(right, "?") == w.feedback[0].replace(wrong, "?")
    assert "graded when you submit" in r.feedback[0]
    assert F.check_answer("s5-a1", "Q-learning").status == "recorded"
    assert F.label_for("s5-a1", "Q-learning") == right
    # an answer that cannot be read is said so at once
    bad = F.check_answer("s5-a1", "D")  # three options: A-C
    assert bad.status == "incorrect" and "'D' is not one of the options A-C." in bad.feedback
    assert F.check_answer("s5-a1", ["A", "B"]).feedback == ["Choose exactly one option."]
    assert F.check_answer("s5-a1", 2).status == "incorrect"
    assert F.check_answer("s5-a1", ...).status == "unanswered"
    assert MC1.grade(right, "alice").points == 1 and MC1.grade(wrong, "alice").points == 0


def test_formative_numeric_instant_hashed_on_submit_and_randomised_recorded(hashed):
    assert F.check_answer("s5-b2", 10.0).status == "correct"
    assert F.check_answer("s5-b2", 10.04).status == "correct"
    assert F.check_answer("s5-b2", 10.6).status == "incorrect"
    assert F.check_answer("s5-b2", ...).status == "unanswered"
    # on submission: right and wrong are both only recorded
    for value in (2.718, 3.5, -2.718):
        r = F.check_answer("s5-b4", value)
        assert (r.status, r.points) == ("recorded", 0), value
    assert NUM4.grade(2.718).points == 1 and NUM4.grade(3.5).points == 0
    assert "single number" in F.check_answer("s5-b4", [1.0, 2.0]).feedback[0]
    assert F.check_answer("s5-b4", np.zeros((2, 2))).status == "incorrect"
    assert F.check_answer("s5-b4", float("nan")).status == "incorrect"
    assert F.check_answer("s5-b4", "ten").status == "incorrect"
    assert F.check_answer("s5-b4", None).status == "unanswered"
    # randomised: the student sees their own numbers, the solver stays with the judge
    p = F.params("s5-b1")
    assert p == RAND.params("alice") and F.exercise("s5-b1").solver is None
    assert F.check_answer("s5-b1", discounted_return(**p)).status == "recorded"
    assert F.check_answer("s5-b1", discounted_return(**p) + 0.5).status == "recorded"
    assert F.check_answer("s5-b1", [1.0, 2.0]).status == "incorrect"
    assert RAND.grade(discounted_return(**p), "alice").points == 2  # the grader does know
    assert RAND.grade(discounted_return(**p) + 0.5, "alice").points == 0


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
    # on submission: the shape is public, the values are not
    assert F.check_answer("s5-b5", [[1.5, 2.5, 3.5]]).status == "recorded"
    assert F.check_answer("s5-b5", [[0.0, 0.0, 0.0]]).status == "recorded"
    bad = F.check_answer("s5-b5", [1.5, 2.5, 3.5])
    assert bad.status == "incorrect" and "shape (1, 3)" in bad.feedback[0]
    assert F.check_answer("s5-b5", [[1.5, np.inf, 3.5]]).status == "incorrect"
    assert ARR5.grade([[0.0, 0.0, 0.0]]).points == 0


def test_formative_code_runs_public_cases_only_without_the_solver(hashed, monkeypatch):
    def fits_the_public_case(*a, **k):
        return np.array([0.95, 1.0])

    assert CODE.grade(fits_the_public_case).points == 0  # the grader uses the hidden case
    monkeypatch.setitem(sys.modules, "rlf.judge.solvers", None)  # as in the student wheel
    assert F.check_answer("s5-c1", td0_update).status == "correct"
    assert F.check_answer("s5-c1", td0_update).feedback == ["1 of 1 public test cases pass."]
    assert F.check_answer("s5-c1", fits_the_public_case).status == "correct"  # formative only
    r = F.check_answer("s5-c1", lambda V, *a, **k: V)
    assert r.status == "incorrect" and "public case 1" in r.feedback[1]


def test_check_prints_text_without_ipython(hashed, capsys):
    assert F.check("s5-b2", 10.0) is None
    out = capsys.readouterr().out
    assert out.startswith("✔ s5-b2: correct (1/1 points)")
    assert "these points are advisory; the course grader decides" in out  # issue 33
    F.check("s5-b4", 3.0)
    out = capsys.readouterr().out
    assert out.startswith("● s5-b4: recorded (1 point, judged on submission)") and "submit" in out
    assert "advisory" not in out  # nothing scored here: the grader judges it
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


def test_instructor_build_checks_without_the_solvers_as_in_the_browser(monkeypatch):
    """The instructor build runs in the browser too (lessons.spec), where rlf.judge.solvers is
    not installed: check() on a randomised exercise says the grader checks it, instead of raising
    ModuleNotFoundError (which stopped lesson 12's Run all), and public code cases still run."""
    import json
    import sys as _sys
    from pathlib import Path

    from rlf.judge.assign import assign_all, load_notebook

    root = Path(__file__).resolve().parents[2]
    res = assign_all(load_notebook(root / "lessons" / "examples" / "99-graded-example.md"), name="99.md")
    key = next(c for c in res.instructor["cells"] if (c["metadata"].get("rlf") or {}).get("kind") == "key")
    monkeypatch.setitem(_sys.modules, "rlf.judge.solvers", None)  # import fails, as in the wheel
    exec("".join(key["source"]), {})
    F.set_student("alice")
    rb1 = F.check_answer("s99-b1", 1.0)
    assert rb1.status == "recorded" and "grader only" in rb1.feedback[-1]
    def td0_update(V, s, r, s_next, alpha, gamma, done=False):
        V = np.array(V, dtype=float)
        V[s] += alpha * (r + (0.0 if done else gamma * V[s_next]) - V[s])
        return V

    assert F.check_answer("s99-c1", td0_update).status == "correct"  # public case, expected built in
    assert F.check_answer("s99-c1", lambda V, *a, **k: V).status != "correct"
