"""The trust boundary as a folder: py/rlf/grading/ ships to the student's kernel, py/rlf/judge/
runs only on the grading machine.

* the student wheel holds no file of the judge's folder;
* no module the wheel ships imports the judge's folder (imports read with ast, relative ones
  resolved), so the import graph runs one way: judge -> grading, never back;
* the shipped side imports, and runs a plan, in a fresh interpreter that has only the wheel's
  files, where ``rlf.judge`` cannot be found.
"""

from __future__ import annotations

import ast
import json
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tools"))
from build_wheel import JUDGE_FOLDER, build_wheel, ships  # noqa: E402

JUDGE = ROOT / "py" / "rlf" / JUDGE_FOLDER


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    return build_wheel(tmp_path_factory.mktemp("wheel"))


@pytest.fixture(scope="module")
def unpacked(wheel, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("site")
    with zipfile.ZipFile(wheel) as z:
        z.extractall(out)
    return out


def test_the_wheel_holds_no_file_of_the_judges_folder(wheel):
    judge_files = sorted(p.relative_to(JUDGE.parent).as_posix() for p in JUDGE.rglob("*") if p.is_file()
                         and "__pycache__" not in p.parts)
    assert "judge/judge.py" in judge_files and "judge/solvers.py" in judge_files  # the folder is there
    with zipfile.ZipFile(wheel) as z:
        names = z.namelist()
        record = z.read(next(n for n in names if n.endswith(".dist-info/RECORD"))).decode()
    assert not [n for n in names if n.startswith(f"rlf/{JUDGE_FOLDER}/")]
    assert f"rlf/{JUDGE_FOLDER}/" not in record
    assert {"rlf/grading/__init__.py", "rlf/grading/runner.py", "rlf/grading/formative.py"} <= set(names)
    assert not ships("judge/__init__.py") and ships("grading/runner.py") and ships("judge.py")


def _imports(path: Path, module: str) -> list[tuple[int, str]]:
    """(line, absolute module) for every import in a file; ``from X import y`` gives X.y too."""
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    out = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parts = package.split(".")
                parts = parts[: len(parts) - (node.level - 1)]
                base = ".".join(parts + ([node.module] if node.module else []))
            out.append((node.lineno, base))
            out += [(node.lineno, f"{base}.{a.name}") for a in node.names]
    return out


def test_no_shipped_module_imports_the_judges_folder(unpacked):
    judge = f"rlf.{JUDGE_FOLDER}"
    bad, seen = [], 0
    for path in sorted((unpacked / "rlf").rglob("*.py")):
        rel = path.relative_to(unpacked).with_suffix("")
        module = ".".join(rel.parts[:-1] if rel.name == "__init__" else rel.parts)
        for line, name in _imports(path, module):
            seen += 1
            if name == judge or name.startswith(judge + "."):
                bad.append(f"{path.relative_to(unpacked)}:{line} imports {name}")
    assert seen > 100  # the walk read the package
    assert not bad, "\n".join(bad)


def test_relative_imports_are_resolved_before_they_are_judged(tmp_path):
    f = tmp_path / "m.py"
    f.write_text("from ..judge import plan\nfrom . import wire\nimport rlf.judge.solvers as S\n")
    names = [n for _, n in _imports(f, "rlf.grading.m")]
    assert "rlf.judge.plan" in names and "rlf.grading.wire" in names and "rlf.judge.solvers" in names


_CHILD = r"""
import importlib, json, pkgutil, sys
site = sys.argv[1]
sys.path.insert(0, site)
import rlf, rlf.grading
assert rlf.__file__.startswith(site), rlf.__file__
for info in pkgutil.walk_packages(rlf.grading.__path__, "rlf.grading."):
    importlib.import_module(info.name)
try:
    import rlf.judge
except ModuleNotFoundError:
    pass
else:
    raise SystemExit("rlf.judge imported from " + rlf.judge.__file__)
from rlf.grading import check, install_key, params, set_student, show_choices  # what lessons use
from rlf.grading.runner import PLAN_SCHEMA, Session
plan = {"schema": PLAN_SCHEMA, "student": "s1", "ok": True, "answers": {},
        "cells": [{"k": 0, "role": "context", "source": "x = 6 * 7\nprint(x)"}]}
s = Session(plan)
s.run_all()
print(json.dumps({"run": json.loads(s.results_json()),
                  "judge": sorted(m for m in sys.modules if m.startswith("rlf.judge"))}))
"""


def test_the_kernel_side_runs_with_only_the_wheels_files(unpacked):
    p = subprocess.run([sys.executable, "-I", "-c", _CHILD, str(unpacked)], capture_output=True, text=True,
                       timeout=120, cwd=unpacked)
    assert p.returncode == 0, p.stderr[-2000:]
    out = json.loads(p.stdout.strip().splitlines()[-1])
    assert out["judge"] == []
    assert out["run"]["schema"] == "rlf.run/1" and out["run"]["cells"][0]["status"] == "ok"


def test_the_runners_snippets_name_only_the_shipped_side():
    from rlf.grading.runner import runner_snippets

    text = json.dumps(runner_snippets())
    assert "from rlf.grading import runner" in text and f"rlf.{JUDGE_FOLDER}" not in text
    src = (ROOT / "tools" / "grade.mjs").read_text(encoding="utf-8")
    assert '"import rlf.grading.runner as _a"' in src  # RUNNER_ORIGIN: what the kernel imports first


def test_a_lesson_cannot_send_judge_code_into_the_kernel():
    """Generators (params()) and drivers run in the student's kernel: one from rlf.judge would
    fail there, so the build refuses it."""
    from rlf.grading.exercises import CodeExercise
    from rlf.judge.metadata import validate_notebook

    cell = {"cell_type": "code", "source": "ans_b1 = 1", "outputs": [], "execution_count": None, "metadata": {
        "nbgrader": {"grade_id": "s3-b1", "solution": True, "grade": True, "points": 1, "locked": False,
                     "schema_version": 3},
        "rlf": {"kind": "numeric", "generator": "rlf.judge.solvers:discounted_return",
                "solver": "rlf.judge.solvers:discounted_return"}}}
    nb = {"nbformat": 4, "nbformat_minor": 5, "metadata": {"rlf": {"lesson": "s3"}}, "cells": [cell]}
    assert any("cannot come from rlf.judge" in p.message for p in validate_notebook(nb, name="x.ipynb"))
    spec = {"id": "s3-c1", "kind": "code", "function": "f", "driver": "rlf.judge.solvers:gridworld_transitions",
            "solver": "rlf.judge.solvers:gridworld_transitions", "cases": [{"args": [], "expected": 1}]}
    assert any("cannot come from rlf.judge" in m for m in CodeExercise.spec_problems(spec, source=True, graded=True))
