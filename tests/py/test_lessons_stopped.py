"""Stop is a normal ending (issue 18): every lesson that trains, stopped early, runs to the end.

The Stop button makes ``rlf.runtime.stop_requested()`` return True; here it does so after a
few calls in each cell (a student who pressed Stop a few episodes in), and the rest of the
lesson must run without an error, saying that its numbers are from a partial run where it
checks a training claim. Runs the lessons in CPython, like tests/py/test_lessons.py.
"""

import contextlib
import io
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tools"))
from lessons import is_graded, load_lesson  # noqa: E402

TRAINING = sorted(p for p in (ROOT / "lessons").glob("*.md") if "stop_requested" in p.read_text(encoding="utf-8"))


def test_the_training_lessons_are_found():
    names = {p.stem for p in TRAINING}
    assert {"06b-dqn-cartpole", "06c-reinforce-cartpole"} <= names


@pytest.mark.parametrize("path", TRAINING, ids=lambda p: p.stem)
def test_a_stopped_training_lesson_runs_to_the_end(path, monkeypatch, tmp_path, stop_after_a_few_calls):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    monkeypatch.chdir(tmp_path)
    nb = load_lesson(path)
    if is_graded(nb):
        from rlf.judge.assign import assign_all

        nb = assign_all(nb, name=path.name).instructor
    namespace = {"__name__": "__main__"}
    out = io.StringIO()
    for index, cell in enumerate(nb["cells"]):
        if cell["cell_type"] != "code":
            continue
        stop_after_a_few_calls["n"] = 0  # each cell's training is stopped a few episodes in
        source = "".join(cell["source"])
        code = "\n".join(line for line in source.splitlines() if not line.lstrip().startswith(("%", "!")))
        try:
            with contextlib.redirect_stdout(out):
                exec(compile(code, f"{path.name}[cell {index}]", "exec"), namespace)
        except Exception as exc:
            pytest.fail(f"{path.name}: after Stop, cell {index} raised {type(exc).__name__}: {exc}")
        finally:
            plt.close("all")
    text = out.getvalue()
    if "check_claim(" in path.read_text(encoding="utf-8"):
        assert "these numbers are from a partial run" in text
