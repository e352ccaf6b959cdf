"""Formative answer keys that can ship to the browser without plaintext answers.

The student site cannot keep a secret: everything it ships (notebook JSON, wheels,
JavaScript) is readable, and ``check()`` is an oracle a student may query at will.  So
a formative key aims only at *not handing out answers in clear*:

* multiple choice: a salted SHA-256 of the sorted indices of the correct options.
  ``check`` says right/wrong; partial credit is computed only by the grader, which has
  the plaintext key.  (A determined student can brute-force ``2**n`` subsets; that is
  no more than asking ``check`` ``2**n`` times.)
* fixed numbers / tables: per value a salted SHA-256 of a *tolerance bucket*
  (:meth:`Tolerance.bucket`); the student's value is accepted if one of its candidate
  buckets (its own and the neighbours, :meth:`Tolerance.candidates`) matches.  This accepts everything the grader accepts and may
  accept values up to about twice the tolerance away: formative only.
* randomised exercises: no key at all; the answer is recomputed from the student's
  parameters by the (public, library) solver.  That is honest: the solver is course
  code the student may read, and the exercise asks them to carry out the computation.
* code: only public test cases ship; hidden cases stay in the grader's master file.

Key layout (``rlf.key/1``)::

    {"schema": "rlf.key/1", "lesson": "s3", "mode": "hashed" | "plain",
     "exercises": {"s3-a1": {<spec without answer>, "key": {"salt": ..., "digest": ...}}}}

``mode="plain"`` (instructor build) carries full specs instead.

>>> from rlf.grading.exercises import Numeric
>>> ex = Numeric("s3-b2", answer=10.0, comparison="sigfig", digits=3)
>>> entry = hashed_entry(ex, lesson="s3")
>>> "answer" in entry, sorted(entry["key"])
(False, ['digest', 'salt'])
>>> k = FormativeKey.from_entry(entry)
>>> k.grade(10.01, "").status, k.grade(10.4, "").status
('correct', 'incorrect')
"""

from __future__ import annotations

import hashlib

import numpy as np

from .exercises import ArrayAnswer, Exercise, MultipleChoice, Numeric, is_unanswered
from .exercises import _to_float_array, _fmt_shape
from .results import CheckResult

KEY_SCHEMA = "rlf.key/1"
_DOMAIN = "rlf.key/1"

__all__ = ["KEY_SCHEMA", "make_salt", "hashed_entry", "build_key", "FormativeKey"]


def make_salt(lesson: str, exercise_id: str, secret: str = "") -> str:
    """Deterministic per-exercise salt (reproducible builds); ``secret`` may be set per term."""
    return hashlib.sha256(f"rlf.salt/1\x1f{lesson}\x1f{exercise_id}\x1f{secret}".encode()).hexdigest()[:16]


def _h(salt: str, exercise_id: str, *parts) -> str:
    text = "\x1f".join([_DOMAIN, salt, exercise_id] + [str(p) for p in parts])
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def _bucket_text(b) -> str:
    return b if isinstance(b, str) else f"{b[0]}:{b[1]}"


def hashed_entry(ex: Exercise, lesson: str, secret: str = "") -> dict:
    """The student-side key entry for one exercise (no plaintext answer)."""
    entry = ex.to_spec(include_key=False)
    if ex.randomised or ex.kind in ("code", "rubric"):
        return entry
    salt = make_salt(lesson, ex.id, secret)
    if ex.kind == "mcq":
        if ex.answer is None:
            return entry
        entry["key"] = {"salt": salt, "digest": _h(salt, ex.id, "mcq", ",".join(map(str, ex.answer)))}
    elif ex.kind == "numeric":
        if ex.answer is None:
            return entry
        b = ex.tolerance.bucket(ex.answer)
        entry["key"] = {"salt": salt, "digest": _h(salt, ex.id, "num", _bucket_text(b))}
    elif ex.kind == "array":
        if ex.answer is None:
            return entry
        flat = ex.answer.reshape(-1)
        entry["key"] = {
            "salt": salt,
            "shape": list(ex.answer.shape),
            "digests": [_h(salt, ex.id, "cell", i, _bucket_text(ex.tolerance.bucket(v)))
                        for i, v in enumerate(flat)],
        }
    return entry


