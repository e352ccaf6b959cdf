"""Result dataclasses and the versioned result schema ``rlf.grade/1``.

A :class:`CheckResult` is the outcome of grading one exercise (or one test cell);
a :class:`Verdict` is a finding about the submission as a whole (structure, tampering,
runtime errors); a :class:`GradeReport` bundles both for one student and one lesson.
All three round-trip through plain JSON (``to_dict`` / ``from_dict``), and
:func:`validate_report` checks a decoded report by hand (no jsonschema dependency).

Feedback strings never contain the expected answer or hidden-test code; grading code
puts only *what* was wrong there ("3 of 16 entries are off; check Q[s=2]").

>>> r = CheckResult("s3-b1", "numeric", points=2, max_points=2, status="correct")
>>> CheckResult.from_dict(r.to_dict()) == r
True
>>> rep = GradeReport(lesson="s3", student="alice", results=[r])
>>> rep.points, rep.max_points, rep.to_dict()["schema"]
(2.0, 2.0, 'rlf.grade/1')
>>> validate_report(rep.to_dict())
[]
"""

from __future__ import annotations

import html
import json
import math
import re
from dataclasses import asdict, dataclass, field

from .ids import HIDDEN_RE, printable

SCHEMA = "rlf.grade/1"

STATUSES = (
    "correct",  # full points
    "partial",  # some points
    "incorrect",  # zero points, an answer was given
    "unanswered",  # placeholder / Ellipsis / NotImplementedError left in place
    "error",  # the answer or the student's function raised
    "missing",  # the answer cell is gone from the submission (deleted, retyped, metadata stripped)
    "manual",  # needs a human (rubric); points stay 0 until graded
    "tampered",  # the run was compromised; points forced to 0
    "recorded",  # formative only: a readable answer, judged when the notebook is submitted
)
SEVERITIES = ("info", "warning", "error", "tamper")

__all__ = ["SCHEMA", "STATUSES", "SEVERITIES", "CheckResult", "Verdict", "GradeReport",
           "validate_report", "status_for", "clean_data", "json_text"]


_JSON_HIDDEN_RE = re.compile(HIDDEN_RE.pattern.replace("[\\U00000000-\\U0000001f", "[", 1))


def _json_escape(m) -> str:
    c = ord(m.group())
    if c < 0x10000:
        return f"\\u{c:04x}"
    c -= 0x10000
    return f"\\u{0xD800 + (c >> 10):04x}\\u{0xDC00 + (c & 0x3FF):04x}"


def json_text(data, **kw) -> str:
    """``json.dumps(data, ensure_ascii=False, **kw)`` with every control, format and separator
    character (not only the C0 ones json escapes) written as a ``\\u`` escape: the same data,
    but a file no student text can colour, reorder or break into lines when it is shown.

    >>> json_text({"id": "bob\\u202e\\x9b", "ok": "é"})
    '{"id": "bob\\\\u202e\\\\u009b", "ok": "é"}'
    """
    # json.dumps escapes C0 inside strings itself; the raw ones left are its indentation
    return _JSON_HIDDEN_RE.sub(_json_escape, json.dumps(data, ensure_ascii=False, **kw))


def clean_data(x):
    """``x`` with every text valid UTF-8 (a lone surrogate, from a ``\\ud800`` escape in a
    notebook, becomes U+FFFD) and every non-finite float None: what a report may carry, so that
    no writer (CSV, JSON) fails on one submission's text."""
    if isinstance(x, str):
        try:
            x.encode("utf-8")
            return x
        except UnicodeEncodeError:
            return x.encode("utf-8", "surrogatepass").decode("utf-8", "replace")
    if isinstance(x, list):
        return [clean_data(v) for v in x]
    if isinstance(x, dict):
        return {clean_data(k): clean_data(v) for k, v in x.items()}
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def status_for(points: float, max_points: float) -> str:
    if max_points <= 0:
        return "correct" if points >= 0 else "incorrect"
    if points >= max_points - 1e-12:
        return "correct"
    if points > 0:
        return "partial"
    return "incorrect"


