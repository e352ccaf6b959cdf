"""Build-time checks of what an instructor can get wrong (tools/lessons.py check_lessons).

Each slip is made in a copy of a real, quick graded lesson (03-intuition): the check must stop
it, naming file, line and cell (1-based), and the same lesson without the slip must pass.
"""

import re
import shutil
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tools"))
from lessons import LessonError, check_lessons, lesson_ids, reference_summary, scan_cells  # noqa: E402

LESSON = ROOT / "lessons" / "03-intuition.md"
TEXT = LESSON.read_text(encoding="utf-8")


def _lesson_dir(tmp_path, text=TEXT, name="03-intuition.md", extra=()):
    d = tmp_path / "lessons"
    d.mkdir(exist_ok=True)
    (d / name).write_text(text, encoding="utf-8")
    for n, t in extra:
        (d / n).write_text(t, encoding="utf-8")
    return d


def _line_of(text, needle):
    return next(i + 1 for i, x in enumerate(text.split("\n")) if needle in x)


def _error(d, **kw):
    with pytest.raises(LessonError) as e:
        check_lessons(d, **kw)
    return str(e.value)


def test_the_unchanged_lesson_passes_every_check(tmp_path):
    checked = check_lessons(_lesson_dir(tmp_path))
    [(path, nb, result)] = checked
    assert result is not None and result.master["total_points"] == 2.0
    # the build's log says what it graded and what the reference earned, lesson by lesson
    assert reference_summary(checked) == [
        "03-intuition (s3): 2 auto-graded items; the reference earned 2/2 points, the untouched version 0"]


def test_errors_carry_their_places_as_data(tmp_path):
    """LessonError.where: what the dev server's error box points at, the same file:line as the text."""
    bad = TEXT.replace("grade_id: s3-b1", "grade_id: BAD s3-b1", 1)
    d = _lesson_dir(tmp_path, bad)
    with pytest.raises(LessonError) as e:
        check_lessons(d)
    w = e.value.where[0]  # two problems, one place
    assert all(x == w for x in e.value.where)
    assert f"{w['file']}:{w['line']}: cell {w['cell']} " in str(e.value)
    assert "BAD s3-b1" in "\n".join(bad.split("\n")[w["line"] - 1:w["line"] + 5])


def test_the_dev_loops_clash_check_sees_the_other_lessons_ids(tmp_path):
    other = TEXT.replace("title:", "title: Other", 1)
    d = _lesson_dir(tmp_path, extra=[("03b-other.md", other)])
    assert lesson_ids(d, skip=d / "03-intuition.md") == {"s3": d / "03b-other.md"}
    with pytest.raises(LessonError, match="lesson id 's3' is also the id of 03b-other.md"):
        check_lessons(d, paths=[d / "03-intuition.md"], known_ids=lesson_ids(d, skip=d / "03-intuition.md"))


def _hidden_tests_lesson(marker, graded=False):
    """03-intuition with a (student's own, ungraded) tests cell for s3-b1 whose hidden part is
    marked by `marker`; `graded` gives the cell a point, which is no longer allowed."""
    grade = "  grade: true\n  points: 1\n" if graded else "  grade: false\n"
    cell = ("```{code-cell} ipython3\n---\nnbgrader:\n  grade_id: s3-b1-tests\n  solution: false\n"
            f"{grade}  schema_version: 3\nrlf:\n  kind: tests\n---\n"
            "assert isinstance(ans_b1, float), 'ans_b1 should be a number'\n"
            f"{marker}\nassert abs(ans_b1 - 3.543) < 0.01\n### END HIDDEN TESTS\n```\n")
    return TEXT.rstrip("\n") + "\n\n" + cell


@pytest.mark.parametrize("marker", ["### BEGIN HIDDEN TEST", "### begin hidden tests", "###BEGIN  HIDDEN-TESTS",
                                    "BEGIN HIDDEN TESTS"])
