"""Turn lesson sources (jupytext MyST markdown, no outputs) into notebooks for the site.

Each source is `lessons/<id>.md` whose YAML header carries, besides jupytext's own keys,
a `rlf:` block: `title`, `section` (the chapter's section number it mirrors), `minutes`
(estimated time) and `bloom` (the Bloom level it aims at).
"""

from __future__ import annotations

import hashlib
import json
import re
import sys
from pathlib import Path

import jupytext

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "py"))

ID = re.compile(r"^\d{2}[a-z]?-[a-z0-9-]+$")
KERNELSPEC = {"name": "python", "display_name": "Python (Pyodide)", "language": "python"}


class LessonError(ValueError):
    pass


def load_lesson(path: Path) -> dict:
    """Read one source into an nbformat-4 dict, checking its header."""
    if not ID.match(path.stem):
        raise LessonError(f"{path}: lesson file names look like '06a-q-learning-frozenlake.md' ({ID.pattern})")
    nb = jupytext.read(path, fmt="md:myst")
    meta = nb.metadata.get("rlf")
    if not isinstance(meta, dict) or not {"title", "section"} <= meta.keys():
        raise LessonError(f"{path}: the header needs an 'rlf:' block with at least title and section")
    for i, cell in enumerate(nb.cells):
        if cell.cell_type == "code" and (cell.get("outputs") or cell.get("execution_count")):
            raise LessonError(f"{path}: cell {i} carries outputs; sources must not")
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


def _write(path: Path, nb: dict) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(nb, indent=1, ensure_ascii=False) + "\n")


def build_lessons(src: Path, out: Path, instructor_dir: Path, grader_dir: Path) -> dict:
    """Student notebooks into `out` (the site); instructor notebooks and the grader's master
    files (hidden tests, answer keys) into their own folders, which are never part of the site.

    Lessons with exercise cells go through the assign pipeline (rlf.grading.assign): solutions
    stripped, hidden tests and keys removed, locked cells locked. Others are copied as they are.
    """
    from rlf.grading.assign import assign_all  # the course package, from py/

    lessons, search = [], {}
    for path in sorted(src.glob("*.md")):
        if path.name.upper() == "README.MD":
            continue
        nb = load_lesson(path)
        nb["metadata"]["rlf"]["id"] = path.stem
        graded = is_graded(nb)
        if graded:
            result = assign_all(nb, name=path.name)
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
        meta = {k: v for k, v in nb["metadata"]["rlf"].items() if k in ("title", "section", "minutes", "bloom")}
        lessons.append({"id": path.stem, "path": f"lessons/{path.stem}.ipynb", "graded": graded,
                        "content_hash": digest, "exercises": exercises, **meta})
        search[path.stem] = search_entry(student)
    return {"schema": "rlf.lessons/1", "lessons": lessons,
            "search": {"schema": "rlf.search/1", "lessons": search}}
