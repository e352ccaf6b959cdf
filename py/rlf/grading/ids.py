"""Exercise ids, grade ids, per-student seeds and deterministic shuffles.

Everything here is pure Python + ``hashlib`` so that CPython (tests, build, grader)
and Pyodide (the student's browser) derive *bit-identical* seeds, permutations and
parameter draws.  Python's ``hash()`` is salted per process and must never be used.

Id grammar
----------
* lesson id:    ``s<section>``                      e.g. ``s3``, ``s12``
* exercise id:  ``s<section>-<letter><number>[part]`` e.g. ``s12-b4``, ``s3-a1b``
  (section 1-2 digits, one lower-case letter = exercise group, 1-2 digits, optional
  lower-case part letter)
* grade id:     an exercise id or a lesson id followed by one or more ``-suffix``
  parts of ``[a-z0-9]`` e.g. ``s12-b4``, ``s12-b4-tests``, ``s12-setup``, ``s12-key``.

>>> parse_exercise_id("s12-b4")
(12, 'b', 4, '')
>>> is_exercise_id("s3-a1b"), is_exercise_id("S3-A1"), is_exercise_id("s3-b")
(True, False, False)
>>> lesson_of("s12-b4-tests")
's12'
>>> seed_for("alice", "s3-b4") == seed_for(" alice ", "s3-b4")
True
>>> seed_for("alice", "s3-b4") != seed_for("bob", "s3-b4")
True
>>> permutation_for("alice", "s3-a1", 4) == permutation_for("alice", "s3-a1", 4)
True
>>> sorted(permutation_for("alice", "s3-a1", 5))
[0, 1, 2, 3, 4]
"""

from __future__ import annotations

import hashlib
import re
import unicodedata

LESSON_ID_RE = re.compile(r"^s(?P<section>\d{1,2})$")
EXERCISE_ID_RE = re.compile(
    r"^s(?P<section>\d{1,2})-(?P<group>[a-z])(?P<number>\d{1,2})(?P<part>[a-z]?)$"
)
GRADE_ID_RE = re.compile(r"^s\d{1,2}(-[a-z0-9]+)+$")

SEED_DOMAIN = "rlf.seed/1"

__all__ = [
    "LESSON_ID_RE",
    "EXERCISE_ID_RE",
    "GRADE_ID_RE",
    "is_exercise_id",
    "is_grade_id",
    "is_lesson_id",
    "parse_exercise_id",
    "lesson_of",
    "exercise_of",
    "normalise_student_id",
    "seed_for",
    "rng_for",
    "permutation_for",
    "digest",
]


def is_lesson_id(text: object) -> bool:
    return isinstance(text, str) and LESSON_ID_RE.match(text) is not None


def is_exercise_id(text: object) -> bool:
    return isinstance(text, str) and EXERCISE_ID_RE.match(text) is not None


def is_grade_id(text: object) -> bool:
    return isinstance(text, str) and GRADE_ID_RE.match(text) is not None


def parse_exercise_id(exercise_id: str) -> tuple[int, str, int, str]:
    """Return ``(section, group, number, part)``; raise ``ValueError`` if malformed."""
    m = EXERCISE_ID_RE.match(exercise_id) if isinstance(exercise_id, str) else None
    if m is None:
        raise ValueError(
            f"bad exercise id {exercise_id!r}: expected e.g. 's12-b4' "
            f"(pattern {EXERCISE_ID_RE.pattern})"
        )
    return int(m["section"]), m["group"], int(m["number"]), m["part"]


def lesson_of(grade_id: str) -> str:
    """The lesson id (``s<section>``) a grade id or exercise id belongs to."""
    head = grade_id.split("-", 1)[0]
    if not is_lesson_id(head):
        raise ValueError(f"cannot find a lesson id in {grade_id!r}")
    return head


def exercise_of(grade_id: str) -> str | None:
    """The exercise id a grade id refers to (``s3-c1-tests`` -> ``s3-c1``), if any."""
    parts = grade_id.split("-")
    if len(parts) >= 2 and is_exercise_id(parts[0] + "-" + parts[1]):
        return parts[0] + "-" + parts[1]
    return None


def normalise_student_id(student_id: str) -> str:
    """Strip, NFC-normalise and casefold a student id (``Alice@Uni `` == ``alice@uni``)."""
    if not isinstance(student_id, str):
        raise TypeError(f"student id must be a string, got {type(student_id).__name__}")
    return unicodedata.normalize("NFC", student_id.strip()).casefold()


def digest(*parts: str) -> bytes:
    """SHA-256 over the unit-separator-joined UTF-8 parts (unambiguous framing)."""
    h = hashlib.sha256()
    for i, p in enumerate(parts):
        if i:
            h.update(b"\x1f")
        h.update(p.encode("utf-8"))
    return h.digest()


def seed_for(student_id: str, exercise_id: str, purpose: str = "params") -> int:
    """A 64-bit seed from (student, exercise, purpose); identical in CPython and Pyodide."""
    d = digest(SEED_DOMAIN, purpose, exercise_id, normalise_student_id(student_id))
    return int.from_bytes(d[:8], "big")


def rng_for(student_id: str, exercise_id: str, purpose: str = "params"):
    """A fresh ``numpy.random.Generator`` (PCG64) for this student and exercise.

    Never touches the global NumPy RNG.  PCG64 streams are platform independent; for
    bit-identical draws on wasm32 and x86-64 generators should use ``rng.random()``
    (or the helpers in :mod:`rlf.grading.generators`) rather than ``intp``-typed draws.
    """
    import numpy as np

    return np.random.Generator(np.random.PCG64(seed_for(student_id, exercise_id, purpose)))


def permutation_for(student_id: str, exercise_id: str, n: int) -> list[int]:
    """A Fisher-Yates permutation of ``range(n)`` driven by SHA-256 (no NumPy)."""
    order = list(range(n))
    base = seed_for(student_id, exercise_id, "shuffle").to_bytes(8, "big")
    for i in range(n - 1, 0, -1):
        j = int.from_bytes(hashlib.sha256(base + i.to_bytes(4, "big")).digest(), "big") % (i + 1)
        order[i], order[j] = order[j], order[i]
    return order
