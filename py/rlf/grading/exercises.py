"""Exercise types: multiple choice, numeric, array/table and coding exercises.

Every exercise has an id (``s3-b4``, see :mod:`rlf.grading.ids`), a number of points
and a ``grade(answer, student_id=...) -> CheckResult`` method.  Exercises are plain
data: ``Exercise.from_spec(spec)`` builds one from the JSON/YAML spec that lives in a
cell's ``metadata.rlf`` (see AUTHORING.md) and ``to_spec()`` gives it back.

Randomised exercises name a *generator* ``gen(rng) -> dict`` and a *solver*
``solve(**params) -> answer`` as ``"module:function"`` references.  The generator is
shipped library code (:mod:`rlf.grading.generators`), so the same parameters are drawn in
the build, in the student's browser and in the grader; the solver
(:mod:`rlf.judge.solvers`) runs only in the build and the judge, never in the browser.
The answer of a randomised exercise is never typed in: it is ``solver(**params)``
with ``params = generator(rng_for(student_id, exercise_id))``.

Feedback never contains the expected value, and for hidden test cases neither the
inputs nor the test code; it says what was wrong (shape, sign, which rows are off,
which hidden case failed and with which exception).

>>> mc = MultipleChoice("s3-a1", ["SARSA", "Q-learning", "TD(0) prediction"], answer=[1],
...                     shuffle=False)
>>> mc.grade("B").status, mc.grade("Q-learning").status, mc.grade("A").status
('correct', 'correct', 'incorrect')
>>> num = Numeric("s3-b2", answer=10.0, points=2, comparison="sigfig", digits=3)
>>> num.grade(10.02).points, num.grade(10.2).points
(2.0, 0.0)
>>> arr = ArrayAnswer("s3-b3", answer=[[0, 1], [2, 3]], name="Q", labels=("s", "a"))
>>> r = arr.grade([[0, 1], [2, 30]])
>>> r.status, r.feedback[0]
('partial', '1 of 4 entries are off; check Q[s=1, a=1].')
"""

from __future__ import annotations

import copy
import importlib
import math
import re
import string
from dataclasses import dataclass, field

import numpy as np

from .digest import bucket_text, digest
from .ids import is_exercise_id, permutation_for, rng_for
from .results import CheckResult, status_for
from .tolerance import Tolerance

__all__ = [
    "MISSING",
    "Exercise",
    "MultipleChoice",
    "Numeric",
    "ArrayAnswer",
    "CodeExercise",
    "Case",
    "Rubric",
    "resolve",
    "is_unanswered",
    "EXERCISE_KINDS",
    "SECRET_KEYS",
    "FEEDBACK_MODES",
    "default_variable",
]


class _Missing:
    def __repr__(self):
        return "MISSING"

    def __bool__(self):
        return False


MISSING = _Missing()

#: spec keys that are answer keys: stripped from the student build, kept in the master.
SECRET_KEYS = ("answer", "hidden_cases", "solver", "mistakes")

#: when a student learns whether an answer is right (see Exercise.feedback)
FEEDBACK_MODES = ("on-submit", "instant")


def resolve(ref):
    """Turn ``"package.module:function"`` into the callable (callables pass through)."""
    if callable(ref):
        return ref
    if not isinstance(ref, str) or ":" not in ref:
        raise ValueError(f"expected 'module:function', got {ref!r}")
    mod, _, qual = ref.partition(":")
    obj = importlib.import_module(mod)
    for part in qual.split("."):
        obj = getattr(obj, part)
    if not callable(obj):
        raise TypeError(f"{ref} is not callable")
    return obj


def _ref(fn) -> str | None:
    if fn is None or isinstance(fn, str):
        return fn
    return f"{fn.__module__}:{fn.__qualname__}"


def default_variable(exercise_id: str) -> str:
    """``s3-b4`` -> ``ans_b4``: the variable an mcq/numeric/array answer cell assigns."""
    return "ans_" + exercise_id.split("-", 1)[1]


def is_unanswered(value) -> bool:
    return value is MISSING or value is None or value is Ellipsis


_LATER = "It is graded when you submit the notebook."


def _unanswered(ex, what="an answer") -> CheckResult:
    return CheckResult(ex.id, ex.kind, 0, ex.points, "unanswered",
                       [f"No answer yet: give {what}."], grade_id=ex.grade_id)


def _to_float_array(value) -> np.ndarray:
    """Freeze an answer into a fresh float64 array (never keeps the student's object)."""
    if isinstance(value, str):
        value = float(value.strip())
    arr = np.array(value, dtype=np.float64, copy=True)
    if arr.dtype != np.float64:  # pragma: no cover - defensive
        raise TypeError("not a float array")
    return arr


def _plain(x, _depth=0):
    """Freeze arbitrary return values into plain JSON-like data (arrays -> ndarray copies)."""
    if _depth > 20:
        raise ValueError("answer is nested too deeply")
    t = type(x)
    if x is None or t in (bool, int, float, str, complex):
        return x
    if isinstance(x, np.ndarray):
        if x.dtype.kind in "biuf":
            return np.array(x, dtype=np.float64 if x.dtype.kind == "f" else x.dtype, copy=True)
        return [_plain(v, _depth + 1) for v in x.tolist()]
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, bool):
        return bool(x)
    if isinstance(x, int):
        return int(x)
    if isinstance(x, float):
        return float(x)
    if isinstance(x, str):
        return str.__str__(x)
    if isinstance(x, (list, tuple)):
        return [_plain(v, _depth + 1) for v in list(x)]
    if isinstance(x, dict):
        return {str(k): _plain(v, _depth + 1) for k, v in dict(x).items()}
    if isinstance(x, (set, frozenset)):
        return sorted((_plain(v, _depth + 1) for v in x), key=repr)
    # anything array-like (e.g. a student object with __array__) becomes numbers or fails
    return np.array(x, dtype=np.float64, copy=True)


def _numeric_like(x) -> bool:
    if isinstance(x, bool):
        return False
    if isinstance(x, (int, float, np.ndarray)):
        return not isinstance(x, np.ndarray) or x.dtype.kind in "iuf"
    if isinstance(x, list):
        try:
            a = np.asarray(x, dtype=np.float64)
        except (TypeError, ValueError):
            return False
        return a.dtype.kind == "f"
    return False


def _fmt_shape(shape) -> str:
    return "(" + ", ".join(str(s) for s in shape) + ("," if len(shape) == 1 else "") + ")"


# =====================================================================================
CODE_PLACEHOLDER = "# YOUR CODE HERE\nraise NotImplementedError()"
TEXT_PLACEHOLDER = "YOUR ANSWER HERE"

#: rlf keys every exercise kind accepts (AUTHORING.md)
COMMON_SPEC_KEYS = frozenset({"kind", "exercise", "schema_version", "title", "open_book", "mistakes"})
_TOL_KEYS = frozenset({"comparison", "rtol", "atol", "digits"})
_RAND_KEYS = frozenset({"generator", "solver", "array_args"})


