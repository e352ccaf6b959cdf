"""Run Python in a fresh interpreter where ``import anywidget`` fails, as in plain CPython
without the widget libraries or under nbconvert: the widgets' fallback paths."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def run_without_anywidget(code: str) -> str:
    """stdout of ``code`` run with anywidget blocked and only the course's ``py/`` on the path."""
    out = subprocess.run([sys.executable, "-c", "import sys\nsys.modules['anywidget'] = None\n" + code],
                         capture_output=True, text=True, cwd=ROOT,
                         env={"PYTHONPATH": str(ROOT / "py"), "PATH": "/usr/bin:/bin"}, timeout=120)
    assert out.returncode == 0, out.stderr
    return out.stdout