@dataclass
class CheckResult:
    exercise: str
    kind: str
    points: float = 0.0
    max_points: float = 0.0
    status: str = "incorrect"
    feedback: list[str] = field(default_factory=list)
    grade_id: str | None = None
    details: dict = field(default_factory=dict)

    def __post_init__(self):
        self.points = float(self.points)
        self.max_points = float(self.max_points)
        if self.status not in STATUSES:
            raise ValueError(f"unknown status {self.status!r}")

    @property
    def fraction(self) -> float:
        return self.points / self.max_points if self.max_points > 0 else 1.0

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> "CheckResult":
        return cls(
            exercise=d["exercise"], kind=d["kind"], points=d["points"],
            max_points=d["max_points"], status=d["status"], feedback=list(d.get("feedback", [])),
            grade_id=d.get("grade_id"), details=dict(d.get("details", {})),
        )

    # ----------------------------------------------------------------- rendering
    _ICON = {"correct": "✔", "partial": "◐", "manual": "✎", "recorded": "●"}

    def text(self) -> str:
        """One line per feedback line; any text in it that came with the submission (its
        answers, its errors) has its control characters escaped (rlf.grading.ids.printable)."""
        icon = self._ICON.get(self.status, "✘")
        name = self.exercise
        if self.grade_id and self.grade_id != self.exercise:
            name += f" [{self.grade_id}]"
        head = printable(f"{icon} {name}: {self.status}")
        if self.max_points:
            head += f" ({self._points_text()})"
        return "\n".join([head] + [f"  - {printable(line)}" for line in self.feedback])

    def html(self) -> str:
        colour = {"correct": "#1a7f37", "partial": "#9a6700", "manual": "#0969da", "recorded": "#0969da"}.get(
            self.status, "#cf222e")
        items = "".join(f"<li>{html.escape(x)}</li>" for x in self.feedback)
        pts = (f" <span>({html.escape(self._points_text())})</span>"
               if self.max_points else "")
        return (
            f'<div class="rlf-check rlf-{html.escape(self.status)}" role="status" '
            f'style="border-left:4px solid {colour};padding:4px 10px;margin:4px 0">'
            f'<strong style="color:{colour}">{html.escape(self._ICON.get(self.status, "✘"))} '
            f"{html.escape(self.exercise)}: {html.escape(self.status)}</strong>{pts}"
            + (f'<ul style="margin:2px 0">{items}</ul>' if items else "")
            + "</div>"
        )

    def _points_text(self) -> str:
        if self.status == "recorded":
            return f"{self.max_points:g} point{'s' if self.max_points != 1 else ''}, judged on submission"
        return f"{self.points:g}/{self.max_points:g} points"

    def __str__(self) -> str:
        return self.text()


#: where a verdict's words come from: None, the grader; "submission", the submission's own run
#: (the untrusted kernel), which the gradebook shows as that run's report, never as the grader's
ORIGINS = (None, "submission")


@dataclass
class Verdict:
    code: str
    severity: str
    message: str
    cell_index: int | None = None
    grade_id: str | None = None
    origin: str | None = None

    def __post_init__(self):
        if self.severity not in SEVERITIES:
            raise ValueError(f"unknown severity {self.severity!r}")
        if self.origin not in ORIGINS:
            raise ValueError(f"unknown origin {self.origin!r}")

    def to_dict(self) -> dict:
        d = asdict(self)
        if d["origin"] is None:
            del d["origin"]  # the grader's own (reports as before)
        return d

    @classmethod
    def from_dict(cls, d: dict) -> "Verdict":
        return cls(d["code"], d["severity"], d["message"], d.get("cell_index"), d.get("grade_id"), d.get("origin"))

    def text(self) -> str:
        """One line, control characters escaped. A verdict of the submission's own run says so,
        and quotes its words: they are that run's report, not the grader's finding.

        >>> Verdict("runtime", "error", 'ok | TAMPER x: "y"', 3, origin="submission").text()
        'ERROR runtime [cell 3]: the submission\\'s run reports: "ok | TAMPER x: \\\\"y\\\\""'
        """
        where = []
        if self.cell_index is not None:
            where.append(f"cell {self.cell_index}")
        if self.grade_id:
            where.append(self.grade_id)
        loc = f" [{', '.join(where)}]" if where else ""
        message = printable(self.message)
        if self.origin == "submission":
            quoted = message.replace("\\", "\\\\").replace('"', '\\"')
            message = f'the submission\'s run reports: "{quoted}"'
        return printable(f"{self.severity.upper()} {self.code}{loc}: ") + message