class Exercise:
    """Base class: one home per exercise kind.

    Each kind's class owns everything about it, and the pipeline dispatches through it:

    ============================  ===============================================  ==========
    what                          where                                            used by
    ============================  ===============================================  ==========
    its spec keys                 :attr:`SPEC_KEYS`                                metadata
    validation of a spec          :meth:`spec_problems`                            metadata
    the student's placeholder     :meth:`placeholder`                              assign
    what ships to students        :meth:`student_entry` (+ :meth:`digest_key`)     keys
    the formative check           :meth:`formative`                                check()
    the answer as plain data      :meth:`freeze` (student's runtime)               session
    the judging                   :attr:`RUN_FIELD`, :meth:`judge` (trusted)       judge
    ============================  ===============================================  ==========

    Subclasses implement :meth:`_grade`."""

    kind = "exercise"
    SPEC_KEYS: frozenset = COMMON_SPEC_KEYS
    #: where the judge finds the run's data for this kind: "answers" (the variable's value),
    #: "calls" (what the function returned on each case) or None (the submitted cell text)
    RUN_FIELD: str | None = "answers"

    def __init__(self, id: str, points: float = 1.0, *, generator=None, solver=None,
                 title: str | None = None, grade_id: str | None = None,
                 array_args=(), variable: str | None = None, feedback: str = "on-submit",
                 open_book: str | None = None, mistakes=None):
        if not is_exercise_id(id):
            raise ValueError(f"bad exercise id {id!r}; expected e.g. 's12-b4'")
        if solver is not None and generator is None and self.kind != "code":
            raise ValueError(f"{id}: a solver needs a generator (the parameters it solves for)")
        # (a generator without a solver is the student's copy: the solver stays with the judge)
        self.id = id
        self.points = float(points)
        self.generator = generator
        self.solver = solver
        self.title = title
        self.grade_id = grade_id or id
        self.array_args = tuple(array_args or ())
        self.variable = variable or default_variable(id)
        if feedback not in FEEDBACK_MODES:
            raise ValueError(f"{id}: feedback must be one of {', '.join(FEEDBACK_MODES)}, got {feedback!r}")
        # "on-submit" (default): the key never leaves the grader and the points are
        # authoritative; "instant": a digest of the key ships for check(), and the points
        # are advisory (a student can search the digest).
        self.feedback = feedback
        # Shipped course code answers this exercise (the library scan, tests/py/library_solver_scan.py,
        # or a composition an author found): why, in a sentence. The gradebook marks its points
        # open-book, so an instructor knows a student may have reached them by reading the library.
        if open_book is not None and (not isinstance(open_book, str) or not open_book.strip()):
            raise ValueError(f"{id}: open_book must say, in a sentence, what shipped code answers it")
        self.open_book = open_book
        # Known wrong answers with what they suggest went wrong (AUTHORING.md, "Mistakes"): judge
        # side only, like the key (SECRET_KEYS), so a student never sees the list.
        self.mistakes = [dict(m) for m in mistakes or []]

    # ---------------------------------------------------------------- mistakes
    MISTAKE_KINDS = ("mcq", "numeric", "array")

    def mistake_value(self, m: dict, student_id: str):
        """The wrong answer mistake ``m`` gives this student: its ``value``, or its ``rule``
        called with the student's parameters (as the solver is)."""
        if "rule" in m:
            return resolve(m["rule"])(**self.params(student_id))
        return m["value"]

    def _matches(self, m: dict, answer, student_id: str) -> bool:  # per kind
        return False

    def match_mistake(self, answer, student_id: str = "") -> dict | None:
        """The first listed mistake this (wrong) answer matches, or None."""
        for m in self.mistakes:
            try:
                if self._matches(m, answer, student_id):
                    return m
            except Exception:  # noqa: BLE001 - an answer a rule cannot compare with matches nothing
                continue
        return None

    @classmethod
    def mistake_problems(cls, spec: dict) -> list[str]:
        ms = spec.get("mistakes")
        if ms is None:
            return []
        if spec.get("kind") not in cls.MISTAKE_KINDS:
            return [f"mistakes are for {', '.join(cls.MISTAKE_KINDS)} exercises"]
        if not isinstance(ms, list) or not ms:
            return ["mistakes must be a non-empty list of {id, message, value|rule|option}"]
        out, seen = [], set()
        for k, m in enumerate(ms):
            where = f"mistakes[{k}]"
            if not isinstance(m, dict):
                out.append(f"{where} must be a mapping")
                continue
            mid = m.get("id")
            if not isinstance(mid, str) or not re.fullmatch(r"[a-z0-9][a-z0-9-]{0,39}", mid):
                out.append(f"{where}: id must be a short slug like 'no-discount'")
            elif mid in seen:
                out.append(f"{where}: id {mid!r} is listed twice")
            seen.add(mid)
            if not isinstance(m.get("message"), str) or not m["message"].strip():
                out.append(f"{where} ({mid}): needs a message for the student")
            how = [x for x in ("value", "rule", "option") if x in m]
            want = ("option",) if spec.get("kind") == "mcq" else ("value", "rule")
            if len(how) != 1 or how[0] not in want:
                out.append(f"{where} ({mid}): give exactly one of {' or '.join(want)}")
            elif how[0] == "rule" and spec.get("generator") is None:
                out.append(f"{where} ({mid}): a rule needs a randomised exercise (a generator); use value")
            elif how[0] == "value" and spec.get("generator") is not None:
                out.append(f"{where} ({mid}): a randomised exercise needs a rule (each student has other numbers)")
            unknown = set(m) - {"id", "message", "value", "rule", "option"}
            if unknown:
                out.append(f"{where} ({mid}): unknown keys {sorted(unknown)}")
        return out

    # ---------------------------------------------------------------- randomisation
    @property
    def randomised(self) -> bool:
        return self.generator is not None

    @property
    def personalised(self) -> bool:
        """Whether what a student sees depends on their id (parameters, option order)."""
        return self.randomised

    def raw_params(self, student_id: str) -> dict:
        if self.generator is None:
            return {}
        p = resolve(self.generator)(rng_for(student_id, self.id))
        if not isinstance(p, dict):
            raise TypeError(f"{self.id}: generator must return a dict of parameters")
        return p

    def _as_call_args(self, params: dict) -> dict:
        out = copy.deepcopy(params)
        for k in self.array_args:
            if k in out:
                out[k] = np.array(out[k], dtype=np.float64)
        return out

    def params(self, student_id: str) -> dict:
        """This student's parameters (``array_args`` converted to float arrays)."""
        return self._as_call_args(self.raw_params(student_id))

    def expected(self, student_id: str = ""):
        if self.solver is not None and self.generator is not None:
            return resolve(self.solver)(**self.params(student_id))
        return getattr(self, "answer", None)

    # ---------------------------------------------------------------- grading
    def grade(self, answer, student_id: str = "") -> CheckResult:
        if is_unanswered(answer):
            return _unanswered(self)
        try:
            res = self._grade(answer, student_id)
        except (TypeError, ValueError, OverflowError) as e:
            res = self._unreadable(e)
        res.grade_id = self.grade_id
        if self.mistakes and res.points < res.max_points - 1e-9 and res.status != "unanswered":
            m = self.match_mistake(answer, student_id)
            if m is not None:
                res.feedback.append(m["message"])
                res.details["mistake"] = m["id"]
        return res

    def _unreadable(self, e: Exception) -> CheckResult:
        return CheckResult(self.id, self.kind, 0, self.points, "incorrect",
                           [f"Could not read your answer: {type(e).__name__}: {e}"[:300]])

    def _grade(self, answer, student_id):  # pragma: no cover - abstract
        raise NotImplementedError

    # ---------------------------------------------------------------- the kind protocol
    @classmethod
    def placeholder(cls, variable: str) -> str:
        """What replaces the solution in the student build (mcq/numeric/array: the variable)."""
        return f"{variable} = ...  # YOUR ANSWER HERE"

    @classmethod
    def spec_problems(cls, spec: dict, *, source: bool, graded: bool) -> list[str]:
        """What is wrong with a spec of this kind (``source``: an instructor source, which
        must carry its key; ``graded``: the answer cell earns points)."""
        out = cls.mistake_problems(spec)
        if spec.get("feedback") == "instant" and spec.get("generator") is not None:
            out.append("a randomised exercise cannot have feedback: instant (its check would need the solver, "
                       "which stays with the grader); leave feedback on-submit")
        return out

    def student_entry(self) -> dict:
        """The spec as it ships in the student notebook's key cell: no key, no solver."""
        entry = self.to_spec(include_key=False)
        entry.pop("solver", None)
        return entry

    def instructor_entry(self) -> dict:
        """The spec as it ships in the instructor build's key cell: the plain key."""
        return self.to_spec(include_key=True)

    def digest_key(self, salt: str) -> dict | None:
        """The salted digest of the key that ships for instant feedback (None: nothing ships)."""
        return None

    def check_digest(self, answer, key: dict, student_id: str) -> CheckResult:  # pragma: no cover
        raise ValueError(f"no digest check for kind {self.kind}")

    def has_plain_key(self) -> bool:
        """The key is here in plain form (the instructor build, or the grader)."""
        return getattr(self, "answer", None) is not None or (self.randomised and self.solver is not None)

    def check_recorded(self, answer, student_id: str) -> CheckResult:
        """No key here: say whether the answer can be read, and that it is judged on submission."""
        return CheckResult(self.id, self.kind, 0, self.points, "recorded",
                           [f"Your answer is recorded. {_LATER}"])

    def formative(self, answer, student_id: str, key: dict | None = None) -> CheckResult:
        """What ``check()`` says in the student's notebook."""
        if is_unanswered(answer):
            return self.grade(answer, student_id)
        try:
            if key is not None:
                res = self.check_digest(answer, key, student_id)
            elif self.has_plain_key():
                try:
                    return self.grade(answer, student_id)
                except ImportError:  # an instructor build in the browser: the solver stays with the judge
                    res = self.check_recorded(answer, student_id)
                    res.feedback.append("(The solver of this exercise is not in the course's browser package, "
                                        "so its answer is checked by the grader only.)")
            else:
                res = self.check_recorded(answer, student_id)
        except (TypeError, ValueError, OverflowError) as e:
            res = self._unreadable(e)
        res.grade_id = self.grade_id
        return res

    @classmethod
    def freeze(cls, value) -> dict | None:
        """In the student's runtime: the answer variable's value as plain data for the judge
        (``{"value": ...}`` or ``{"unreadable": why}``; None when this kind has no variable)."""
        from .wire import to_wire

        try:
            return {"value": to_wire(value)}
        except BaseException as e:  # noqa: BLE001 - whatever the object does, it is not an answer
            return {"unreadable": f"{type(e).__name__}: {str(e)[:120]}"}

    def judge(self, data, student_id: str) -> CheckResult:
        """Trusted side: grade what the run reported (``data`` from :attr:`RUN_FIELD`)."""
        if isinstance(data, dict) and "value" in data:
            return self.grade(data["value"], student_id)
        if isinstance(data, dict) and "unreadable" in data:
            return CheckResult(self.id, self.kind, 0, self.points, "incorrect",
                               [f"Could not read your answer ({str(data['unreadable'])[:160]})."])
        return self.grade(MISSING, student_id)

    # ---------------------------------------------------------------- specs
    def to_spec(self, include_key: bool = True) -> dict:
        spec = {"kind": self.kind, "id": self.id, "points": self.points}
        if self.grade_id != self.id:
            spec["grade_id"] = self.grade_id
        if self.title:
            spec["title"] = self.title
        if self.generator is not None:
            spec["generator"] = _ref(self.generator)
        if self.solver is not None:
            spec["solver"] = _ref(self.solver)
        if self.array_args:
            spec["array_args"] = list(self.array_args)
        if self.kind in ("mcq", "numeric", "array"):
            spec["variable"] = self.variable
        if self.feedback != "on-submit":
            spec["feedback"] = self.feedback
        if self.open_book:
            spec["open_book"] = self.open_book
        if include_key and self.mistakes:
            spec["mistakes"] = [dict(m) for m in self.mistakes]
        spec.update(self._spec_extra(include_key))
        return spec

    def _spec_extra(self, include_key):
        return {}

    @staticmethod
    def from_spec(spec: dict) -> "Exercise":
        kind = spec.get("kind")
        cls = EXERCISE_KINDS.get(kind)
        if cls is None:
            raise ValueError(f"unknown exercise kind {kind!r}; expected one of {sorted(EXERCISE_KINDS)}")
        return cls._from_spec(spec)

    @classmethod
    def _common(cls, spec):
        return dict(
            id=spec["id"], points=float(spec.get("points", 1.0)),
            generator=spec.get("generator"), solver=spec.get("solver"),
            title=spec.get("title"), grade_id=spec.get("grade_id"),
            array_args=spec.get("array_args", ()), variable=spec.get("variable"),
            feedback=spec.get("feedback", "on-submit"), open_book=spec.get("open_book"),
            mistakes=spec.get("mistakes"),
        )

    def __repr__(self):
        return f"<{type(self).__name__} {self.id} ({self.points:g} pts)>"


