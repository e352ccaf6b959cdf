"""Build the course package py/rlf as a reproducible pure-Python (no-arch) wheel.

Byte-identical output for identical sources: files are sorted and every zip entry gets the
same timestamp, so the wheel's sha256 (recorded in the shipped pyodide-lock.json) only
changes when the code does.
"""

from __future__ import annotations

import base64
import hashlib
import re
import tomllib
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
EPOCH = (2020, 1, 1, 0, 0, 0)
# The judge's folder (py/rlf/judge/: the planner, the judge, the solvers that compute the
# expected answers, the assign pipeline, the gradebook) runs only on the grading machine, from
# py/; none of it reaches a student's runtime. It is left out whole, so a new judge-side module
# cannot ship by being forgotten in a list. tests/py/test_grading_boundary.py checks the wheel.
JUDGE_FOLDER = "judge"


def ships(rel: str) -> bool:
    """Whether a file of py/rlf (``rel``, a POSIX path relative to it) goes into the wheel."""
    return rel.split("/", 1)[0] != JUDGE_FOLDER
# Built files the wheel carries besides py/: the widget front end, bundled by vite from
# site/src/widgets/index.js (vite.widget.config.js), read by rlf.viz.widgets as its _esm.
WIDGET_BUNDLE = ROOT / "build" / "widget" / "widget.js"
BUILT_FILES = {"viz/static/widget.js": WIDGET_BUNDLE}


def _record_hash(data: bytes) -> str:
    digest = hashlib.sha256(data).digest()
    return "sha256=" + base64.urlsafe_b64encode(digest).rstrip(b"=").decode()


def build_wheel(out_dir: Path, *, require_built: bool = False) -> Path:
    """The wheel, with the built files of BUILT_FILES that exist (all of them, or an error,
    with ``require_built``: the course build)."""
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    name, version = project["name"], project["version"]
    init = (ROOT / "py" / name / "__init__.py").read_text()
    m = re.search(r'__version__ = "([^"]+)"', init)
    if not m or m.group(1) != version:
        raise SystemExit(f"py/{name}/__init__.py __version__ must equal pyproject version {version}")
    dist_info = f"{name}-{version}.dist-info"
    files: list[tuple[str, bytes]] = []
    src = ROOT / "py" / name
    for path in sorted(src.rglob("*")):
        if path.is_dir() or "__pycache__" in path.parts or path.suffix in {".pyc", ".pyo"}:
            continue
        if not ships(path.relative_to(src).as_posix()):
            continue
        files.append((f"{name}/{path.relative_to(src).as_posix()}", path.read_bytes()))
    for rel, built in sorted(BUILT_FILES.items()):
        if built.exists():
            files.append((f"{name}/{rel}", built.read_bytes()))
        elif require_built:
            raise SystemExit(f"{built} is missing: build it first (vite build -c vite.widget.config.js)")
    requires = "".join(f"Requires-Dist: {d}\n" for d in project.get("dependencies", []))
    metadata = (
        f"Metadata-Version: 2.1\nName: {name}\nVersion: {version}\n"
        f"Summary: {project.get('description', '')}\nRequires-Python: {project.get('requires-python', '')}\n"
        f"{requires}"
    ).encode()
    wheel = b"Wheel-Version: 1.0\nGenerator: rlf-build-wheel\nRoot-Is-Purelib: true\nTag: py3-none-any\n"
    files += [(f"{dist_info}/METADATA", metadata), (f"{dist_info}/WHEEL", wheel),
              (f"{dist_info}/top_level.txt", f"{name}\n".encode())]
    record = "".join(f"{p},{_record_hash(d)},{len(d)}\n" for p, d in files) + f"{dist_info}/RECORD,,\n"
    files.append((f"{dist_info}/RECORD", record.encode()))

    out_dir.mkdir(parents=True, exist_ok=True)
    target = out_dir / f"{name}-{version}-py3-none-any.whl"
    with zipfile.ZipFile(target, "w", compression=zipfile.ZIP_DEFLATED) as z:
        for path, data in files:
            info = zipfile.ZipInfo(path, date_time=EPOCH)
            info.external_attr = 0o644 << 16
            info.compress_type = zipfile.ZIP_DEFLATED
            z.writestr(info, data)
    return target


if __name__ == "__main__":
    print(build_wheel(ROOT / "build" / "wheels"))