def test_a_near_miss_marker_stops_the_build_naming_file_line_and_cell(tmp_path, marker):
    text = _hidden_tests_lesson(marker)
    msg = _error(_lesson_dir(tmp_path, text), reference_check=False)
    line = _line_of(text, marker)
    cells = [c for c in scan_cells(text) if c["type"] != "header"]
    assert f"03-intuition.md:{line}: cell {len(cells)} (s3-b1-tests): {marker!r} is not a marker" in msg
    assert "### BEGIN HIDDEN TESTS" in msg


def test_a_hidden_tests_block_stops_the_build_since_nothing_would_grade_it(tmp_path):
    """Before, the exact marker built: the block left the student build and the master kept the
    tests cell without points, so its checks were graded nowhere, silently."""
    text = _hidden_tests_lesson("### BEGIN HIDDEN TESTS")
    msg = _error(_lesson_dir(tmp_path, text), reference_check=False)
    line = _line_of(text, "### BEGIN HIDDEN TESTS")
    assert f"03-intuition.md:{line}: cell " in msg and "(s3-b1-tests): a HIDDEN TESTS block is never graded" in msg, msg
    assert "hidden_cases" in msg


def test_a_tests_cell_with_points_or_a_hidden_tests_cell_stops_the_build(tmp_path):
    """Test code runs in the student's interpreter, where the student's code can read and change
    it: it can carry no points (graded functions are judged on hidden_cases, outside it)."""
    text = _hidden_tests_lesson("### BEGIN HIDDEN TESTS", graded=True)
    msg = _error(_lesson_dir(tmp_path, text), reference_check=False)
    assert "03-intuition.md" in msg and "(s3-b1-tests): a tests cell cannot carry points" in msg, msg
    hidden = _hidden_tests_lesson("### BEGIN HIDDEN TESTS").replace("  kind: tests\n", "  kind: hidden-tests\n")
    msg = _error(_lesson_dir(tmp_path, hidden), reference_check=False)
    assert re.search(r"03-intuition\.md:\d+: cell \d+ \(s3-b1-tests\): kind hidden-tests is no longer supported", msg), msg
    plain = text.replace("rlf:\n  kind: tests\n---\nassert isinstance", "---\nassert isinstance")
    assert plain != text
    msg = _error(_lesson_dir(tmp_path, plain), reference_check=False)
    assert "(s3-b1-tests): an nbgrader test cell (grade without solution) cannot carry points" in msg, msg


def test_a_misspelt_solution_marker_stops_the_build(tmp_path):
    text = TEXT.replace("# END SOLUTION\ncheck(\"s3-b1\"", "# END SOLUTIONS\ncheck(\"s3-b1\"", 1)
    assert text != TEXT
    msg = _error(_lesson_dir(tmp_path, text), reference_check=False)
    assert f"03-intuition.md:{_line_of(text, '# END SOLUTIONS')}: cell" in msg
    assert "'# END SOLUTIONS' is not a marker; write '# END SOLUTION'" in msg


def test_a_reference_that_disagrees_with_its_key_stops_the_build_naming_the_exercise(tmp_path):
    text = TEXT.replace("answer: 3.543", "answer: 3.6", 1)
    assert text != TEXT
    msg = _error(_lesson_dir(tmp_path, text))
    assert "a reference solution does not earn full marks" in msg
    cell_line = next(c["line"] for c in scan_cells(text) if c["type"] == "code" and c["line"] > _line_of(text, "**s3-b1.**"))
    assert re.search(rf"03-intuition.md:{cell_line}: cell \d+ \(s3-b1\): the reference earns 0 of 1 points", msg), msg
    cache = tmp_path / "reference-check.json"
    check_lessons(_lesson_dir(tmp_path, TEXT), cache=cache)  # the right key passes, and is remembered
    assert "03-intuition.md" in cache.read_text()
    assert "the reference earns 0 of 1 points" in _error(_lesson_dir(tmp_path, text), cache=cache)  # a slip is not