# =====================================================================================
_LABELS = string.ascii_uppercase


class MultipleChoice(Exercise):
    """Single- or multiple-answer multiple choice, options shuffled per student.

    ``answer``: indices (0-based, in authoring order) or texts of the correct options.
    Students answer with option labels (``"B"``, ``["A", "D"]``, ``"A, D"``) as shown by
    :meth:`options_for` / ``show_choices``, or with the option texts.

    Partial credit for multiple-answer questions follows PrairieLearn's ``pl-checkbox``:
    ``PC`` (default): ``max(0, (right picks - wrong picks) / #correct)``;
    ``EDC``: share of options decided correctly; ``COV``: ``(right/#correct)*(right/#picked)``;
    ``none``: all or nothing.

    >>> mc = MultipleChoice("s3-a2", ["a", "b", "c", "d"], answer=[0, 2], multiple=True,
    ...                     shuffle=False, points=2)
    >>> [mc.grade(x).points for x in (["A", "C"], ["A"], ["A", "B"], ["A", "B", "C", "D"])]
    [2.0, 1.0, 0.0, 0.0]
    """

    kind = "mcq"

    def __init__(self, id, options, answer=None, *, multiple=False, shuffle=True,
                 partial_credit="PC", points=1.0, **kw):
        super().__init__(id, points, **kw)
        self.options = [str(o) for o in options]
        if len(self.options) < 2 or len(self.options) > len(_LABELS):
            raise ValueError(f"{id}: need between 2 and 26 options")
        self.multiple = bool(multiple)
        self.shuffle = bool(shuffle)
        if partial_credit not in ("PC", "EDC", "COV", "none"):
            raise ValueError(f"{id}: partial_credit must be PC, EDC, COV or none")
        self.partial_credit = partial_credit
        self.answer = None if answer is None else self._indices(answer)
        if self.answer is not None:
            if not self.answer:
                raise ValueError(f"{id}: at least one option must be correct")
            if not self.multiple and len(self.answer) != 1:
                raise ValueError(f"{id}: single-answer question needs exactly one correct option")

    def _indices(self, answer) -> list[int]:
        items = answer if isinstance(answer, (list, tuple, set)) else [answer]
        out = set()
        for a in items:
            if isinstance(a, int) and not isinstance(a, bool) and 0 <= a < len(self.options):
                out.add(a)
            elif isinstance(a, str) and a in self.options:
                out.add(self.options.index(a))
            else:
                raise ValueError(f"{self.id}: {a!r} is not an option index or option text")
        return sorted(out)

    @property
    def personalised(self) -> bool:
        return self.randomised or self.shuffle

    def order_for(self, student_id: str) -> list[int]:
        """Original option indices in the order this student sees them."""
        if not self.shuffle:
            return list(range(len(self.options)))
        return permutation_for(student_id, self.id, len(self.options))

    def options_for(self, student_id: str) -> list[tuple[str, str]]:
        return [(_LABELS[i], self.options[j]) for i, j in enumerate(self.order_for(student_id))]

    def label_for(self, option, student_id: str) -> str:
        """The label this student sees for an option (given by index or text)."""
        (idx,) = self._indices(option)
        return _LABELS[self.order_for(student_id).index(idx)]

    def selection(self, answer, student_id: str) -> tuple[list[int], list[str]]:
        """Map a student's answer to original option indices; also return problems."""
        if isinstance(answer, str):
            a = answer.strip()
            if a in self.options or a.casefold() in [o.casefold() for o in self.options]:
                items = [a]
            else:
                items = [p for p in a.replace(",", " ").replace(";", " ").split()]
                if len(items) == 1 and len(items[0]) > 1 and items[0].isalpha() and items[0].isupper():
                    items = list(items[0])
        elif isinstance(answer, (list, tuple, set, frozenset)):
            items = list(answer)
        else:
            return [], [f"Give the option label(s) as text, e.g. 'B' or ['A', 'C'] "
                        f"(got a {type(answer).__name__})."]
        order = self.order_for(student_id)
        folded = [o.casefold() for o in self.options]
        chosen, problems = set(), []
        n = len(self.options)
        if len(items) > 4 * n:
            return [], [f"{len(items)} labels given for {n} options: give each label at most once."]
        for it in items:
            if type(it) is not str:
                problems.append(f"{it!r} is not an option label.")
                continue
            t = it.strip()
            if len(t) == 1 and t.upper() in _LABELS[:n]:
                chosen.add(order[_LABELS.index(t.upper())])
            elif t.casefold() in folded:
                chosen.add(folded.index(t.casefold()))
            else:
                problems.append(f"{t!r} is not one of the options {_LABELS[0]}-{_LABELS[n - 1]}.")
        return sorted(chosen), problems

    def _grade(self, answer, student_id):
        chosen, problems = self.selection(answer, student_id)
        return self.score_selection(chosen, problems)

    def score_selection(self, chosen: list[int], problems=()) -> CheckResult:
        res = self._score_selection(chosen, problems)
        if chosen and not problems:
            # what was picked, in the author's words, for the class report's common wrong answers
            res.details["answer"] = [self.options[i][:80] for i in sorted(chosen)]
        return res

    def _score_selection(self, chosen: list[int], problems=()) -> CheckResult:
        fb = list(problems)
        if problems:
            return CheckResult(self.id, self.kind, 0, self.points, "incorrect", fb)
        if not chosen:
            return _unanswered(self, "at least one option label")
        correct = set(self.answer)
        picked = set(chosen)
        if not self.multiple:
            if len(picked) != 1:
                return CheckResult(self.id, self.kind, 0, self.points, "incorrect",
                                   ["Choose exactly one option."])
            ok = picked == correct
            return CheckResult(self.id, self.kind, self.points if ok else 0, self.points,
                               "correct" if ok else "incorrect",
                               [] if ok else ["That is not the right option; reread the question."])
        right, wrong = len(picked & correct), len(picked - correct)
        n, nc = len(self.options), len(correct)
        if self.partial_credit == "PC":
            frac = max(0.0, (right - wrong) / nc)
        elif self.partial_credit == "EDC":
            frac = (right + (n - nc - wrong)) / n
        elif self.partial_credit == "COV":
            frac = (right / nc) * (right / len(picked))
        else:
            frac = 1.0 if picked == correct else 0.0
        pts = round(self.points * frac, 6)
        st = status_for(pts, self.points)
        if st == "correct":
            fb = []
        elif st == "partial":
            fb = ["Partly right: some of your choices are wrong or some right options are missing."]
        else:
            fb = ["Not right yet: reconsider each option on its own."]
        return CheckResult(self.id, self.kind, pts, self.points, st, fb,
                           details={"selected": len(picked)})

    SPEC_KEYS = COMMON_SPEC_KEYS | {"variable", "options", "answer", "multiple", "shuffle", "partial_credit",
                                    "feedback"}

    @classmethod
    def spec_problems(cls, spec, *, source, graded):
        out = super().spec_problems(spec, source=source, graded=graded)
        if source and spec.get("answer") is None:
            out.append("mcq exercise needs 'answer' (indices or texts of the correct options)")
        for m in spec.get("mistakes") or []:
            if isinstance(m, dict) and "option" in m and source and spec.get("answer") is not None:
                try:
                    ex = cls._from_spec({**spec, "id": spec.get("id", "s0-a0"), "mistakes": None})
                    (idx,) = ex._indices(m["option"])
                    if idx in ex.answer:
                        out.append(f"mistake {m.get('id')!r} names a correct option")
                except (ValueError, TypeError, KeyError) as e:
                    out.append(f"mistake {m.get('id')!r}: {e}")
        return out

    def digest_key(self, salt):
        if self.answer is None:
            return None
        return {"salt": salt, "digest": digest(salt, self.id, "mcq", ",".join(map(str, self.answer)))}

    def _matches(self, m, answer, student_id):
        (idx,) = self._indices(m["option"])
        chosen, problems = self.selection(answer, student_id)
        return not problems and idx in chosen and idx not in set(self.answer or ())

    def _readable_selection(self, answer, student_id):
        """(chosen, None) or (None, the CheckResult for an answer that cannot be read)."""
        chosen, problems = self.selection(answer, student_id)
        if problems:
            return None, CheckResult(self.id, self.kind, 0, self.points, "incorrect", problems)
        if not chosen:
            return None, _unanswered(self, "at least one option label")
        if not self.multiple and len(chosen) != 1:
            return None, CheckResult(self.id, self.kind, 0, self.points, "incorrect", ["Choose exactly one option."])
        return chosen, None

    def check_digest(self, answer, key, student_id):
        chosen, bad = self._readable_selection(answer, student_id)
        if bad is not None:
            return bad
        ok = digest(key["salt"], self.id, "mcq", ",".join(map(str, chosen))) == key["digest"]
        fb = [] if ok else (["Not fully right yet (the course grader gives partial credit)."]
                            if self.multiple else ["That is not the right option; reread the question."])
        return CheckResult(self.id, self.kind, self.points if ok else 0, self.points,
                           "correct" if ok else "incorrect", fb)

    def check_recorded(self, answer, student_id):
        chosen, bad = self._readable_selection(answer, student_id)
        if bad is not None:
            return bad
        labels = ", ".join(self.label_for(i, student_id) for i in chosen)
        return CheckResult(self.id, self.kind, 0, self.points, "recorded", [f"Your answer: {labels}. {_LATER}"])

    def _spec_extra(self, include_key):
        d = {"options": list(self.options), "multiple": self.multiple, "shuffle": self.shuffle,
             "partial_credit": self.partial_credit}
        if include_key and self.answer is not None:
            d["answer"] = list(self.answer)
        return d

    @classmethod
    def _from_spec(cls, spec):
        kw = cls._common(spec)
        kw.pop("generator"), kw.pop("solver")
        return cls(options=spec["options"], answer=spec.get("answer"),
                   multiple=spec.get("multiple", False), shuffle=spec.get("shuffle", True),
                   partial_credit=spec.get("partial_credit", "PC"), **kw)


