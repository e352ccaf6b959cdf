"""Turn lesson sources (jupytext MyST markdown, no outputs) into notebooks for the site.

Each source is `lessons/<id>.md` whose YAML header carries, besides jupytext's own keys,
a `rlf:` block: `title`, `section` (the chapter's section number it mirrors), `minutes`
(estimated time), `bloom` (the Bloom level it aims at) and, in graded lessons, `lesson` (the
lesson id, see lessons/README.md).

`check_lessons` runs every check before anything is built (tools/build.py calls it first);
errors read `file:line: cell N (grade id): message`, cells counted from 1.
`python tools/lessons.py [FILE.md ...]` runs those checks alone.
"""

from __future__ import annotations

import hashlib
import json
import re
import sys
from pathlib import Path

import jupytext
import yaml

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "py"))

ID = re.compile(r"^\d{2}[a-z]?-[a-z0-9-]+$")
KERNELSPEC = {"name": "python", "display_name": "Python (Pyodide)", "language": "python"}


class LessonError(ValueError):
    """A lesson the build refuses. The message reads `file:line: cell N (grade id): ...`;
    ``where`` holds the same places as data (``{"file", "line", "cell"}``, 1-based, None when
    unknown), for tools that point at them (the dev server's error box)."""

    def __init__(self, message: str, where: list[dict] | None = None):
        super().__init__(message)
        self.where = list(where or [])


def _at(path: Path, line: int | None = None, cell: int | None = None) -> list[dict]:
    return [{"file": str(path), "line": line or None, "cell": cell}]


FENCE = re.compile(r"^(`{3,}|~{3,})\{code-cell\}")


def scan_cells(text: str) -> list[dict]:
    """The cells of a MyST source as jupytext splits them, with their 1-based line numbers:
    ``{"type", "line" (first line of the cell), "header" (lines of its YAML/JSON header or
    None), "header_line", "header_format"}``. Used to point error messages at the ``.md``."""
    lines = text.split("\n")
    cells, i, n = [], 0, len(lines)
    if lines and lines[0].strip() == "---":  # the notebook header
        end = next((j for j in range(1, n) if lines[j].strip() == "---"), None)
        cells.append({"type": "header", "line": 1, "header": lines[1:end] if end else lines[1:],
                      "header_line": 2, "header_format": "yaml"})
        i = (end + 1) if end is not None else n
    md_start, md_meta = None, None

    def close_md(stop):
        nonlocal md_start, md_meta
        if md_start is not None:
            body = [x for x in lines[md_start:stop] if x.strip()]
            if body or md_meta is not None:
                first = next((j for j in range(md_start, stop) if lines[j].strip()), md_start)
                cells.append({"type": "markdown", "line": first + 1, "header": md_meta[1] if md_meta else None,
                              "header_line": md_meta[0] if md_meta else None, "header_format": "json"})
        md_start, md_meta = None, None

    while i < n:
        line = lines[i]
        m = FENCE.match(line)
        if m:
            close_md(i)
            fence = m[1]
            j = i + 1
            header, header_line = None, None
            if j < n and lines[j].strip() == "---":
                end = next((k for k in range(j + 1, n) if lines[k].strip() == "---"), None)
                if end is not None:
                    header, header_line, j = lines[j + 1:end], j + 2, end + 1
            while j < n and not (lines[j].startswith(fence[0] * len(fence)) and lines[j].strip() == fence[0] * len(lines[j].strip())):
                j += 1
            cells.append({"type": "code", "line": i + 1, "header": header, "header_line": header_line,
                          "header_format": "yaml"})
            i = j + 1
            continue
        if line.startswith("+++"):
            close_md(i)
            meta = line[3:].strip()
            md_start, md_meta = i + 1, ((i + 1, [meta]) if meta else None)
            i += 1
            continue
        if md_start is None:
            md_start = i
        i += 1
    close_md(n)
    return cells


