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

Student ids
-----------
One rule decides when two student ids are the same student: :func:`student_key` (NFKC,
casefold, NFKC again, surrounding white space stripped, control and format characters written
as visible escapes). The duplicate check, marks, LMS exports, file names and seeds use it here;
``site/src/shell/student-id.js`` is the same rule for the lesson page and ``tools/grade.mjs``,
and ``tests/fixtures/student-ids.json`` holds the vectors both are tested against. An id that is
empty, or holds control or format characters, is flagged (:func:`student_id_problem`), never
guessed at; ids that fold together (``roß`` and ``ross``) are one key, and the gradebook flags
the spellings that meet in one batch.

>>> student_key(" Roß ") == student_key("ross") == student_key("ＲＯＳＳ")
True
>>> student_key("a\x1b[31m"), student_id_problem("a\x1b[31m"), student_id_problem("  ")
('a\\\\x1b[31m', 'control', 'empty')
>>> id_file_stem("a.b@uni-x"), id_file_stem("x" * 300) == id_file_stem("x" * 301), len(id_file_stem("x" * 300))
('a.b@uni-x', False, 51)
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
    "student_key",
    "student_id_problem",
    "printable",
    "id_file_stem",
    "PLAIN_ID_RE",
    "HIDDEN_RE",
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


#: an id that is its own file name: what the lesson page accepts (site/src/shell/student-id.js)
PLAIN_ID_RE = re.compile(r"[A-Za-z0-9][A-Za-z0-9._@-]{0,63}")  # whole text: fullmatch

#: stripped from both ends of an id (after NFKC, which turns most other spaces into " ")
_ID_SPACE = "\t\n\v\f\r \x85\xa0\u1680\u2000\u2001\u2002\u2003\u2004\u2005\u2006\u2007\u2008\u2009\u200a" \
            "\u2028\u2029\u202f\u205f\u3000\ufeff"

#: control, format, line/paragraph-separator and surrogate code points, as fixed ranges (not
#: the running Python's Unicode tables, so that the JavaScript twin holds the very same list):
#: Cc, Cf (Unicode 15), Zl, Zp and Cs.
_HIDDEN = ((0x00, 0x1F), (0x7F, 0x9F), (0xAD, 0xAD), (0x600, 0x605), (0x61C, 0x61C), (0x6DD, 0x6DD),
           (0x70F, 0x70F), (0x890, 0x891), (0x8E2, 0x8E2), (0x180E, 0x180E), (0x200B, 0x200F),
           (0x2028, 0x202E), (0x2060, 0x2064), (0x2066, 0x206F), (0xD800, 0xDFFF), (0xFEFF, 0xFEFF),
           (0xFFF9, 0xFFFB), (0x110BD, 0x110BD), (0x110CD, 0x110CD), (0x13430, 0x1343F),
           (0x1BCA0, 0x1BCA3), (0x1D173, 0x1D17A), (0xE0001, 0xE0001), (0xE0020, 0xE007F))
_SURROGATE_RE = re.compile("[\ud800-\udfff]")
HIDDEN_RE = _HIDDEN_RE = re.compile("[" + "".join(f"\\U{a:08x}-\\U{b:08x}" for a, b in _HIDDEN) + "]")


def _escape(m: re.Match) -> str:
    c = ord(m.group())
    # lower-case hex only (and \\u{...} past the BMP): an escaped key folds to itself
    return f"\\x{c:02x}" if c < 0x100 else f"\\u{c:04x}" if c < 0x10000 else f"\\u{{{c:x}}}"


def printable(text: str, keep: str = "") -> str:
    """``text`` with every control, format and line-separator character written as a visible
    escape (``\\x1b``, ``\\u202e``), except those in ``keep``: student text shown in a file or a
    terminal cannot move the cursor, colour, reorder or start a line of its own.

    >>> printable("ok\\x1b[2Jforged\\nline\\u202e"), printable("a\\nb", keep="\\n")
    ('ok\\\\x1b[2Jforged\\\\x0aline\\\\u202e', 'a\\nb')
    """
    if keep:
        return "".join(ch if ch in keep else _HIDDEN_RE.sub(_escape, ch) for ch in text)
    return _HIDDEN_RE.sub(_escape, text)


def _folded(student_id: str) -> str:
    text = _SURROGATE_RE.sub("\ufffd", student_id)  # as clean_data leaves them (and JavaScript reads them)
    return unicodedata.normalize("NFKC", unicodedata.normalize("NFKC", text).casefold()).strip(_ID_SPACE)


def student_key(student_id: str) -> str:
    """The comparison form of a student id: NFKC, casefold, NFKC, white space stripped from both
    ends, then control/format characters escaped (:func:`printable`, so a key is always safe to
    show). Two ids are the same student exactly when their keys are equal."""
    if not isinstance(student_id, str):
        raise TypeError(f"student id must be a string, got {type(student_id).__name__}")
    return printable(_folded(student_id))


def normalise_student_id(student_id: str) -> str:
    """The same as :func:`student_key` (kept under its old name)."""
    return student_key(student_id)


def student_id_problem(student_id) -> str | None:
    """``"empty"``, ``"control"`` (it holds control or format characters) or None."""
    if not isinstance(student_id, str):
        return "empty"
    key = _folded(student_id)
    if not key:
        return "empty"
    if _HIDDEN_RE.search(key):
        return "control"
    return None


def id_file_stem(text: str) -> str:
    """A bounded file-name stem for an id: a plain id (``PLAIN_ID_RE``) is its own stem, any other
    becomes ``<slug>~<10 hex of its sha256>`` (at most 51 characters). ``~`` never occurs in a
    plain id, so two different ids never share a stem (short of a sha256 prefix collision)."""
    text = _SURROGATE_RE.sub("\ufffd", str(text))
    if PLAIN_ID_RE.fullmatch(text):
        return text
    slug = re.sub(r"[^A-Za-z0-9._@-]+", "_", text)[:40]
    return f"{slug}~{hashlib.sha256(text.encode('utf-8')).hexdigest()[:10]}"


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
