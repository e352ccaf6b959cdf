"""Lesson sources: well-formed headers, no outputs, and every code cell runs in CPython too.

The browser run (tests/e2e/lessons.spec.mjs) is the authoritative one; running the same cells
in CPython catches errors in seconds and proves the lessons need nothing browser-only.
"""

import os
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tools"))
from lessons import LessonError, is_graded, load_lesson  # noqa: E402

LESSONS = sorted(p for p in (ROOT / "lessons").glob("*.md") if p.name.upper() != "README.MD")


def test_there_are_lessons():
    assert LESSONS, "lessons/ holds no lesson sources"


@pytest.mark.parametrize("path", LESSONS, ids=lambda p: p.stem)
def test_lesson_source_is_well_formed(path):
    nb = load_lesson(path)
    meta = nb["metadata"]["rlf"]
    assert meta["title"] and meta["section"]
    assert nb["metadata"]["kernelspec"]["name"] == "python"
    assert all(not c.get("outputs") for c in nb["cells"] if c["cell_type"] == "code")


def test_bad_sources_are_rejected_with_the_file_named(tmp_path):
    bad = tmp_path / "07-no-header.md"
    bad.write_text("# hi\n\n```{code-cell} ipython3\n1\n```\n")
    with pytest.raises(LessonError, match="07-no-header.md: the header needs an 'rlf:' block"):
        load_lesson(bad)
    misnamed = tmp_path / "Lesson One.md"
    misnamed.write_text("---\nrlf: {title: x, section: '1'}\n---\n")
    with pytest.raises(LessonError, match="Lesson One.md: lesson file names look like"):
        load_lesson(misnamed)


@pytest.fixture
def no_leftover_shell():
    """Lesson code that displays things creates IPython's InteractiveShell singleton as a side
    effect; drop it afterwards so later tests (doctests of text output) see plain CPython."""
    yield
    try:
        from IPython.core.interactiveshell import InteractiveShell
    except ImportError:
        return
    InteractiveShell.clear_instance()


@pytest.mark.slow
@pytest.mark.parametrize("path", LESSONS, ids=lambda p: p.stem)
def test_lesson_runs_top_to_bottom_in_cpython(path, monkeypatch, tmp_path, no_leftover_shell):
    import matplotlib

    matplotlib.use("Agg")
    monkeypatch.chdir(tmp_path)
    nb = load_lesson(path)
    if is_graded(nb):  # run what the instructor build holds: solutions in, keys regenerated
        from rlf.judge.assign import assign_all

        nb = assign_all(nb, name=path.name).instructor
    namespace = {"__name__": "__main__"}
    for index, cell in enumerate(nb["cells"]):
        if cell["cell_type"] != "code":
            continue
        source = "".join(cell["source"])
        code = "\n".join(line for line in source.splitlines() if not line.lstrip().startswith(("%", "!")))
        try:
            exec(compile(code, f"{path.name}[cell {index + 1}]", "exec"), namespace)
        except Exception as exc:  # report the cell (from 1, as JupyterLab counts), like the browser runner does
            pytest.fail(f"{path.name}: cell {index + 1} raised {type(exc).__name__}: {exc}")


# The student build differs from the instructor build only in its cells with a part in
# grading: every other code cell, the trainings among them, is the same text (asserted below),
# and test_lesson_runs_top_to_bottom_in_cpython runs those in full. So here each training is
# stopped a few episodes in, as by a student who pressed Stop (tests/py/test_lessons_stopped.py),
# and what is checked is what only the student build has: blank answers and the placeholder id,
# through to the last cell. (Run in full, the student builds of the training lessons cost ~70 s
# of CPU: the same trainings a second time.)
def _student_build_params():
    for path in LESSONS:
        if is_graded(load_lesson(path)):
            yield pytest.param(path, id=path.stem)


@pytest.mark.parametrize("path", list(_student_build_params()))
def test_student_build_runs_all_without_a_student_id(path, monkeypatch, tmp_path, no_leftover_shell, capsys,
                                                    stop_after_a_few_calls):
    """What a student meets on opening a graded lesson and pressing Run all: the placeholder
    set_student("") and no answers. Every cell runs; personalised cells say they show samples."""
    import matplotlib

    from rlf.grading import formative
    from rlf.judge.assign import assign_all

    matplotlib.use("Agg")
    monkeypatch.chdir(tmp_path)
    monkeypatch.setitem(formative._STATE, "student", None)
    built = assign_all(load_lesson(path), name=path.name)
    student = built.student
    # Only cells with a part in grading (answers, public tests, the answer key salted anew per
    # build) differ; the rest ran in full in test_lesson_runs_top_to_bottom_in_cpython.
    def others(nb):
        return [c["source"] for c in nb["cells"] if c["cell_type"] == "code" and "nbgrader" not in c["metadata"]]
    assert others(student) == others(built.instructor)
    namespace = {"__name__": "__main__"}
    ran_identity = False
    for index, cell in enumerate(student["cells"]):
        if cell["cell_type"] != "code":
            continue
        source = "".join(cell["source"])
        ran_identity |= source.startswith('set_student("")')
        stop_after_a_few_calls["n"] = 0  # each cell's training, if any, is stopped a few episodes in
        code = "\n".join(line for line in source.splitlines() if not line.lstrip().startswith(("%", "!")))
        try:
            exec(compile(code, f"{path.name}[cell {index + 1}]", "exec"), namespace)
        except NotImplementedError:
            raise
        except Exception as exc:
            pytest.fail(f"{path.name}: cell {index + 1} raised {type(exc).__name__}: {exc}")
    assert ran_identity and formative.get_student() is None
    assert "No student id yet" in capsys.readouterr().out