def test_a_check_that_the_untouched_version_passes_stops_the_build(tmp_path):
    """An exercise whose template already does the work gives its points for nothing: the
    untouched student build is graded at build time too and must earn zero (issue 12 moved
    this check of every lesson here from the browser suite, which keeps it for a few lessons).
    Here the function is written outside the solution block, so the student build keeps it."""
    cell = ("```{code-cell} ipython3\n---\nnbgrader:\n  grade_id: s3-c1\n  solution: true\n"
            "  grade: true\n  points: 2\n  schema_version: 3\nrlf:\n  kind: code\n  function: discount\n"
            "  hidden_cases:\n    - args: [6.0, 0.9, 5]\n      expected: 3.54294\n"
            "    - args: [1.0, 0.5, 2]\n      expected: 0.25\n---\n"
            "def discount(r, gamma, t):\n    return gamma ** t * r\n# BEGIN SOLUTION\npass\n# END SOLUTION\n```\n")
    text = TEXT.rstrip("\n") + "\n\n" + cell
    msg = _error(_lesson_dir(tmp_path, text))
    assert "the untouched student version earns points" in msg
    assert re.search(r"03-intuition.md:\d+: cell \d+ \(s3-c1\): the untouched student version earns 2 of 2 points", msg), msg
    assert "a reference solution does not earn full marks" not in msg  # the reference is fine
    # the function inside the solution block: the untouched version earns nothing, and the build passes
    good = text.replace("def discount(r, gamma, t):\n    return gamma ** t * r\n# BEGIN SOLUTION\npass\n# END SOLUTION",
                        "def discount(r, gamma, t):\n    # BEGIN SOLUTION\n    return gamma ** t * r\n    # END SOLUTION")
    assert good != text
    [(_, _, result)] = check_lessons(_lesson_dir(tmp_path, good))
    assert result.master["total_points"] == 4.0


def test_two_lessons_with_one_lesson_id_stop_the_build(tmp_path):
    other = TEXT  # a copy under another file name keeps `lesson: s3`
    msg = _error(_lesson_dir(tmp_path, extra=[("03b-copy.md", other)]), reference_check=False)
    assert "lesson id 's3' is also the id of 03-intuition.md" in msg and "03b-copy.md" in msg
    fixed = other.replace("lesson: s3\n", "lesson: s31\n", 1).replace('"s3-', '"s31-').replace(" s3-", " s31-")
    fixed = fixed.replace("grade_id: s3-", "grade_id: s31-")
    shutil.rmtree(tmp_path / "lessons")
    assert len(check_lessons(_lesson_dir(tmp_path, extra=[("03b-copy.md", fixed)]), reference_check=False)) == 2


def test_a_call_naming_a_missing_exercise_stops_the_build(tmp_path):
    text = TEXT.replace('show_choices("s3-a1")', 'show_choices("s16-a2")', 1)
    assert text != TEXT
    msg = _error(_lesson_dir(tmp_path, text), reference_check=False)
    line = _line_of(text, 'show_choices("s16-a2")')
    assert re.search(rf"03-intuition.md:{line}: cell \d+ \(s3-a1-show\): show_choices\('s16-a2'\) names no exercise "
                     r"of this lesson \(its exercises: s3-a1, s3-b1\)", msg), msg


def test_a_yaml_error_in_a_cell_header_is_one_line_with_file_line_and_cell(tmp_path):
    text = TEXT.replace("  points: 1\n", "  points: [1\n", 1)
    assert text != TEXT
    msg = _error(_lesson_dir(tmp_path, text), reference_check=False)
    cells = [c for c in scan_cells(text) if c["type"] != "header"]
    bad = next(n for n, c in enumerate(cells, 1) if c["header"] and "  points: [1" in c["header"])
    assert re.match(rf"^\S*03-intuition.md:\d+: cell {bad}: the YAML header does not parse", msg), msg
    assert len(msg.splitlines()) == 1 and "Traceback" not in msg
    line = int(re.match(r"^\S*03-intuition.md:(\d+)", msg)[1])
    assert cells[bad - 1]["line"] < line <= cells[bad - 1]["line"] + 12


