"""The authoring guide tells the truth: its snippets are cells of a lesson the build accepts.

py/rlf/judge/AUTHORING.md shows cells of lessons/examples/99-graded-example.md verbatim; that
file passes every build check (its reference solutions earn full marks against their keys) when
copied into lessons/, and its lesson id clashes with no lesson's. The README's steps name the
same example; the guide's table of grading outputs names the gradebook's columns and totals,
the records' file names and every verdict and record code the grader can emit (issue 32 item 5).
"""

import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tools"))
from lessons import check_lessons, lesson_sources  # noqa: E402

GUIDE = (ROOT / "py" / "rlf" / "judge" / "AUTHORING.md").read_text(encoding="utf-8")
README = (ROOT / "README.md").read_text(encoding="utf-8")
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
    for out in ("gradebook.csv", "gradebook-canvas.csv", "gradebook-moodle.csv", "gradebook-moodle-items.csv",
                "gradebook-advisory.csv", "manual/", "marks.json", "records/", "summary.json", "feedback/"):
        assert out in GUIDE, out
    for out in ("gradebook-canvas.csv", "gradebook-moodle.csv", "gradebook-moodle-items.csv", "gradebook-advisory.csv"):
        assert out in README, out


def _example_named(text: str, pattern: str) -> str:
    m = re.search(pattern, text, flags=re.S)
    assert m, pattern
    return m[1]


def test_the_readme_s_steps_and_the_guide_name_one_example_lesson_that_exists():
    """On d67e460 step 3 named tests/fixtures/grading/example_lesson.md, the guide
    lessons/examples/99-graded-example.md."""
    step3 = _example_named(README, r"\n3\. Add a graded exercise as in `py/rlf/judge/AUTHORING.md`.*?`([\w./-]+\.md)` has")
    guide = _example_named(GUIDE, r"\*\*The complete example is `([\w./-]+\.md)`\*\*")
    assert "tests/fixtures/grading/example_lesson.md" != guide  # what step 3 said
    assert step3 == guide == "lessons/examples/99-graded-example.md" and (ROOT / guide).exists()
    assert f"its examples are cells of `{guide}`" in README


def test_the_guide_names_the_gradebook_s_columns_and_totals():
    from rlf.judge.gradebook import COLUMNS, totals
    from rlf.grading.results import CheckResult, GradeReport

    assert ", ".join(COLUMNS) in GUIDE
    rep = GradeReport("s3", "ada", [CheckResult("s3-d1", "rubric", 0, 2, "manual")])
    keys = [k for k in totals([rep])[0] if k not in ("student", "lesson")]
    row = next(line for line in GUIDE.splitlines() if line.startswith("| `gradebook.csv`, `gradebook.json` |"))
    for key in keys:
        assert f"`{key}`" in row, key
    assert "`manual_points` (the points of rubric answers still awaiting a mark" in row


def test_the_guide_names_the_records_as_tools_grade_mjs_names_them():
    node = shutil.which("node")
    if node is None:
        pytest.skip("node is not installed")
    script = ("import { recordName } from " + json.dumps((ROOT / "tools" / "grade.mjs").as_uri()) + ";"
              "process.stdout.write(JSON.stringify(['subs/alice__03-mdp.ipynb', 'a b/ü.ipynb'].map(recordName)));")
    p = subprocess.run([node, "--input-type=module", "-e", script], capture_output=True, text=True, timeout=60, cwd=ROOT)
    assert p.returncode == 0, p.stderr
    names = json.loads(p.stdout)
    assert all(re.fullmatch(r"[A-Za-z0-9._-]{1,80}-[0-9a-f]{10}\.json", n) for n in names), names
    assert "`records/<file>-<hash>.json`" in GUIDE and "records/NNNNN.json" not in GUIDE + README


def _emitted_codes() -> set[str]:
    """Every verdict and record code a literal in the grader's source can give."""
    py = "\n".join(p.read_text(encoding="utf-8") for side in ("grading", "judge")
                   for p in sorted((ROOT / "py" / "rlf" / side).glob("*.py")))
    py += (ROOT / "tools" / "gradebook.py").read_text(encoding="utf-8")
    js = (ROOT / "tools" / "grade.mjs").read_text(encoding="utf-8")
    codes = set(re.findall(r"\b(?:_v|Verdict)\(\s*\"([a-z][a-z0-9-]*)\"", py))  # _v("wrong-lesson", ...)
    codes |= set(re.findall(r"add\(\"(?:tamper|warning|info|error)\", \"([a-z][a-z0-9-]*)\"", py))  # the scan
    codes |= set(re.findall(r"\(\"(cell-[a-z]+)\", \"", py))  # SKIP_VERDICTS
    codes |= set(re.findall(r"(?:\"code\": |\.get\(\"code\", )\"([a-z][a-z0-9-]*)\"", py))  # "code": "x", .get("code", "x")
    codes |= set(re.findall(r"\bcode(?: =|:) \"([a-z][a-z0-9-]*)\"", js))  # verdict: { code: ... }, code = ...
    codes |= set(re.findall(r"StudentFault\(\"([a-z][a-z0-9-]*)\"", js))
    codes |= set(re.findall(r"errorRecord\(sub,[^;]*?,\s*\"([a-z][a-z0-9-]*)\"\)", js, flags=re.S))
    return codes


def test_every_verdict_and_record_code_the_grader_can_emit_is_documented():
    """On d67e460 the guide named none of too-deep, unreadable, unknown-lesson, cell-limits, ..."""
    codes = _emitted_codes()
    assert codes >= {"too-deep", "too-large", "unreadable", "unknown-lesson", "cell-limits", "fake-grader-output",
                     "grader-error", "record-unreadable", "output-truncated", "student-id", "duplicate-submission",
                     "student-id-collision", "wrong-lesson", "runtime-tamper", "cell-timeout", "cell-memory",
                     "cell-crash", "run-unreadable", "judge-error", "dunder-name", "shadows-builtin", "runtime"}, codes
    assert len(codes) > 50
    missing = sorted(c for c in codes if f"`{c}`" not in GUIDE)
    assert not missing, f"AUTHORING.md does not name these codes: {missing}"