def check_headers(path: Path, text: str) -> None:
    """YAML (code cells, notebook) and JSON (markdown cells) headers parse, or a one-line error
    naming file, line and cell (1-based) instead of jupytext's long traceback."""
    number = 0
    for c in scan_cells(text):
        if c["type"] != "header":
            number += 1
        if c["header"] is None:
            continue
        body = "\n".join(c["header"])
        where = "the notebook header" if c["type"] == "header" else f"cell {number}"
        try:
            if c["header_format"] == "json":
                json.loads(body)
            else:
                yaml.safe_load(body)
        except json.JSONDecodeError as e:
            raise LessonError(f"{path}:{c['header_line']}: {where}: the metadata after '+++' is not JSON: "
                              f"{e.msg} (column {e.colno + 3})", _at(path, c["header_line"], number or None)) from None
        except yaml.YAMLError as e:
            mark = getattr(e, "problem_mark", None) or getattr(e, "context_mark", None)
            line = c["header_line"] + (mark.line if mark else 0)
            what = getattr(e, "problem", None) or str(e).split("\n")[0]
            ctx = getattr(e, "context", None)
            raise LessonError(f"{path}:{line}: {where}: the YAML header does not parse: {what}"
                              + (f" ({ctx})" if ctx else ""), _at(path, line, number or None)) from None


def cell_lines(text: str, nb) -> list[int]:
    """1-based line in the source where each notebook cell starts (0 when not found)."""
    scanned = [c for c in scan_cells(text) if c["type"] != "header"]
    cells = nb["cells"] if isinstance(nb, dict) else nb.cells
    if len(scanned) == len(cells) and all(s["type"] == c["cell_type"] for s, c in zip(scanned, cells)):
        return [s["line"] for s in scanned]
    out, lines, pos = [], text.split("\n"), 0  # fall back: find each cell's first line
    for c in cells:
        src = "".join(c["source"]) if isinstance(c["source"], list) else c["source"]
        first = next((x for x in src.split("\n") if x.strip()), None)
        hit = next((k for k in range(pos, len(lines)) if first is not None and lines[k] == first), None)
        out.append(hit + 1 if hit is not None else 0)
        pos = hit + 1 if hit is not None else pos
    return out


def where_in_source(path: Path, text: str, nb, problems) -> str:
    """Problems (rlf.judge.metadata.Problem) as 'file:line: cell N (grade id): message' lines."""
    return "\n  ".join(m for m, _ in _placed(path, text, nb, problems))


def places_in_source(path: Path, text: str, nb, problems) -> list[dict]:
    """The same problems as data: ``{"file", "line", "cell"}`` each (LessonError.where)."""
    return [w for _, w in _placed(path, text, nb, problems)]


def _placed(path: Path, text: str, nb, problems) -> list[tuple[str, dict]]:
    starts = cell_lines(text, nb)
    code_body = {s["line"]: s for s in scan_cells(text)}
    out = []
    for p in problems:
        if p.cell_index is None:
            out.append((f"{path}: {p.message}", _at(path)[0]))
            continue
        start = starts[p.cell_index - 1] if 0 < p.cell_index <= len(starts) else 0
        line = start
        if start and p.line is not None:
            c = code_body.get(start)
            # the cell's source begins after the fence and its header
            body = start + 1 + ((len(c["header"]) + 2) if c and c["type"] == "code" and c["header"] is not None else 0)
            if c is None or c["type"] != "code":
                body = start
            line = body + p.line - 1
        loc = f"{path}:{line}" if line else str(path)
        gid = f" ({p.grade_id})" if p.grade_id else ""
        out.append((f"{loc}: cell {p.cell_index}{gid}: {p.message}", _at(path, line, p.cell_index)[0]))
    return out