# =====================================================================================
def _key_problems(cls, spec, source) -> list[str]:
    """A numeric or array source needs its key: a fixed answer, or a generator and a solver."""
    has_gen = spec.get("generator") is not None
    out = []
    if source and not has_gen and spec.get("answer") is None:
        out.append(f"{cls.kind} exercise needs 'answer' or 'generator' + 'solver'")
    if source and has_gen and spec.get("solver") is None:
        out.append(f"a randomised {cls.kind} exercise needs a 'solver' (it computes each student's answer)")
    if source and not has_gen and spec.get("answer") is not None and not out:
        # a listed mistake that the key accepts would tell a right answer it is wrong
        try:
            ex = cls._from_spec({**spec, "id": spec.get("id", "s0-a0"), "mistakes": None})
            key = np.asarray(ex.answer, dtype=np.float64)
            for m in spec.get("mistakes") or []:
                if isinstance(m, dict) and "value" in m:
                    v = np.asarray(m["value"], dtype=np.float64)
                    if v.shape == key.shape and bool(np.all(ex.tolerance.ok_array(v, key))):
                        out.append(f"mistake {m.get('id')!r}: its value is within the tolerance of the key")
        except (ValueError, TypeError, KeyError) as e:
            out.append(f"mistakes: {e}")
    return out


def _digest_match(ex, value: float, want: str, salt: str, *prefix) -> bool:
    """Whether ``value`` is in a tolerance bucket next to the one the digest was made of (this
    accepts all the grader accepts, and values up to about twice the tolerance away)."""
    tag, extra = (prefix[0], list(prefix[1:])) if prefix else ("num", [])
    return any(digest(salt, ex.id, tag, *extra, bucket_text(b)) == want for b in ex.tolerance.candidates(value))


