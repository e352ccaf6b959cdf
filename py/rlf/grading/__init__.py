"""rlf.grading: exercises, formative checks, the assign pipeline and the autograder core.

Honesty model
-------------
The course runs in the student's browser (JupyterLite + Pyodide).  Whatever the
student site ships (notebooks, wheels, JavaScript) the student can read, and whatever
runs there the student can change.  So we separate two things:

* **Formative checks** (:func:`check`) run in the browser and are *advisory*.  The
  student notebook carries no plaintext answers: multiple-choice keys and fixed
  numbers are salted SHA-256 digests (of option indices and tolerance buckets),
  randomised exercises are recomputed from the student's parameters by public library
  solvers, and coding exercises ship only their public test cases.  A student can
  still brute-force a multiple-choice digest or read a solver; that gains nothing over
  asking ``check`` repeatedly, and the solvers are course material anyway.
* **The authoritative grade** comes from the headless grader (:mod:`.autograde`): it
  takes the master file (built by :mod:`.assign`, never part of the student site),
  rebuilds the notebook from the instructor's locked and test cells, keeps only the
  student's answer cells, and runs hidden tests and hidden cases the student never
  received.  Secrets (answer keys, hidden tests) enter the Python process only after
  every student cell has run.  Tampering (patched builtins, NumPy or grading code,
  forged output, another lesson's notebook, edited structure) is detected by a static
  scan of answer cells plus run-time integrity snapshots, and gives zero points with a
  verdict for human review.  In-process detection is not isolation: a student who
  can run arbitrary Python can in principle defeat any in-process check, which is why
  the grader also compares fingerprints from the JavaScript side and why flagged or
  disputed submissions go to a human.

Public API: see AUTHORING.md and the module docstrings.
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
