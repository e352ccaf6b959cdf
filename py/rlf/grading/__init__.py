"""rlf.grading: what ships to the student's kernel: exercises, formative checks, the grading runner.

Honesty model
-------------
The course runs in the student's browser (JupyterLite + Pyodide).  Whatever the student
site ships (notebooks, wheels, JavaScript) the student can read, and whatever runs there
the student can change.  So grading is split at a trust boundary:

* **Formative checks** (:func:`check`) run in the browser.  An exercise judged on
  submission (the default) ships nothing about its answer, so ``check`` only says the answer
  is readable and recorded; one with ``feedback: instant`` ships a salted digest (its points
  are marked advisory in the gradebook).  Coding exercises ship their public cases only.
* **The authoritative grade** comes from the headless grader.  A judge
  (:mod:`rlf.judge`, CPython on the grading machine, runs no student code, not in the
  student wheel) plans the submission from the master file (never part of the student
  site): locked cells restored, only answer cells from the student, the hidden cases'
  inputs.  The plan runs in a fresh Pyodide kernel in a fresh browser context
  (:class:`.runner.Session`), which holds no key, expected value, test or solver and
  returns plain data (:mod:`.wire`).  The judge validates it and compares it with the keys.
  What student code does to its own interpreter can at most change what it reports as its
  own answers.  The static scan and integrity snapshots (:mod:`.guard`) still flag attempts
  for a person.

This package is exactly what the kernel needs; it never imports :mod:`rlf.judge`.

Public API: see py/rlf/judge/AUTHORING.md (the authoring guide) and the module docstrings.
"""

from .exercises import (
    MISSING, ArrayAnswer, Case, CodeExercise, Exercise, MultipleChoice, Numeric, Rubric,
)
from .formative import (
    check, check_answer, get_student, install_key, label_for, params, public_tests, set_student,
    show_choices,
)
from .ids import is_exercise_id, parse_exercise_id, permutation_for, rng_for, seed_for
from .results import SCHEMA, CheckResult, GradeReport, Verdict, validate_report
from .tolerance import Tolerance

__all__ = [
    "MISSING", "Exercise", "MultipleChoice", "Numeric", "ArrayAnswer", "CodeExercise", "Case",
    "Rubric", "Tolerance",
    "check", "check_answer", "install_key", "set_student", "get_student", "params",
    "show_choices", "label_for", "public_tests",
    "seed_for", "rng_for", "permutation_for", "is_exercise_id", "parse_exercise_id",
    "SCHEMA", "CheckResult", "Verdict", "GradeReport", "validate_report",
]