def _tolerance_kw(kw):
    return {k: kw.pop(k) for k in ("comparison", "rtol", "atol", "digits") if k in kw}


class Numeric(Exercise):
    """A single number, compared with a PrairieLearn-style :class:`Tolerance`.

    Either a fixed ``answer`` or a ``generator`` + ``solver`` pair (randomised).
    """

    kind = "numeric"

    def __init__(self, id, answer=None, *, points=1.0, tolerance: Tolerance | None = None, **kw):
        tol_kw = _tolerance_kw(kw)
        super().__init__(id, points, **kw)
        self.tolerance = tolerance or Tolerance.from_spec(tol_kw)
        self.answer = None if answer is None else float(answer)
        if self.answer is None and not self.randomised:
            pass  # a key-less spec (student build); grading needs a key

    def _grade(self, answer, student_id):
        if isinstance(answer, (bool, np.bool_)) or isinstance(answer, complex):
            raise TypeError("expected a real number")
        sub = _to_float_array(answer)
        if sub.size != 1:
            return CheckResult(self.id, self.kind, 0, self.points, "incorrect",
                               [f"Expected a single number, got an array of shape {_fmt_shape(sub.shape)}."])
        return self.compare(float(sub.reshape(())), float(self.expected(student_id)))

    def _matches(self, m, answer, student_id):
        sub = _to_float_array(answer)
        return sub.size == 1 and self.tolerance.ok(float(sub.reshape(())), float(self.mistake_value(m, student_id)))

    def compare(self, sub: float, true: float) -> CheckResult:
        # the answer (and, when the key differs per student, its ratio to the key) for the class
        # report's common wrong answers; never shown to the student
        seen = {"answer": sub} if math.isfinite(sub) else {}
        if seen and self.randomised and true != 0 and math.isfinite(true):
            seen["ratio"] = sub / true
        if self.tolerance.ok(sub, true):
            return CheckResult(self.id, self.kind, self.points, self.points, "correct", [], details=seen)
        return CheckResult(self.id, self.kind, 0, self.points, "incorrect",
                           self.hints(sub, true), details=seen)

    def hints(self, sub: float, true: float) -> list[str]:
        fb = [f"Not {self.tolerance.describe()} of the expected value."]
        if not math.isfinite(sub):
            fb.append("Your answer is not a finite number.")
        elif true != 0 and self.tolerance.ok(-sub, true):
            fb.append("Check the sign.")
        elif true != 0 and sub != 0:
            ratio = abs(sub / true)
            k = round(math.log10(ratio))
            if k != 0 and abs(math.log10(ratio) - k) < 0.02:
                fb.append("Off by a power of ten: check units and scaling.")
        return fb

    SPEC_KEYS = COMMON_SPEC_KEYS | _TOL_KEYS | _RAND_KEYS | {"variable", "answer", "feedback"}

    @classmethod
    def spec_problems(cls, spec, *, source, graded):
        return Exercise.spec_problems.__func__(cls, spec, source=source, graded=graded) + _key_problems(cls, spec, source)

    def digest_key(self, salt):
        if self.answer is None:
            return None
        return {"salt": salt, "digest": digest(salt, self.id, "num", bucket_text(self.tolerance.bucket(self.answer)))}

    def _one_number(self, answer):
        sub = _to_float_array(answer)
        if sub.size != 1:
            return None, CheckResult(self.id, self.kind, 0, self.points, "incorrect",
                                     [f"Expected a single number, got an array of shape {_fmt_shape(sub.shape)}."])
        return float(sub.reshape(())), None

    def check_digest(self, answer, key, student_id):
        x, bad = self._one_number(answer)
        if bad is not None:
            return bad
        ok = _digest_match(self, x, key["digest"], key["salt"])
        return CheckResult(self.id, self.kind, self.points if ok else 0, self.points, "correct" if ok else "incorrect",
                           [] if ok else [f"Not {self.tolerance.describe()} of the expected value."])

    def check_recorded(self, answer, student_id):
        x, bad = self._one_number(answer)
        if bad is not None:
            return bad
        if not math.isfinite(x):
            return CheckResult(self.id, self.kind, 0, self.points, "incorrect", ["Your answer is not a finite number."])
        return CheckResult(self.id, self.kind, 0, self.points, "recorded", [f"Your answer is a number. {_LATER}"])

    def _spec_extra(self, include_key):
        d = self.tolerance.to_spec()
        if include_key and self.answer is not None:
            d["answer"] = self.answer
        return d

    @classmethod
    def _from_spec(cls, spec):
        return cls(answer=spec.get("answer"), tolerance=Tolerance.from_spec(spec),
                   **cls._common(spec))