def load_lesson(path: Path) -> dict:
    """Read one source into an nbformat-4 dict, checking its header."""
    if not ID.match(path.stem):
        raise LessonError(f"{path}: lesson file names look like '06a-q-learning-frozenlake.md' ({ID.pattern})", _at(path))
    text = path.read_text(encoding="utf-8")
    check_headers(path, text)
    try:
        nb = jupytext.reads(text, fmt="md:myst")
    except Exception as e:  # noqa: BLE001 - jupytext's own errors, in one line
        raise LessonError(f"{path}: jupytext cannot read it: {type(e).__name__}: {str(e).splitlines()[0]}", _at(path)) from None
    meta = nb.metadata.get("rlf")
    if not isinstance(meta, dict) or not {"title", "section"} <= meta.keys():
        raise LessonError(f"{path}: the header needs an 'rlf:' block with at least title and section", _at(path, 1))
    starts = cell_lines(text, nb)
    for i, cell in enumerate(nb.cells):
        if cell.cell_type == "code" and (cell.get("outputs") or cell.get("execution_count")):
            raise LessonError(f"{path}:{starts[i]}: cell {i + 1} carries outputs; sources must not", _at(path, starts[i], i + 1))
    nb.metadata["kernelspec"] = KERNELSPEC
    nb.metadata["language_info"] = {"name": "python"}
    nb.metadata.pop("jupytext", None)
    return json.loads(jupytext.writes(nb, fmt="ipynb"))


def normalise_source(source) -> str:
    text = "".join(source) if isinstance(source, list) else str(source or "")
    lines = text.replace("\r\n", "\n").replace("\r", "\n").split("\n")
    return "\n".join(line.rstrip() for line in lines).rstrip("\n")


def content_hash(nb: dict) -> str:
    """rlf.nbhash/1 (site/src/shell/notebook-diff.js): what a student writes, nothing else.

    >>> content_hash({"cells": [{"cell_type": "code", "source": ["x = 1  \\n", "\\n"]}]}) == \\
    ...     content_hash({"cells": [{"cell_type": "code", "source": "x = 1", "outputs": [1]}]})
    True
    """
    cells = [[c["cell_type"], normalise_source(c.get("source"))] for c in nb["cells"]]
    return hashlib.sha256(json.dumps(cells, ensure_ascii=False, separators=(",", ":")).encode()).hexdigest()


def search_entry(nb: dict) -> dict:
    """Headings and prose of a lesson (no code), for the front page's search."""
    text = [normalise_source(c.get("source")) for c in nb["cells"] if c["cell_type"] == "markdown"]
    headings = [line.lstrip("#").strip() for t in text for line in t.split("\n") if line.startswith("#")]
    return {"headings": headings, "text": re.sub(r"\s+", " ", " ".join(text)).strip()}


def is_graded(nb: dict) -> bool:
    return any((c.get("metadata") or {}).get("nbgrader") for c in nb["cells"])


def hide_key_cells(nb: dict) -> None:
    """Collapse the input of answer-key cells (metadata rlf.kind == "key"): they must run, but a
    student reading the lesson need not scroll past a dict of salts and digests. JupyterLab's
    own flag (`jupyter.source_hidden`) shows them as one "…" line that can be expanded."""
    for cell in nb["cells"]:
        if ((cell.get("metadata") or {}).get("rlf") or {}).get("kind") == "key":
            cell["metadata"].setdefault("jupyter", {})["source_hidden"] = True


def manifest_entry(lesson_id: str, nb: dict, digest: str, exercises: list[str] | None = None) -> dict:
    """A lesson's entry in the site's lessons.json (rlf.lessons/1): the build writes them all,
    the dev loop one at a time. ``exercises`` None leaves that key out (the dev loop keeps the
    last build's list)."""
    meta = {k: v for k, v in nb["metadata"]["rlf"].items() if k in ("title", "section", "minutes", "bloom")}
    entry = {"id": lesson_id, "path": f"lessons/{lesson_id}.ipynb", "graded": is_graded(nb), "content_hash": digest}
    if exercises is not None:
        entry["exercises"] = exercises
    return {**entry, **meta}


def _write(path: Path, nb: dict) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(nb, indent=1, ensure_ascii=False) + "\n")


def lesson_sources(src: Path) -> list[Path]:
    return [p for p in sorted(src.glob("*.md")) if p.name.upper() != "README.MD"]


