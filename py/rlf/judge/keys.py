"""Build the formative answer keys that ship to the browser, and decide what they may give away.

The student site cannot keep a secret: everything it ships (notebook JSON, wheels,
JavaScript) is readable, and ``check()`` is an oracle a student may query at will.  So each
exercise says when its student learns whether an answer is right (``feedback``):

* ``on-submit`` (the default): **nothing about the answer ships.**  ``check`` says whether
  the answer can be read (a valid option label, one number, the right shape) and that it is
  *recorded*; the grader judges it on submission, and those points are authoritative.
* ``instant``: a salted digest ships, and ``check`` says right or wrong at once.  Multiple
  choice: a SHA-256 of the sorted indices of the correct options (a student can try all
  ``2**n`` subsets in microseconds); fixed numbers and tables: per value a SHA-256 of a
  *tolerance bucket* (:meth:`Tolerance.bucket`), accepted if one of the value's candidate
  buckets matches (this accepts all the grader accepts and may accept values up to about
  twice the tolerance away; a brute-force search finds a number in well under a second).
  So the gradebook marks the points of ``instant`` exercises as *advisory*.
  Randomised exercises cannot be ``instant``: their check would need the solver, which
  stays with the judge (:mod:`rlf.judge.solvers`).
* code: only public test cases ship, with their expected results computed at build time;
  hidden cases stay in the grader's master file.

Key layout (``rlf.key/1``)::

    {"schema": "rlf.key/1", "lesson": "s3", "mode": "hashed" | "plain",
     "exercises": {"s3-a1": {<spec without answer or solver>, "key": {"salt": ..., "digest": ...}}}}

``mode="plain"`` (instructor build) carries full specs instead.

>>> from rlf.grading.exercises import Numeric
>>> ex = Numeric("s3-b2", answer=10.0, comparison="sigfig", digits=3, feedback="instant")
>>> entry = hashed_entry(ex, lesson="s3")
>>> "answer" in entry, sorted(entry["key"])
(False, ['digest', 'salt'])
>>> k = FormativeKey.from_entry(entry)
>>> k.grade(10.01, "").status, k.grade(10.4, "").status
('correct', 'incorrect')
>>> quiet = FormativeKey.from_entry(hashed_entry(Numeric("s3-b3", answer=10.0), lesson="s3"))
>>> sorted(hashed_entry(Numeric("s3-b3", answer=10.0), lesson="s3")), quiet.grade(10.4, "").status
(['atol', 'comparison', 'id', 'kind', 'points', 'rtol', 'variable'], 'recorded')
"""

from __future__ import annotations

from rlf.grading.digest import make_salt
from rlf.grading.exercises import Exercise
from rlf.grading.formative import KEY_SCHEMA, FormativeKey

__all__ = ["KEY_SCHEMA", "make_salt", "hashed_entry", "build_key", "FormativeKey"]


def hashed_entry(ex: Exercise, lesson: str, secret: str = "") -> dict:
    """The student-side key entry for one exercise: its :meth:`~Exercise.student_entry` (no
    plaintext answer, no solver), plus the digest when its feedback is instant."""
    entry = ex.student_entry()
    if ex.feedback == "instant" and not ex.randomised:
        key = ex.digest_key(make_salt(lesson, ex.id, secret))
        if key is not None:
            entry["key"] = key
    return entry


def build_key(exercises: list[Exercise], lesson: str, mode: str = "hashed", secret: str = "") -> dict:
    if mode not in ("hashed", "plain"):
        raise ValueError("mode must be 'hashed' or 'plain'")
    ents = {}
    for ex in exercises:
        ents[ex.id] = ex.instructor_entry() if mode == "plain" else hashed_entry(ex, lesson, secret)
    return {"schema": KEY_SCHEMA, "lesson": lesson, "mode": mode, "exercises": ents}
