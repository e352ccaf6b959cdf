"""Turn lesson sources (jupytext MyST markdown, no outputs) into notebooks for the site.

Each source is `lessons/<id>.md` whose YAML header carries, besides jupytext's own keys,
a `rlf:` block: `title`, `section` (the chapter's section number it mirrors), `minutes`
(estimated time) and `bloom` (the Bloom level it aims at).
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import jupytext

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


def build_lessons(src: Path, out: Path) -> dict:
    out.mkdir(parents=True, exist_ok=True)
    lessons = []
    for path in sorted(src.glob("*.md")):
        if path.name.upper() == "README.MD":
            continue
        nb = load_lesson(path)
        (out / f"{path.stem}.ipynb").write_text(json.dumps(nb, indent=1, ensure_ascii=False) + "\n")
        meta = nb["metadata"]["rlf"]
        lessons.append({"id": path.stem, "path": f"lessons/{path.stem}.ipynb", **meta})
    return {"schema": "rlf.lessons/1", "lessons": lessons}
