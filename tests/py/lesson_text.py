"""Reading a lesson source from a test: its prose, its cells and the arithmetic it prints.

Tests of what a lesson *says* read the words and numbers from the ``.md`` file, so that a test
fails when the text changes, not only when the arithmetic does.
"""

from __future__ import annotations

import ast
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tools"))
from lessons import load_lesson  # noqa: E402


def text(stem: str) -> str:
    """The raw source of ``lessons/<stem>.md``."""
    return (ROOT / "lessons" / f"{stem}.md").read_text(encoding="utf-8")


def flat(stem: str) -> str:
    """The source with every run of white space made one space (prose wraps anywhere)."""
    return re.sub(r"\s+", " ", text(stem))


def cells(stem: str) -> list[dict]:
    return load_lesson(ROOT / "lessons" / f"{stem}.md")["cells"]


def cell_with(stem: str, needle: str) -> str:
    """The source of the (first) code cell of a lesson that contains ``needle``."""
    for c in cells(stem):
        src = "".join(c["source"])
        if c["cell_type"] == "code" and needle in src:
            return src
    raise AssertionError(f"no code cell of {stem} contains {needle!r}")


_ARITH = (ast.Expression, ast.BinOp, ast.UnaryOp, ast.Constant, ast.Add, ast.Sub, ast.Mult, ast.Div,
          ast.Pow, ast.USub)


def arith(expr: str) -> float:
    """Evaluate arithmetic as a lesson prints it: ``^`` for powers, and LaTeX's ``\\cdot`` and
    thin space ``\\,`` (written between a factor and a bracket) for products."""
    for latex, op in (("^", "**"), ("\\cdot", "*"), ("\\,", "*")):
        expr = expr.replace(latex, op)
    tree = ast.parse(expr.strip(), mode="eval")
    assert all(isinstance(n, _ARITH) for n in ast.walk(tree)), f"not plain arithmetic: {expr!r}"
    return eval(compile(tree, "lesson", "eval"))  # noqa: S307 (checked above: arithmetic only)


def printed(statement: str) -> tuple[float, float]:
    """``"expression = value"``: (the expression evaluated, the value it prints)."""
    expr, value = statement.rsplit("=", 1)
    return arith(expr), float(value)