def check_lessons(src: Path, *, reference_check: bool = True, cache: Path | None = None,
                  paths: list[Path] | None = None, reference_for: set[Path] | None = None,
                  known_ids: dict[str, Path] | None = None) -> list:
    """Every check an author's slip can fail, for all lessons, before anything is written:
    headers, metadata and markers (rlf.judge.assign), one `lesson:` id per lesson, and every
    reference solution graded against its key in CPython (rlf.judge.buildcheck).

    Returns ``[(path, notebook, AssignResult or None)]``; raises :class:`LessonError` naming
    file, line and cell (1-based) for every problem found. ``paths`` replaces the lessons of
    ``src``; ``reference_for`` limits the reference check to those files; ``known_ids`` are the
    lesson ids of sources not in ``paths`` (:func:`lesson_ids`), for the clash check."""
    from rlf.judge.assign import assign_all
    from rlf.judge.metadata import MetadataError

    out, errors, where, owners = [], [], [], {}
    if known_ids:
        owners.update(known_ids)
    for path in (lesson_sources(src) if paths is None else paths):
        try:
            nb = load_lesson(path)
            nb["metadata"]["rlf"]["id"] = path.stem
            result = None
            if is_graded(nb):
                text = path.read_text(encoding="utf-8")
                try:
                    result = assign_all(nb, name=path.name)
                except MetadataError as e:
                    raise LessonError("invalid grading metadata:\n  " + where_in_source(path, text, nb, e.problems),
                                      places_in_source(path, text, nb, e.problems)) from None
        except LessonError as e:
            errors.append(str(e))
            where += e.where
            continue
        lesson = (nb["metadata"]["rlf"] or {}).get("lesson")
        if lesson:
            if lesson in owners and owners[lesson].resolve() != path.resolve():
                errors.append(f"{path}: lesson id {lesson!r} is also the id of {owners[lesson].name}; "
                              "every lesson needs its own (its gradebook rows and feedback files would collide)")
                where += _at(path, 1)
            owners.setdefault(lesson, path)
        out.append((path, nb, result))
    if not errors and reference_check:
        jobs = [(path, nb, result) for path, nb, result in out
                if result is not None and (reference_for is None or path in reference_for)]
        for path, nb, problems, free in _reference_checks(jobs, cache):
            text = path.read_text(encoding="utf-8")
            if problems:
                errors.append("a reference solution does not earn full marks against its key:\n  "
                              + where_in_source(path, text, nb, problems))
                where += places_in_source(path, text, nb, problems)
            if free:
                errors.append("the untouched student version earns points:\n  "
                              + where_in_source(path, text, nb, free))
                where += places_in_source(path, text, nb, free)
    if errors:
        raise LessonError("\n".join(errors), where)
    return out


def reference_summary(checked: list) -> list[str]:
    """One line per graded lesson of what :func:`check_lessons` graded, for the build's log:
    its auto-graded items and the points the reference earned on them (all of them, or the check
    would have stopped the build), what the untouched student version earned (nothing), and the
    rubric items left to a person."""
    out = []
    for path, _nb, result in checked:
        if result is None:
            continue
        ex = result.master.get("exercises", {})
        auto = [e for e in ex.values() if e.get("kind") != "rubric"]
        rubric = [e for e in ex.values() if e.get("kind") == "rubric"]
        pts = sum(float(e.get("points") or 0) for e in auto)
        line = (f"{path.stem} ({result.master.get('lesson')}): {len(auto)} auto-graded items; the reference earned "
                f"{pts:g}/{pts:g} points, the untouched version 0")
        if rubric:
            line += f"; {len(rubric)} rubric item{'s' if len(rubric) != 1 else ''} ({sum(float(e.get('points') or 0) for e in rubric):g} points) for a person"
        out.append(line)
    return out


HEADER_LESSON = re.compile(r"^\s+lesson:\s*['\"]?([A-Za-z0-9_.-]+)", re.M)


