"""Formative checks for students: ``check("s3-b4", answer)``.

The assign pipeline puts one locked *key cell* into each notebook that calls
:func:`install_key` with the lesson's key (hashed in the student build, plain in the
instructor build; :mod:`rlf.judge.keys` writes it).  Students then call

* ``set_student("s1234567")`` once (their id drives randomised parameters and the
  option order of multiple-choice questions),
* ``params("s3-b1")`` to see their parameters, ``show_choices("s3-a1")`` to see the
  options of a multiple-choice question,
* ``check("s3-b1", ans_b1)`` for feedback (HTML in Jupyter, text elsewhere), or
  ``check_answer(...)`` to get the :class:`CheckResult` without printing.

These checks are advisory: they run in the student's browser, on code and data the
student controls.  An exercise judged on submission (the default) ships no key at all, so
``check`` only says its answer is recorded; one with instant feedback ships a salted digest.
The grade comes from the course grader (``rlf.judge.judge``), which re-runs the notebook and
judges what it produced, with hidden cases the student never received, outside the student's
runtime.

>>> _ = install_key({"schema": "rlf.key/1", "lesson": "s99", "mode": "plain",
...     "exercises": {"s99-a1": {"kind": "numeric", "id": "s99-a1", "answer": 2.0}}})
>>> check_answer("s99-a1", 2.0).status
'correct'
>>> check("s99-a1", 3.0)
✘ s99-a1: incorrect (0/1 points)
  - Not within a relative error of 1% of the expected value.
  - Instant feedback: these points are advisory; the course grader decides your grade.
"""

from __future__ import annotations

from .exercises import MISSING, Exercise
from .ids import is_exercise_id, normalise_student_id
from .results import CheckResult

#: the schema of the key that :func:`install_key` reads (built by :mod:`rlf.judge.keys`)
KEY_SCHEMA = "rlf.key/1"

__all__ = ["KEY_SCHEMA", "FormativeKey", "set_student", "get_student", "install_key", "installed", "params", "show_choices",
           "label_for", "check", "check_answer", "exercise", "public_tests"]

class FormativeKey:
    """Grades an answer against one exercise's entry of the installed key (hashed or plain)."""

    def __init__(self, exercise: Exercise, key: dict | None):
        self.exercise = exercise
        self.key = key

    @classmethod
    def from_entry(cls, entry: dict) -> "FormativeKey":
        spec = {k: v for k, v in entry.items() if k != "key"}
        return cls(Exercise.from_spec(spec), entry.get("key"))

    @property
    def id(self) -> str:
        return self.exercise.id

    def grade(self, answer, student_id: str) -> CheckResult:
        return self.exercise.formative(answer, student_id, self.key)


_STATE: dict = {"student": None, "keys": {}}


NO_ID_NOTE = ("No student id yet: the lesson runs, but personalised exercises show sample "
              "parameters and check() cannot mark them. Write your id between the quotes, e.g. "
              "set_student(\"s1234567\") (on the course site the lesson page fills it in once you "
              "have given your id on the front page), and run the notebook again from the top.")


def set_student(student_id: str = "") -> None:
    """Tell the course who you are (use the id your instructor gave you).

    An empty id (the student notebook's placeholder) is not an error: the lesson runs without
    one, and an id is needed only for personalised answers and the submission.

    >>> set_student("")  # doctest: +ELLIPSIS
    No student id yet: the lesson runs, ...
    >>> get_student() is None
    True
    """
    if student_id is None or (isinstance(student_id, str) and not student_id.strip()):
        _STATE["student"] = None
        print(NO_ID_NOTE)
        return
    if not isinstance(student_id, str):
        raise TypeError(f"set_student needs your student id as a string, e.g. set_student('s1234567'), "
                        f"got {type(student_id).__name__}")
    _STATE["student"] = normalise_student_id(student_id)


def get_student() -> str | None:
    return _STATE["student"]


def install_key(key: dict) -> int:
    """Register a lesson's formative key (called by the generated key cell)."""
    if not isinstance(key, dict) or key.get("schema") != KEY_SCHEMA:
        raise ValueError(f"not an {KEY_SCHEMA} key")
    n = 0
    for ex_id, entry in key.get("exercises", {}).items():
        _STATE["keys"][ex_id] = FormativeKey.from_entry(entry)
        n += 1
    return n


def installed() -> list[str]:
    return sorted(_STATE["keys"])


def _key(exercise_id: str) -> FormativeKey:
    if not is_exercise_id(exercise_id):
        raise ValueError(f"{exercise_id!r} is not an exercise id (like 's3-b4')")
    try:
        return _STATE["keys"][exercise_id]
    except KeyError:
        raise KeyError(f"unknown exercise {exercise_id!r}: run the notebook's first cells "
                       "(the answer-key cell) before checking") from None