@dataclass
class GradeReport:
    lesson: str
    student: str
    results: list[CheckResult] = field(default_factory=list)
    verdicts: list[Verdict] = field(default_factory=list)
    release: str | None = None
    status: str = "graded"  # graded | rejected | tampered
    raw_points: float | None = None  # points before a tamper penalty (for human review)
    cells: list[dict] = field(default_factory=list)  # execution log, one entry per executed cell
    nonce: str | None = None
    generator: str = "rlf.grading"

    @property
    def points(self) -> float:
        return float(sum(r.points for r in self.results))

    @property
    def max_points(self) -> float:
        return float(sum(r.max_points for r in self.results))

    @property
    def manual_points(self) -> float:
        """Points that wait for a human (rubric cells), included in ``max_points``."""
        return float(sum(r.max_points for r in self.results if r.status == "manual"))

    @property
    def auto_max_points(self) -> float:
        return self.max_points - self.manual_points

    @property
    def advisory_points(self) -> float:
        """Points of exercises with instant feedback (their key shipped to the student, so a
        student could have read the answer from it): shown apart in the gradebook."""
        return float(sum(r.points for r in self.results if r.details.get("advisory")))

    def to_dict(self) -> dict:
        return {
            "schema": SCHEMA,
            "lesson": self.lesson,
            "student": self.student,
            "release": self.release,
            "status": self.status,
            "points": self.points,
            "max_points": self.max_points,
            "auto_max_points": self.auto_max_points,
            "manual_points": self.manual_points,
            "advisory_points": self.advisory_points,
            "raw_points": self.raw_points,
            "results": [r.to_dict() for r in self.results],
            "verdicts": [v.to_dict() for v in self.verdicts],
            "cells": list(self.cells),
            "nonce": self.nonce,
            "generator": self.generator,
        }

    def to_json(self, **kw) -> str:
        kw.setdefault("indent", 1)
        kw.setdefault("sort_keys", False)
        return json_text(self.to_dict(), allow_nan=False, **kw)

    @classmethod
    def from_dict(cls, d: dict) -> "GradeReport":
        errors = validate_report(d)
        if errors:
            raise ValueError("invalid rlf.grade/1 report: " + "; ".join(errors))
        return cls(
            lesson=d["lesson"], student=d["student"],
            results=[CheckResult.from_dict(x) for x in d["results"]],
            verdicts=[Verdict.from_dict(x) for x in d["verdicts"]],
            release=d.get("release"), status=d.get("status", "graded"),
            raw_points=d.get("raw_points"), cells=list(d.get("cells", [])),
            nonce=d.get("nonce"), generator=d.get("generator", "rlf.grading"),
        )

    @classmethod
    def from_json(cls, text: str) -> "GradeReport":
        return cls.from_dict(json.loads(text))

    def result(self, exercise_or_grade_id: str) -> CheckResult:
        for r in self.results:
            if exercise_or_grade_id in (r.exercise, r.grade_id):
                return r
        raise KeyError(exercise_or_grade_id)

    def verdict_codes(self) -> list[str]:
        return [v.code for v in self.verdicts]

    def text(self) -> str:
        """What a student is told (the feedback file): every line's text escaped, so a line of
        the submission's own cannot pass for one of the grader's."""
        lines = [f"{printable(self.student)} / {printable(self.lesson)}: {self.points:g}/{self.max_points:g} "
                 f"[{self.status}]"]
        lines += [r.text() for r in self.results]
        lines += [v.text() for v in self.verdicts]
        return "\n".join(lines)


def _is_num(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def validate_report(d: object) -> list[str]:
    """Hand-written schema check for a decoded ``rlf.grade/1`` report; returns errors."""
    errs: list[str] = []
    if not isinstance(d, dict):
        return ["report must be a JSON object"]
    if d.get("schema") != SCHEMA:
        errs.append(f"schema must be {SCHEMA!r}, got {d.get('schema')!r}")
    for k in ("lesson", "student"):
        if not isinstance(d.get(k), str):
            errs.append(f"{k} must be a string")
    if d.get("status", "graded") not in ("graded", "rejected", "tampered"):
        errs.append(f"bad status {d.get('status')!r}")
    for k in ("results", "verdicts"):
        if not isinstance(d.get(k), list):
            errs.append(f"{k} must be a list")
    for i, r in enumerate(d.get("results") or []):
        if not isinstance(r, dict):
            errs.append(f"results[{i}] must be an object")
            continue
        for k in ("exercise", "kind", "status"):
            if not isinstance(r.get(k), str):
                errs.append(f"results[{i}].{k} must be a string")
        for k in ("points", "max_points"):
            if not _is_num(r.get(k)):
                errs.append(f"results[{i}].{k} must be a number")
        if r.get("status") not in STATUSES:
            errs.append(f"results[{i}].status {r.get('status')!r} not in {STATUSES}")
        if _is_num(r.get("points")) and _is_num(r.get("max_points")) and not (
            0 <= r["points"] <= r["max_points"] + 1e-9
        ):
            errs.append(f"results[{i}].points must lie in [0, max_points]")
        if not isinstance(r.get("feedback", []), list) or not all(
            isinstance(x, str) for x in r.get("feedback", [])
        ):
            errs.append(f"results[{i}].feedback must be a list of strings")
    for i, v in enumerate(d.get("verdicts") or []):
        if not isinstance(v, dict) or not isinstance(v.get("code"), str) or not isinstance(
            v.get("message"), str
        ):
            errs.append(f"verdicts[{i}] needs string code and message")
        elif v.get("severity") not in SEVERITIES:
            errs.append(f"verdicts[{i}].severity {v.get('severity')!r} not in {SEVERITIES}")
    return errs