# =====================================================================================
class ArrayAnswer(Exercise):
    """An array / table of numbers (a value function, a Q-table...).

    Checks the shape first, then every entry with ``tolerance``; feedback names rows
    (first-axis labels) with wrong entries but never the expected values.
    ``partial="proportional"`` (default) gives points for the share of correct entries,
    ``partial="none"`` all or nothing.
    """

    kind = "array"

    def __init__(self, id, answer=None, *, points=1.0, shape=None, name="x", labels=None,
                 partial="proportional", tolerance: Tolerance | None = None, **kw):
        tol_kw = _tolerance_kw(kw)
        super().__init__(id, points, **kw)
        self.tolerance = tolerance or Tolerance.from_spec(tol_kw)
        self.answer = None if answer is None else np.array(answer, dtype=np.float64)
        if shape is None and self.answer is not None:
            shape = self.answer.shape
        self.shape = None if shape is None else tuple(int(s) for s in shape)
        self.name = name
        self.labels = tuple(labels) if labels else None
        if partial not in ("proportional", "none"):
            raise ValueError(f"{id}: partial must be 'proportional' or 'none'")
        self.partial = partial

    def _index_text(self, idx) -> str:
        if self.labels and len(self.labels) >= len(idx):
            inner = ", ".join(f"{self.labels[k]}={i}" for k, i in enumerate(idx))
        else:
            inner = ", ".join(str(i) for i in idx)
        return f"{self.name}[{inner}]"

    def _grade(self, answer, student_id):
        sub = _to_float_array(answer)
        true = np.asarray(self.expected(student_id), dtype=np.float64)
        return self.compare(sub, true)

    def _matches(self, m, answer, student_id):
        sub = _to_float_array(answer)
        wrong = np.asarray(self.mistake_value(m, student_id), dtype=np.float64)
        return sub.shape == wrong.shape and bool(np.all(self.tolerance.ok_array(sub, wrong)))

    def compare(self, sub: np.ndarray, true: np.ndarray) -> CheckResult:
        if sub.shape != true.shape:
            hint = ""
            if sub.size == true.size:
                hint = " (same number of entries: reshape it)"
            return CheckResult(self.id, self.kind, 0, self.points, "incorrect",
                               [f"Expected {self.name} to have shape {_fmt_shape(true.shape)}, "
                                f"got {_fmt_shape(sub.shape)}{hint}."])
        ok = self.tolerance.ok_array(sub, true)
        return self.score_mask(ok, n_nonfinite=int(np.sum(~np.isfinite(sub) & np.isfinite(true))))

    def score_mask(self, ok: np.ndarray, n_nonfinite: int = 0) -> CheckResult:
        n, bad = ok.size, int(ok.size - np.count_nonzero(ok))
        if bad == 0:
            return CheckResult(self.id, self.kind, self.points, self.points, "correct", [])
        frac = (n - bad) / n if self.partial == "proportional" else 0.0
        pts = round(self.points * frac, 6)
        wrong = [tuple(int(i) for i in ix) for ix in np.argwhere(~ok)]
        if ok.ndim == 0:
            where = "the value is off"
        elif bad <= 2 or ok.ndim == 1:
            where = "check " + ", ".join(self._index_text(ix) for ix in wrong[:3])
            if bad > 3:
                where += ", ..."
        else:
            rows: dict[int, int] = {}
            for ix in wrong:
                rows[ix[0]] = rows.get(ix[0], 0) + 1
            worst = sorted(rows, key=lambda r: (-rows[r], r))[:3]
            first = self.labels[0] if self.labels else None
            parts = [f"{self.name}[{first + '=' if first else ''}{r}]" for r in worst]
            where = "check " + ", ".join(parts) + (", ..." if len(rows) > 3 else "")
        fb = [f"{bad} of {n} entries are off; {where}" + ("" if where.endswith(".") else ".")]
        if n_nonfinite:
            fb.append(f"{n_nonfinite} entries are NaN or infinite.")
        fb.append(f"Entries must be {self.tolerance.describe()}.")
        return CheckResult(self.id, self.kind, pts, self.points, status_for(pts, self.points), fb,
                           details={"wrong_entries": bad, "entries": n})

    SPEC_KEYS = COMMON_SPEC_KEYS | _TOL_KEYS | _RAND_KEYS | {"variable", "answer", "shape", "name", "labels",
                                                            "partial", "feedback"}
    spec_problems = classmethod(Numeric.spec_problems.__func__)  # the same rules: a key, or generator + solver

    def digest_key(self, salt):
        if self.answer is None:
            return None
        return {"salt": salt, "shape": list(self.answer.shape),
                "digests": [digest(salt, self.id, "cell", i, bucket_text(self.tolerance.bucket(v)))
                            for i, v in enumerate(self.answer.reshape(-1))]}

    def _shaped(self, answer, shape):
        sub = _to_float_array(answer)
        if shape is not None and sub.shape != tuple(shape):
            return None, CheckResult(self.id, self.kind, 0, self.points, "incorrect",
                                     [f"Expected {self.name} to have shape {_fmt_shape(tuple(shape))}, "
                                      f"got {_fmt_shape(sub.shape)}."])
        return sub, None

    def check_digest(self, answer, key, student_id):
        sub, bad = self._shaped(answer, key["shape"])
        if bad is not None:
            return bad
        mask = np.array([_digest_match(self, float(v), d, key["salt"], "cell", i)
                         for i, (v, d) in enumerate(zip(sub.reshape(-1), key["digests"]))], dtype=bool)
        return self.score_mask(mask.reshape(sub.shape))

    def check_recorded(self, answer, student_id):
        sub, bad = self._shaped(answer, self.shape)
        if bad is not None:
            return bad
        if not np.all(np.isfinite(sub)):
            return CheckResult(self.id, self.kind, 0, self.points, "incorrect", ["Your answer is not a finite number."])
        return CheckResult(self.id, self.kind, 0, self.points, "recorded",
                           [f"Your answer is an array of shape {_fmt_shape(sub.shape)}. {_LATER}"])

    def _spec_extra(self, include_key):
        d = dict(self.tolerance.to_spec())
        d.update({"name": self.name, "partial": self.partial})
        if self.shape is not None:
            d["shape"] = list(self.shape)
        if self.labels:
            d["labels"] = list(self.labels)
        if include_key and self.answer is not None:
            d["answer"] = self.answer.tolist()
        return d

    @classmethod
    def _from_spec(cls, spec):
        return cls(answer=spec.get("answer"), shape=spec.get("shape"),
                   name=spec.get("name", "x"), labels=spec.get("labels"),
                   partial=spec.get("partial", "proportional"),
                   tolerance=Tolerance.from_spec(spec), **cls._common(spec))


# =====================================================================================
@dataclass
class Case:
    """One test case of a coding exercise.

    Inputs are ``args``/``kwargs``, or ``seed`` (then ``kwargs = generator(rng(seed))``).
    ``expected`` is optional: when absent the exercise's ``solver`` computes it.
    """

    args: list = field(default_factory=list)
    kwargs: dict = field(default_factory=dict)
    seed: int | None = None
    expected: object = None
    points: float = 1.0
    hint: str | None = None
    label: str | None = None

    @classmethod
    def from_spec(cls, d: dict) -> "Case":
        unknown = set(d) - {"args", "kwargs", "seed", "expected", "points", "hint", "label"}
        if unknown:
            raise ValueError(f"unknown test-case keys {sorted(unknown)}")
        return cls(list(d.get("args", [])), dict(d.get("kwargs", {})), d.get("seed"),
                   d.get("expected"), float(d.get("points", 1.0)), d.get("hint"), d.get("label"))

    def to_spec(self) -> dict:
        d = {}
        if self.args:
            d["args"] = _jsonable(self.args)
        if self.kwargs:
            d["kwargs"] = _jsonable(self.kwargs)
        if self.seed is not None:
            d["seed"] = int(self.seed)
        if self.expected is not None:
            d["expected"] = _jsonable(self.expected)
        if self.points != 1.0:
            d["points"] = self.points
        if self.hint:
            d["hint"] = self.hint
        if self.label:
            d["label"] = self.label
        return d