def test_the_student_wheel_leaves_the_judges_solvers_out(tmp_path):
    """The solvers compute the expected answers: they never reach a student's runtime. What the
    student's runtime needs to be graded (the session, the wire format, the drivers) does."""
    from build_wheel import build_wheel, ships

    assert not ships("judge/solvers.py")
    with zipfile.ZipFile(build_wheel(tmp_path)) as z:
        names = set(z.namelist())
        record = z.read(next(n for n in names if n.endswith(".dist-info/RECORD"))).decode()
        texts = {n: z.read(n).decode("utf-8", "replace") for n in names if n.endswith(".py")}
    assert "rlf/judge/solvers.py" not in names and "rlf/judge/solvers.py" not in record
    assert {"rlf/grading/drivers.py", "rlf/grading/wire.py", "rlf/grading/runner.py",
            "rlf/grading/generators.py", "rlf/grading/exercises.py", "rlf/grading/formative.py"} <= names
    assert (ROOT / "py" / "rlf" / "judge" / "solvers.py").exists()  # left out, not missing
    for name, text in texts.items():  # nor copied into another module
        for solver in ("def td0_update(", "def q_learning_updates(", "def actor_critic_grads("):
            assert solver not in text, (name, solver)


def test_build_runs_the_lesson_checks_before_the_wheel_and_pyodide_steps():
    src = (ROOT / "tools" / "build.py").read_text()
    assert src.index("check_lessons(") < src.index("build_wheel(") < src.index("assemble(")


def test_every_lesson_error_counts_cells_from_one(tmp_path):
    text = TEXT.replace("# BEGIN SOLUTION\nans_b1", "# BEGIN SOLUTION\n# BEGIN SOLUTION\nans_b1", 1)
    msg = _error(_lesson_dir(tmp_path, text), reference_check=False)
    cells = [c for c in scan_cells(text) if c["type"] != "header"]
    start = next(c["line"] for c in cells if c["type"] == "code" and c["line"] > _line_of(text, "**s3-b1.**"))
    number = next(n for n, c in enumerate(cells, 1) if c["line"] == start)
    second = start + text.split("\n")[start:].index("# BEGIN SOLUTION") + 2  # the nested (second) marker
    assert f"03-intuition.md:{second}: cell {number} (s3-b1): nested 'SOLUTION' markers" in msg, msg


EXAMPLE = ROOT / "lessons" / "examples" / "99-graded-example.md"
EXAMPLE_TEXT = EXAMPLE.read_text(encoding="utf-8")


def test_a_tests_cell_that_never_calls_the_students_function_stops_the_build(tmp_path):
    assert check_lessons(_lesson_dir(tmp_path, EXAMPLE_TEXT, "99-graded-example.md"), reference_check=False)
    bad = EXAMPLE_TEXT.replace("out = td0_update(np.zeros(3), 0, 1.0, 1, 0.5, 0.9)", "out = np.array([0.5, 0.0, 0.0])")
    assert bad != EXAMPLE_TEXT
    (tmp_path / "b").mkdir()
    msg = _error(_lesson_dir(tmp_path / "b", bad, "99-graded-example.md"), reference_check=False)
    line = _line_of(bad, "out = np.array([0.5, 0.0, 0.0])")  # the cell's first source line
    assert re.search(rf"99-graded-example\.md:{line}: cell \d+ \(s99-c1-tests\): this tests cell never calls td0_update\(\)", msg), msg


def test_a_code_solution_cell_whose_markers_were_deleted_stops_the_build(tmp_path):
    bad = EXAMPLE_TEXT.replace("    # BEGIN SOLUTION\n    V = np.array(V, dtype=float)", "    V = np.array(V, dtype=float)").replace(
        "    return V\n    # END SOLUTION\n", "    return V\n")
    assert bad.count("BEGIN SOLUTION") == EXAMPLE_TEXT.count("BEGIN SOLUTION") - 1
    msg = _error(_lesson_dir(tmp_path, bad, "99-graded-example.md"), reference_check=False)
    line = _line_of(bad, "def td0_update(")  # the cell's first source line
    assert re.search(rf"99-graded-example\.md:{line}: cell \d+ \(s99-c1\): a code solution cell without '# BEGIN SOLUTION'", msg), msg
