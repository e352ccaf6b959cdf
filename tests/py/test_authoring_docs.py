"""The authoring guide tells the truth: its snippets are cells of a lesson the build accepts.

py/rlf/judge/AUTHORING.md shows cells of lessons/examples/99-graded-example.md verbatim; that
file passes every build check (its reference solutions earn full marks against their keys) when
copied into lessons/, and its lesson id clashes with no lesson's.
"""

import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tools"))
from lessons import check_lessons, lesson_sources  # noqa: E402

GUIDE = (ROOT / "py" / "rlf" / "judge" / "AUTHORING.md").read_text(encoding="utf-8")
EXAMPLE = ROOT / "lessons" / "examples" / "99-graded-example.md"


def test_every_snippet_of_the_guide_is_part_of_the_example_lesson():
    example = EXAMPLE.read_text(encoding="utf-8")
    cells = re.findall(r"^```\{code-cell\}.*?^```$", GUIDE, flags=re.M | re.S)
    markdown = re.findall(r"^````markdown\n(.*?)\n````$", GUIDE, flags=re.M | re.S)
    assert len(cells) >= 11 and len(markdown) == 1
    for snippet in cells + markdown:
        assert snippet in example, f"AUTHORING.md shows a cell the example lesson does not have:\n{snippet[:300]}"
    header = re.search(r"^```yaml\n(---\n.*?\n---)\n```$", GUIDE, flags=re.M | re.S)[1]
    assert example.startswith(header + "\n")
    kinds = set(re.findall(r"^  kind: ([a-z-]+)$", "\n".join(cells), flags=re.M))
    kinds |= set(re.findall(r'"kind": "([a-z-]+)"', "\n".join(markdown)))
    assert kinds >= {"identity", "mcq", "numeric", "array", "code", "tests", "rubric"}
    assert "hidden-tests" not in kinds  # no longer accepted: graded functions have hidden_cases
    # both feedback modes are shown, and a tests cell never carries points
    shown = "\n".join(cells)
    assert "  feedback: instant" in shown and "hidden_cases:" in shown
    tests = [c for c in cells if re.search(r"^  kind: tests$", c, flags=re.M)]
    assert tests and all("  grade: false" in c and "points:" not in c for c in tests)


def test_the_example_lesson_builds_when_copied_into_lessons(tmp_path):
    d = tmp_path / "lessons"
    d.mkdir()
    copy = d / EXAMPLE.name
    copy.write_text(EXAMPLE.read_text(encoding="utf-8"), encoding="utf-8")
    [(_, nb, result)] = check_lessons(d)  # every check, reference solutions graded against their keys
    assert nb["metadata"]["rlf"]["lesson"] == "s99" and result.master["total_points"] == 16.0
    ids = {re.search(r"^  lesson: (\S+)", p.read_text(), flags=re.M)[1] for p in lesson_sources(ROOT / "lessons")
           if re.search(r"^  lesson: (\S+)", p.read_text(), flags=re.M)}
    assert "s99" not in ids and EXAMPLE.name not in {p.name for p in lesson_sources(ROOT / "lessons")}


def test_the_guide_names_commands_and_files_that_exist():
    for path in re.findall(r"`((?:tools|lessons|py|tests)/[\w./-]+\.(?:py|md|mjs))`", GUIDE):
        assert (ROOT / path).exists(), path
    for out in ("gradebook.csv", "gradebook-canvas.csv", "gradebook-moodle.csv", "manual/", "marks.json",
                "records/", "summary.json", "feedback/"):
        assert out in GUIDE