def exercise(exercise_id: str):
    return _key(exercise_id).exercise


def _needs_student(ex) -> bool:
    return ex.personalised


def _student_or_raise(ex) -> str:
    sid = _STATE["student"]
    if sid is None and _needs_student(ex):
        raise RuntimeError(f"{ex.id} is personalised: run set_student('your id') first")
    return sid or ""


# The id whose parameters and option order a notebook without an id shows (never a real one:
# ids with a space cannot be entered on the lesson page).
SAMPLE_STUDENT = "sample student"


def _student_or_sample(ex) -> str:
    """The student's id, or (no id set yet) the sample id, with a note, so that Run all works."""
    sid = _STATE["student"]
    if sid is None and _needs_student(ex):
        print(f"{ex.id}: sample values (no student id set); set_student(\"your id\") gives yours.")
        return SAMPLE_STUDENT
    return sid or ""


def params(exercise_id: str) -> dict:
    """Your parameters for a randomised exercise (sample ones, with a note, before set_student)."""
    ex = exercise(exercise_id)
    if not ex.randomised:
        return {}
    return ex.params(_student_or_sample(ex))


def label_for(exercise_id: str, option) -> str:
    """The label (A, B, ...) you see for an option given by its text or authoring index."""
    ex = exercise(exercise_id)
    return ex.label_for(option, _student_or_raise(ex))


def show_choices(exercise_id: str) -> None:
    """Display the options of a multiple-choice question in your order."""
    ex = exercise(exercise_id)
    opts = ex.options_for(_student_or_sample(ex))
    how = "one or more labels, e.g. ['A', 'C']" if ex.multiple else "one label, e.g. 'B'"
    lines = [f"{lab}. {txt}" for lab, txt in opts]
    text = "\n".join(lines + [f"Answer with {how}."])
    shell = _shell()
    if shell:
        import html
        from IPython.display import HTML, display

        items = "".join(f"<li><strong>{lab}.</strong> {html.escape(txt)}</li>" for lab, txt in opts)
        display(HTML(f'<ul class="rlf-choices" style="list-style:none">{items}</ul>'
                     f"<p>Answer with {html.escape(how)}.</p>"))
    else:
        print(text)


def check_answer(exercise_id: str, answer=MISSING) -> CheckResult:
    """Check an answer and return the :class:`CheckResult` (no printing)."""
    k = _key(exercise_id)
    try:
        sid = _student_or_raise(k.exercise)
    except RuntimeError as e:
        return CheckResult(exercise_id, k.exercise.kind, 0, k.exercise.points, "error", [str(e)])
    return k.grade(answer, sid)


def check(exercise_id: str, answer=MISSING) -> None:
    """Check an answer and show the feedback (advisory; the course grader decides)."""
    _show(check_answer(exercise_id, answer))


def _shell():
    try:
        from IPython import get_ipython
    except ImportError:
        return None
    return get_ipython()


# Said under every scored instant check: the notebook's points are a hint, not the grade.
ADVISORY = "Instant feedback: these points are advisory; the course grader decides your grade."


def _show(res: CheckResult) -> None:
    if res.status in ("correct", "partial", "incorrect") and res.max_points:
        res = CheckResult.from_dict({**res.to_dict(), "feedback": [*res.feedback, ADVISORY]})
    if _shell():
        from IPython.display import HTML, display

        display(HTML(res.html()))
    else:
        print(res.text())


class public_tests:
    """Run a lesson's public tests without stopping "Run all" on code not written yet.

    The student build wraps every public tests cell in ``with public_tests("<grade id>"):``
    (:func:`rlf.judge.assign.guard_public_tests`). A :class:`NotImplementedError` (the
    placeholder of an unwritten solution) is reported and swallowed, so the rest of the lesson
    runs; a failing check (``AssertionError``) or any other error still shows as usual. This
    is feedback only: the grader does not run tests cells; it judges the student's functions on
    hidden cases, where an unwritten function scores nothing ("unanswered").

    >>> with public_tests("demo-tests"):
    ...     raise NotImplementedError()
    demo-tests: not run yet, because the code these tests call is not written (it raises NotImplementedError). Write it above, then run this cell again.
    >>> with public_tests("demo-tests"):
    ...     print("public tests passed")
    public tests passed
    """

    def __init__(self, grade_id: str = ""):
        self.grade_id = str(grade_id)

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        if exc_type is None or not issubclass(exc_type, NotImplementedError):
            return False
        who = f"{self.grade_id}: " if self.grade_id else ""
        print(f"{who}not run yet, because the code these tests call is not written (it raises "
              "NotImplementedError). Write it above, then run this cell again.")
        return True