def _jsonable(x):
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, dict):
        return {k: _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    return x


class CodeExercise(Exercise):
    """A function the student writes, checked by calling it on test cases.

    ``cases`` are public (shipped to students; their inputs may be shown in feedback),
    ``hidden_cases`` are secret (stripped from the student build; feedback names only
    "hidden case 3" and the kind of failure).  The authoritative grade uses
    ``hidden_cases`` (or ``cases`` when there are none); formative checks use ``cases``.
    With ``forbid_mutation`` a function that modifies its inputs in place fails the case.
    """

    kind = "code"
    SPEC_KEYS = COMMON_SPEC_KEYS | _TOL_KEYS | _RAND_KEYS | {"function", "cases", "hidden_cases", "forbid_mutation",
                                                            "check_args", "driver"}
    RUN_FIELD = "calls"

    @classmethod
    def placeholder(cls, variable):
        return CODE_PLACEHOLDER

    @classmethod
    def spec_problems(cls, spec, *, source, graded):
        out = []
        has_gen = spec.get("generator") is not None
        public = spec.get("cases", [])
        if graded:
            hidden = spec.get("hidden_cases") if source else None
            if source and not hidden and not public:
                out.append("a graded code exercise needs 'hidden_cases' (or public 'cases')")
            cases = (hidden or []) + public
            if any(c.get("expected") is None for c in cases) and spec.get("solver") is None:
                out.append("cases without 'expected' need a 'solver'")
            if any(c.get("seed") is not None for c in cases) and not has_gen:
                out.append("seeded cases need a 'generator'")
        if not source and public and any(c.get("expected") is None for c in public) and spec.get("solver") is None:
            out.append("public cases without 'expected' need a 'solver'")
        ref = spec.get("driver")
        if ref is not None:
            if not isinstance(ref, str) or ":" not in ref:
                out.append(f"rlf.driver must be 'package.module:function', got {ref!r}")
            elif ref.startswith("rlf.judge."):
                out.append("rlf.driver runs in the student's interpreter: it cannot come from rlf.judge, "
                           "which the student wheel leaves out (a solver least of all)")
        return out

    def student_entry(self):
        # public cases are public: their expected results are worked out here, at build time,
        # so that check() needs no solver in the student's runtime
        entry = super().student_entry()
        if self.cases:
            entry["cases"] = [dict(c.to_spec(), expected=_jsonable(self.expected_for(c))) for c in self.cases]
        return entry

    def instructor_entry(self):
        entry = super().instructor_entry()
        if self.cases:  # worked out here too: the browser has no solvers
            entry["cases"] = [dict(c.to_spec(), expected=_jsonable(self.expected_for(c))) for c in self.cases]
        return entry

    def formative(self, answer, student_id, key=None):
        return self.grade(answer, student_id, which="public")

    @classmethod
    def freeze(cls, value):
        return None  # the function itself stays in the run; its results come from the calls

    def judge(self, data, student_id):
        if not isinstance(data, dict) or data.get("missing"):
            return self.grade(MISSING, student_id)
        if "not_callable" in data:
            return CheckResult(self.id, self.kind, 0, self.points, "incorrect",
                               [f"{self.function} should be a function, got a {str(data['not_callable'])[:60]}."])
        if "skipped" in data:
            return CheckResult(self.id, self.kind, 0, self.points, "error",
                               ["Calling your function on the test cases did not finish in time, or ran out of memory."])
        return self.score(data.get("records"), "hidden")

    def __init__(self, id, function: str, *, cases=(), hidden_cases=None, points=1.0,
                 forbid_mutation=False, tolerance: Tolerance | None = None, check_args=(),
                 driver=None, **kw):
        tol_kw = _tolerance_kw(kw)
        kw.pop("variable", None)
        super().__init__(id, points, **kw)
        if not function or not str(function).isidentifier():
            raise ValueError(f"{id}: 'function' must be the name of the function to define")
        self.function = str(function)
        self.variable = self.function
        self.tolerance = tolerance or Tolerance.from_spec(tol_kw or {"rtol": 1e-6, "atol": 1e-9})
        self.cases = [c if isinstance(c, Case) else Case.from_spec(c) for c in cases]
        self.hidden_cases = (None if hidden_cases is None else
                             [c if isinstance(c, Case) else Case.from_spec(c) for c in hidden_cases])
        self.forbid_mutation = bool(forbid_mutation)
        # arguments (names, or positions as "0", "1", ...) whose state after the call is part
        # of the result: for functions that update an array in place
        self.check_args = tuple(str(a) for a in (check_args or ()))
        # "module:function" called as driver(student_function, *args, **kwargs) -> plain data,
        # for what is not one call (a class to step through, a rollout); public code, it runs
        # in the student's interpreter. The solver then returns the reference result directly.
        self.driver = driver
        if self.driver is not None and self.check_args:
            raise ValueError(f"{id}: give either a driver or check_args, not both")

    # ------------------------------------------------------------------ inputs
    def case_inputs(self, case: Case) -> tuple[list, dict]:
        if case.seed is not None:
            if self.generator is None:
                raise ValueError(f"{self.id}: a seeded case needs a generator")
            rng = np.random.Generator(np.random.PCG64(int(case.seed)))
            params = resolve(self.generator)(rng)
            return list(copy.deepcopy(case.args)), self._as_call_args({**params, **case.kwargs})
        args = [np.array(a, dtype=np.float64) if i in self.array_args else copy.deepcopy(a)
                for i, a in enumerate(case.args)]
        return args, self._as_call_args(case.kwargs)

    def _expected_for(self, case: Case, args, kwargs):
        if case.expected is not None:
            return _plain(case.expected)
        if self.solver is None:
            raise ValueError(f"{self.id}: case without 'expected' needs a solver")
        return _plain(resolve(self.solver)(*copy.deepcopy(args), **copy.deepcopy(kwargs)))

    # ------------------------------------------------------------------ grading
    def cases_for(self, which: str = "hidden") -> tuple[list[Case], bool]:
        """The cases a grade uses and whether they are the hidden ones."""
        hidden = which == "hidden" and self.hidden_cases is not None
        return (self.hidden_cases if hidden else self.cases), hidden

    def run_case(self, fn, args, kwargs, driver=None) -> dict:
        """Phase 1, in the student's interpreter: call the student's ``fn`` on one case's
        inputs and return what happened as plain data (:mod:`rlf.grading.wire`): what it
        returned (with ``check_args``: also those arguments after the call), which inputs it
        changed, or which exception it raised.  No expected value is needed or known here."""
        from .wire import WireError, to_wire

        pristine = (copy.deepcopy(args), copy.deepcopy(kwargs))
        try:
            if driver is not None:
                observed = driver(fn, *args, **kwargs)
            else:
                out = fn(*args, **kwargs)
                observed = out if not self.check_args else [out] + [self._arg(args, kwargs, n) for n in self.check_args]
            mutated = self._mutated(pristine, (args, kwargs))
        except BaseException as e:  # noqa: BLE001 - SystemExit etc. count as failures
            return {"raised": type(e).__name__[:80], "message": str(e)[:160] if not isinstance(e, NotImplementedError) else ""}
        try:
            return {"out": to_wire(observed), "mutated": mutated}
        except (WireError, RecursionError, TypeError, ValueError, OverflowError) as e:
            return {"unreadable": f"{type(e).__name__}: {str(e)[:120]}"}

    @staticmethod
    def _arg(args, kwargs, name):
        if isinstance(name, int) or (isinstance(name, str) and name.isdigit()):
            return args[int(name)]
        return kwargs[name]

    def expected_for(self, case: Case) -> object:
        """The reference result of one case (trusted side: solvers are not in the student wheel)."""
        args, kwargs = self.case_inputs(case)
        if case.expected is not None:
            return _plain(case.expected)
        if self.solver is None:
            raise ValueError(f"{self.id}: case without 'expected' needs a solver")
        a, k = copy.deepcopy(args), copy.deepcopy(kwargs)
        out = resolve(self.solver)(*a, **k)
        if self.check_args and self.driver is None:
            out = [out] + [self._arg(a, k, n) for n in self.check_args]
        return _plain(out)

    def grade(self, answer, student_id: str = "", which: str = "hidden") -> CheckResult:
        """Run and score in one process (the formative ``check`` on public cases, and tests);
        ``answer`` is the student's function, ``which`` is 'hidden' or 'public'."""
        from .wire import from_wire

        if is_unanswered(answer):
            return _unanswered(self, f"a function named {self.function}")
        if not callable(answer):
            return CheckResult(self.id, self.kind, 0, self.points, "incorrect",
                               [f"{self.function} should be a function, got a "
                                f"{type(answer).__name__}."], grade_id=self.grade_id)
        cases, _ = self.cases_for(which)
        driver = resolve(self.driver) if self.driver else None
        records = []
        for case in cases:
            args, kwargs = self.case_inputs(case)
            records.append(from_wire(self.run_case(answer, args, kwargs, driver)))
        return self.score(records, which)

    def score(self, records: list, which: str = "hidden") -> CheckResult:
        """Phase 2, trusted: compare the records of :meth:`run_case` (one per case, in
        order) with the reference results.  ``records`` may come from anywhere; anything
        malformed counts as a failed case."""
        cases, hidden = self.cases_for(which)
        if not cases:
            return CheckResult(self.id, self.kind, 0, self.points, "error",
                               ["No test cases are available for this exercise."],
                               grade_id=self.grade_id)
        if not isinstance(records, list) or len(records) != len(cases):
            records = [None] * len(cases)
        got, total, fb, statuses = 0.0, 0.0, [], []
        for i, (case, rec) in enumerate(zip(cases, records), start=1):
            total += case.points
            name = f"{'hidden' if hidden else 'public'} case {i}"
            if case.label and not hidden:
                name += f" ({case.label})"
            if not isinstance(rec, dict):
                statuses.append("error")
                fb.append(f"{name}: no result came back for it.")
                continue
            if "raised" in rec:
                if rec.get("raised") == "NotImplementedError":
                    statuses.append("unanswered")
                    fb.append(f"{name}: {self.function} is not implemented yet.")
                else:
                    statuses.append("error")
                    msg = str(rec.get("message") or "")[:160]
                    fb.append(f"{name}: your function raised {str(rec.get('raised'))[:80]}"
                              + (f": {msg}" if msg else "") + ".")
                continue
            if "out" not in rec:
                statuses.append("error")
                why = str(rec.get("unreadable") or "no result")[:160]
                fb.append(f"{name}: what your function returned could not be read ({why}).")
                continue
            try:
                problem = self._compare(rec["out"], self.expected_for(case), parts=self._part_names())
            except Exception as e:  # noqa: BLE001 - a result too odd to compare is a wrong one
                problem = f"what your function returned could not be compared ({type(e).__name__})"
            mutated = rec.get("mutated") if isinstance(rec.get("mutated"), list) else []
            if problem is None and mutated and self.forbid_mutation:
                problem = f"it modified its input {', '.join(str(m)[:40] for m in mutated[:5])} in place"
            if problem is None:
                got += case.points
                statuses.append("ok")
            else:
                statuses.append("fail")
                line = f"{name}: {problem}"
                if not hidden:
                    args, kwargs = self.case_inputs(case)
                    line += f" (inputs: {self._show_inputs(args, kwargs)})"
                if case.hint:
                    line += f". Hint: {case.hint}"
                fb.append(line + ("" if line.endswith(".") else "."))
        pts = round(self.points * got / total, 6) if total else 0.0
        if all(s == "unanswered" for s in statuses):
            st = "unanswered"
        else:
            st = status_for(pts, self.points)
            if st == "incorrect" and all(s in ("error", "unanswered") for s in statuses):
                st = "error"
        passed = sum(s == "ok" for s in statuses)
        head = [f"{passed} of {len(cases)} {'hidden' if hidden else 'public'} test cases pass."]
        if st == "unanswered":
            head, fb = [f"{self.function} is not implemented yet."], []
        return CheckResult(self.id, self.kind, pts, self.points, st,
                           head + (fb[:12] if st != "correct" else []), grade_id=self.grade_id,
                           details={"cases": len(cases), "passed": passed})

    @staticmethod
    def _mutated(before, after) -> list[str]:
        names = []
        (a0, k0), (a1, k1) = before, after
        for i, (x, y) in enumerate(zip(a0, a1)):
            if not _same(x, y):
                names.append(f"argument {i + 1}")
        for k in k0:
            if not _same(k0[k], k1.get(k)):
                names.append(f"'{k}'")
        return names

    def _part_names(self):
        if self.check_args and self.driver is None:
            return ["the returned value"] + [f"{n if not str(n).isdigit() else 'argument ' + str(int(n) + 1)} "
                                             "after the call" for n in self.check_args]
        return None

    def _compare(self, out, expected, _where: str = "", parts=None) -> str | None:
        """What is wrong with ``out`` against ``expected`` (None when it matches): numbers
        and arrays within the tolerance, lists and dicts part by part, the rest exactly."""
        at = f" in {_where}" if _where else ""
        if _numeric_like(expected):
            if out is None:
                return "your function returned None (did you forget `return`?)" if not _where else f"None{at}"
            if isinstance(out, (bool, str, dict)):
                return f"expected numbers{at}, got a {type(out).__name__}"
            try:
                o = np.asarray(out, dtype=np.float64)
            except (TypeError, ValueError, OverflowError):
                return f"expected numbers{at}, your function returned a {type(out).__name__}"
            e = np.asarray(expected, dtype=np.float64)
            if o.shape != e.shape:
                return (f"returned shape {_fmt_shape(o.shape)}{at} but shape {_fmt_shape(e.shape)} "
                        "was expected")
            ok = self.tolerance.ok_array(o, e)
            if not ok.all():
                return (f"wrong value{at}" if ok.ndim == 0 else
                        f"{int(ok.size - ok.sum())} of {ok.size} entries are wrong{at}")
            return None
        if isinstance(expected, list):
            if isinstance(out, np.ndarray):
                out = out.tolist() if out.ndim else out.item()
            if not isinstance(out, list):
                return f"expected a sequence of {len(expected)} results{at}, got a {type(out).__name__}"
            if len(out) != len(expected):
                return f"expected {len(expected)} results{at}, got {len(out)}"
            for i, (o, e) in enumerate(zip(out, expected)):
                name = parts[i] if parts and not _where and i < len(parts) else f"part {i + 1}"
                p = self._compare(o, e, f"{_where}[{i}]" if _where else name)
                if p is not None:
                    return p
            return None
        if isinstance(expected, dict):
            if not isinstance(out, dict) or set(out) != set(expected):
                return f"expected a dict with keys {sorted(expected)}{at}"
            for k in expected:
                p = self._compare(out[k], expected[k], f"{_where}[{k!r}]" if _where else repr(k))
                if p is not None:
                    return p
            return None
        if isinstance(expected, bool) or not isinstance(expected, (int, float)):
            if _plain_equal(out, expected):
                return None
            return f"wrong result{at}" if type(out) is type(expected) else (
                f"returned a {type(out).__name__}{at}, expected a {type(expected).__name__}")
        return None

    def _show_inputs(self, args, kwargs) -> str:
        parts = [_short(a) for a in args] + [f"{k}={_short(v)}" for k, v in kwargs.items()]
        return ", ".join(parts)

    def _spec_extra(self, include_key):
        d = {"function": self.function, "forbid_mutation": self.forbid_mutation}
        if self.check_args:
            d["check_args"] = list(self.check_args)
        if self.driver is not None:
            d["driver"] = _ref(self.driver)
        d.update(self.tolerance.to_spec())
        if self.cases:
            d["cases"] = [c.to_spec() for c in self.cases]
        if include_key and self.hidden_cases is not None:
            d["hidden_cases"] = [c.to_spec() for c in self.hidden_cases]
        return d

    @classmethod
    def _from_spec(cls, spec):
        return cls(function=spec.get("function"), cases=spec.get("cases", ()),
                   hidden_cases=spec.get("hidden_cases"),
                   forbid_mutation=spec.get("forbid_mutation", False),
                   check_args=spec.get("check_args", ()), driver=spec.get("driver"),
                   tolerance=Tolerance.from_spec(spec) if "comparison" in spec or "rtol" in spec
                   else None, **cls._common(spec))


def _same(x, y) -> bool:
    try:
        if isinstance(x, np.ndarray) or isinstance(y, np.ndarray):
            return (isinstance(x, np.ndarray) and isinstance(y, np.ndarray)
                    and x.shape == y.shape and bool(np.array_equal(x, y, equal_nan=True)))
        return _plain_equal(_plain(x), _plain(y))
    except Exception:  # noqa: BLE001
        return False


def _plain_equal(a, b) -> bool:
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        try:
            return bool(np.array_equal(np.asarray(a), np.asarray(b)))
        except Exception:  # noqa: BLE001
            return False
    if type(a) is not type(b) and not (
        isinstance(a, (int, float)) and isinstance(b, (int, float))
        and not isinstance(a, bool) and not isinstance(b, bool)
    ):
        return False
    if isinstance(a, list):
        return len(a) == len(b) and all(_plain_equal(x, y) for x, y in zip(a, b))
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_plain_equal(a[k], b[k]) for k in a)
    return a == b