def build_key(exercises: list[Exercise], lesson: str, mode: str = "hashed", secret: str = "") -> dict:
    if mode not in ("hashed", "plain"):
        raise ValueError("mode must be 'hashed' or 'plain'")
    ents = {}
    for ex in exercises:
        ents[ex.id] = ex.to_spec(include_key=True) if mode == "plain" else hashed_entry(ex, lesson, secret)
    return {"schema": KEY_SCHEMA, "lesson": lesson, "mode": mode, "exercises": ents}


class FormativeKey:
    """Grades an answer against a key entry (hashed or plain)."""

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
        ex = self.exercise
        if ex.kind == "code":
            return ex.grade(answer, student_id, which="public")
        if self.key is None:
            if ex.kind == "rubric":
                return ex.grade(answer, student_id)
            if ex.randomised or getattr(ex, "answer", None) is not None:
                return ex.grade(answer, student_id)
            return CheckResult(ex.id, ex.kind, 0, ex.points, "error",
                               ["This exercise has no formative check."], grade_id=ex.grade_id)
        if is_unanswered(answer):
            return ex.grade(answer, student_id)
        try:
            res = self._grade_hashed(answer, student_id)
        except (TypeError, ValueError, OverflowError) as e:
            res = CheckResult(ex.id, ex.kind, 0, ex.points, "incorrect",
                              [f"Could not read your answer: {type(e).__name__}: {e}"[:300]])
        res.grade_id = ex.grade_id
        return res

    def _grade_hashed(self, answer, student_id) -> CheckResult:
        ex, key = self.exercise, self.key
        salt = key["salt"]
        if ex.kind == "mcq":
            chosen, problems = ex.selection(answer, student_id)
            if problems or not chosen:
                ex_tmp = MultipleChoice(ex.id, ex.options, answer=[0], multiple=True, shuffle=ex.shuffle)
                return ex_tmp.score_selection(chosen, problems)
            if not ex.multiple and len(chosen) != 1:
                return CheckResult(ex.id, ex.kind, 0, ex.points, "incorrect", ["Choose exactly one option."])
            ok = _h(salt, ex.id, "mcq", ",".join(map(str, chosen))) == key["digest"]
            fb = [] if ok else (["Not fully right yet (the course grader gives partial credit)."]
                                if ex.multiple else ["That is not the right option; reread the question."])
            return CheckResult(ex.id, ex.kind, ex.points if ok else 0, ex.points,
                               "correct" if ok else "incorrect", fb)
        if ex.kind == "numeric":
            sub = _to_float_array(answer)
            if sub.size != 1:
                return CheckResult(ex.id, ex.kind, 0, ex.points, "incorrect",
                                   [f"Expected a single number, got an array of shape {_fmt_shape(sub.shape)}."])
            ok = self._match(float(sub.reshape(())), key["digest"], ())
            fb = [] if ok else [f"Not {ex.tolerance.describe()} of the expected value."]
            return CheckResult(ex.id, ex.kind, ex.points if ok else 0, ex.points,
                               "correct" if ok else "incorrect", fb)
        if ex.kind == "array":
            sub = _to_float_array(answer)
            shape = tuple(key["shape"])
            if sub.shape != shape:
                return CheckResult(ex.id, ex.kind, 0, ex.points, "incorrect",
                                   [f"Expected {ex.name} to have shape {_fmt_shape(shape)}, "
                                    f"got {_fmt_shape(sub.shape)}."])
            flat = sub.reshape(-1)
            mask = np.array([self._match(float(v), d, ("cell", i))
                             for i, (v, d) in enumerate(zip(flat, key["digests"]))], dtype=bool)
            return ex.score_mask(mask.reshape(shape))
        raise ValueError(f"no hashed check for kind {ex.kind}")  # pragma: no cover

    def _match(self, value: float, digest: str, prefix: tuple) -> bool:
        ex, salt = self.exercise, self.key["salt"]
        tag = "num" if not prefix else prefix[0]
        extra = list(prefix[1:])
        for b in ex.tolerance.candidates(value):
            if _h(salt, ex.id, tag, *extra, _bucket_text(b)) == digest:
                return True
        return False
