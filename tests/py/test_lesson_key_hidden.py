"""The answer-key cell of a graded lesson is in the student notebook (it must run) but its input
is collapsed (jupyter.source_hidden), and no other cell is."""

from __future__ import annotations

import json
import shutil
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tools"))
from lessons import build_lessons  # noqa: E402


def test_key_cell_is_collapsed_and_nothing_else(tmp_path) -> None:
    src = tmp_path / "src"
    src.mkdir()
    shutil.copy(ROOT / "lessons" / "04c-q-learning.md", src)
    manifest = build_lessons(src, tmp_path / "out", tmp_path / "instructor", tmp_path / "grader")
    nb = json.loads((tmp_path / "out" / "04c-q-learning.ipynb").read_text())
    hidden = [i for i, c in enumerate(nb["cells"]) if (c["metadata"].get("jupyter") or {}).get("source_hidden")]
    keys = [i for i, c in enumerate(nb["cells"]) if (c["metadata"].get("rlf") or {}).get("kind") == "key"]
    assert keys and hidden == keys
    key = nb["cells"][keys[0]]
    assert "install_key" in "".join(key["source"])  # still there, still runs
    assert key["metadata"]["nbgrader"]["locked"] is True
    # the manifest's content hash is the shipped notebook's
    assert manifest["lessons"][0]["content_hash"] == nb["metadata"]["rlf"]["content_hash"]