def lesson_ids(src: Path, *, skip: Path | None = None) -> dict[str, Path]:
    """The `lesson:` id of every source in `src` (from its YAML header alone, without jupytext:
    cheap enough for the dev loop's clash check on every save), but `skip`'s."""
    out = {}
    for p in lesson_sources(src):
        if skip is not None and p.resolve() == skip.resolve():
            continue
        text = p.read_text(encoding="utf-8", errors="replace")
        head = text.split("\n---", 1)[0] if text.startswith("---") else ""
        m = HEADER_LESSON.search(head)
        if m:
            out.setdefault(m.group(1), p)
    return out


def _reference_checks(jobs, cache: Path | None):
    """Grade each job's reference solutions, and its untouched student version, which must earn
    nothing (rlf.judge.buildcheck), one lesson after another; lessons that passed before with
    the same inputs (the cache) are skipped. (Worker processes were tried: on two shared cores
    they saved nothing and a spawned worker re-imports the caller's main module.)"""
    from rlf.judge.buildcheck import reference_problems, untouched_problems

    return [(p, nb, reference_problems(r, nb, name=p.name, cache=cache),
             untouched_problems(r, nb, name=p.name, cache=cache)) for p, nb, r in jobs]


def build_lessons(src: Path, out: Path, instructor_dir: Path, grader_dir: Path, *,
                  reference_check: bool = True, cache: Path | None = None, checked: list | None = None) -> dict:
    """Student notebooks into `out` (the site); instructor notebooks and the grader's master
    files (hidden tests, answer keys) into their own folders, which are never part of the site.

    Lessons with exercise cells go through the assign pipeline (rlf.judge.assign): solutions
    stripped, hidden tests and keys removed, locked cells locked. Others are copied as they are.
    ``checked`` is what :func:`check_lessons` returned, when the caller ran it already.
    """
    lessons, search = [], {}
    if checked is None:
        checked = check_lessons(src, reference_check=reference_check, cache=cache)
    for path, nb, result in checked:
        nb["metadata"]["rlf"]["id"] = path.stem
        graded = result is not None
        if graded:
            student, instructor = result.student, result.instructor
            master = dict(result.master, lesson_file=path.stem)
            grader_dir.mkdir(parents=True, exist_ok=True)
            (grader_dir / f"{path.stem}.master.json").write_text(json.dumps(master, indent=1) + "\n")
            exercises = sorted(master.get("exercises", {}))
        else:
            student = instructor = nb
            exercises = []
        hide_key_cells(student)
        digest = content_hash(student)
        student["metadata"]["rlf"]["content_hash"] = digest
        _write(out / f"{path.stem}.ipynb", student)
        _write(instructor_dir / f"{path.stem}.ipynb", instructor)
        lessons.append(manifest_entry(path.stem, nb, digest, exercises))
        search[path.stem] = search_entry(student)
    return {"schema": "rlf.lessons/1", "lessons": lessons,
            "search": {"schema": "rlf.search/1", "lessons": search}}


def main(argv=None) -> int:
    """``python tools/lessons.py [FILE.md ...]``: the build's lesson checks, without building.

    With files, checks them together with lessons/*.md (so a clashing lesson id is found) and
    grades only their reference solutions; without, checks every lesson."""
    import argparse

    root = Path(__file__).resolve().parent.parent
    ap = argparse.ArgumentParser(prog="python tools/lessons.py", description=main.__doc__.split("\n")[0])
    ap.add_argument("files", nargs="*", type=Path)
    args = ap.parse_args(argv)
    given = [f.resolve() for f in args.files]
    paths = sorted({p.resolve() for p in lesson_sources(root / "lessons")} | set(given))
    try:
        checked = check_lessons(root / "lessons", paths=paths, reference_for=set(given) if given else None,
                                cache=root / "build" / "reference-check.json")
    except LessonError as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    graded = [(path, nb, r) for path, nb, r in checked if r is not None and (not given or path in given)]
    for line in reference_summary(graded):
        print(f"  {line}")
    print(f"ok: {len(checked)} lessons checked; {len(graded)} graded lessons' reference solutions earn full marks, their untouched versions nothing")
    return 0


if __name__ == "__main__":
    sys.exit(main())