def _short(x, n=60) -> str:
    if isinstance(x, np.ndarray):
        x = x.tolist()
    s = repr(x)
    return s if len(s) <= n else s[: n - 3] + "..."


# =====================================================================================
class Rubric(Exercise):
    """A free-text / open answer graded by a human; the autograder records it only."""

    kind = "rubric"
    RUN_FIELD = None  # judged on the submitted cell's text

    @classmethod
    def placeholder(cls, variable):
        return "# YOUR ANSWER HERE"

    def formative(self, answer, student_id, key=None):
        return self.grade(answer, student_id)

    @classmethod
    def freeze(cls, value):
        return None

    def judge(self, data, student_id):
        return self.grade(data if isinstance(data, str) else "", student_id)

    def __init__(self, id, *, points=1.0, **kw):
        kw.pop("generator", None), kw.pop("solver", None)
        super().__init__(id, points, **kw)

    def grade(self, answer, student_id: str = "") -> CheckResult:
        text = "" if is_unanswered(answer) else str(answer)
        blank = not text.strip() or text.strip() in ("YOUR ANSWER HERE", "# YOUR ANSWER HERE")
        return CheckResult(self.id, self.kind, 0, self.points, "unanswered" if blank else "manual",
                           ["Awaiting a mark from an instructor."] if not blank else ["No answer yet."],
                           grade_id=self.grade_id, details={"response": text[:5000]})

    @classmethod
    def _from_spec(cls, spec):
        kw = cls._common(spec)
        return cls(**kw)


EXERCISE_KINDS = {
    "mcq": MultipleChoice,
    "numeric": Numeric,
    "array": ArrayAnswer,
    "code": CodeExercise,
    "rubric": Rubric,
}
