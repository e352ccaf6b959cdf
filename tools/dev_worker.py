"""The Python side of `npm run dev` (tools/dev.mjs): one long-lived process, so that a rebuild
pays for jupytext, nbformat and the grading pipeline once, not per edit.

Reads one JSON request per line on stdin, answers one JSON line on stdout with the request's
"id" (tools/json-lines.mjs), after a first line {"ready": true} once the imports are done:

  {"op": "lesson", "path": "lessons/04c-q-learning.md", "dist": "dist", "out": "build/dev-overlay"}
      -> {"ok": true, "id", "seconds"}  the student notebook as lite/files/lessons/<id>.ipynb,
         the instructor one as lite/files/instructor/<id>.ipynb (the side-by-side view), both
         listed for JupyterLite, lessons.json and search-index.json updated. Everything is
         written into `out`, an overlay the dev server serves in front of dist/: dist/ stays
         the student site of the last build (instructor notebooks never land in it).
      -> {"ok": false, "error", "file", "cell", "line"}  when the source or its metadata is bad
  {"op": "wheel", "dist": "dist", "out": "build/dev-overlay"}
      -> the rlf wheel rebuilt from py/ (byte-compiled as the build does) with its sha256 in
         pyodide-lock.json, both into the overlay
"""

from __future__ import annotations

import hashlib
import json
import shutil
import sys
import tempfile
import time
import traceback
from datetime import datetime, timezone
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from lessons import LessonError, check_lessons, content_hash, hide_key_cells, lesson_ids, manifest_entry, search_entry  # noqa: E402
import rlf.judge.assign  # noqa: E402,F401  (imported once, not per edit)
import rlf.judge.buildcheck  # noqa: E402,F401

ROOT = Path(__file__).resolve().parent.parent


def failure(err: Exception, src: Path) -> dict:
    """A refused lesson as the dev server shows it: the build's own message, and its first place
    (file relative to the repo, cell and line 1-based as JupyterLab and editors count) from the
    error's structured ``where``, not parsed back out of the text."""
    where = next((w for w in getattr(err, "where", []) if w.get("line") or w.get("cell")), None)
    where = where or {"file": str(src), "line": None, "cell": None}
    try:
        rel = str(Path(where["file"]).resolve().relative_to(ROOT))
    except ValueError:
        rel = str(where["file"])
    return {"ok": False, "error": str(err), "file": rel, "cell": where.get("cell"), "line": where.get("line")}


class Site:
    """dist/ to read, an overlay to write (and to read first)."""

    def __init__(self, dist: Path, out: Path):
        self.dist, self.out = dist, out

    def read(self, rel: str) -> Path:
        return self.out / rel if (self.out / rel).exists() else self.dist / rel

    def write(self, rel: str) -> Path:
        path = self.out / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        return path


def _now() -> str:
    return datetime.now(timezone.utc).strftime("%Y-%m-%dT%H:%M:%S.%fZ")


def _list_in_contents(site: Site, folder: str, name: str, size: int) -> None:
    """Add or refresh `folder/name` in JupyterLite's static contents listing."""
    api = "lite/api/contents"
    listing_src = site.read(f"{api}/{folder}/all.json")
    now = _now()
    if listing_src.exists():
        listing = json.loads(listing_src.read_text())
    else:
        listing = {"content": [], "created": now, "format": "json", "hash": None, "hash_algorithm": None,
                   "last_modified": now, "mimetype": None, "name": folder, "path": folder, "size": None,
                   "type": "directory", "writable": True}
        top = json.loads(site.read(f"{api}/all.json").read_text())
        if not any(c.get("path") == folder for c in top["content"]):
            top["content"].append({**{k: v for k, v in listing.items() if k != "content"}, "content": None,
                                   "format": None})
            site.write(f"{api}/all.json").write_text(json.dumps(top))
    entry = {"content": None, "created": now, "format": None, "hash": None, "hash_algorithm": None,
             "last_modified": now, "mimetype": None, "name": name, "path": f"{folder}/{name}", "size": size,
             "type": "notebook", "writable": True}
    listing["content"] = [c for c in listing["content"] if c.get("name") != name] + [entry]
    listing["last_modified"] = now
    site.write(f"{api}/{folder}/all.json").write_text(json.dumps(listing))


def _write_nb(path: Path, nb: dict) -> int:
    path.parent.mkdir(parents=True, exist_ok=True)
    data = json.dumps(nb, indent=1, ensure_ascii=False) + "\n"
    tmp = path.with_suffix(".tmp")
    tmp.write_text(data)
    tmp.replace(path)
    return len(data.encode())


def build_lesson(src: Path, site: Site) -> dict:
    """Rebuild one saved lesson into the overlay after the build's own checks of it
    (tools/lessons.py `check_lessons`: headers, metadata, markers, its lesson id against the other
    sources' and its reference solutions graded against their keys), so that the dev loop never
    publishes what `npm run build` would refuse."""
    t0 = time.perf_counter()
    try:
        [(_, nb, result)] = check_lessons(src.parent, paths=[src], reference_for={src},
                                          cache=ROOT / "build" / "reference-check.json",
                                          known_ids=lesson_ids(src.parent, skip=src))
        if result is not None:
            student, instructor = result.student, result.instructor
        else:
            student = instructor = nb
    except LessonError as e:
        return failure(e, src)
    except Exception as e:  # a bug in a transform: still say which lesson
        return {**failure(e, src), "error": f"{type(e).__name__}: {e}", "traceback": traceback.format_exc(limit=6)}
    hide_key_cells(student)
    digest = content_hash(student)
    student["metadata"]["rlf"]["content_hash"] = digest
    size = _write_nb(site.write(f"lite/files/lessons/{src.stem}.ipynb"), student)
    _list_in_contents(site, "lessons", f"{src.stem}.ipynb", size)
    isize = _write_nb(site.write(f"lite/files/instructor/{src.stem}.ipynb"), instructor)
    _list_in_contents(site, "instructor", f"{src.stem}.ipynb", isize)
    manifest_src = site.read("lessons.json")
    if manifest_src.exists():
        manifest = json.loads(manifest_src.read_text())
        entry = manifest_entry(src.stem, nb, digest)
        old = next((l for l in manifest["lessons"] if l["id"] == src.stem), None)
        if old is not None:
            old.update(entry)
        else:
            manifest["lessons"].append({**entry, "exercises": []})
            manifest["lessons"].sort(key=lambda l: l["id"])
        site.write("lessons.json").write_text(json.dumps(manifest, indent=1) + "\n")
        search_src = site.read("search-index.json")
        if search_src.exists():
            search = json.loads(search_src.read_text())
            search["lessons"][src.stem] = search_entry(student)
            site.write("search-index.json").write_text(json.dumps(search) + "\n")
    return {"ok": True, "id": src.stem, "seconds": round(time.perf_counter() - t0, 3)}


def rebuild_wheel(site: Site) -> dict:
    """py/ changed: a new rlf wheel, byte-compiled as the build does, in place of the shipped
    one, with its sha256 in the shipped pyodide-lock.json (Pyodide checks it)."""
    import os
    import subprocess

    from build_wheel import build_wheel
    from pyodide_dist import INSTALL_PREFIX, find_python312

    t0 = time.perf_counter()
    lock = json.loads(site.read("lite/static/pyodide/pyodide-lock.json").read_text())
    entry = lock["packages"]["rlf"]
    target = site.write(f"lite/static/pyodide/{entry['file_name']}")
    mode = os.environ.get("RLF_PYC_MODE", "sourceless")
    with tempfile.TemporaryDirectory() as tmp:
        wheel = build_wheel(Path(tmp))
        python = find_python312()
        if mode != "off" and python:
            job = [{"src": str(wheel), "dst": str(Path(tmp) / "compiled.whl"), "mode": mode,
                    "prefix": INSTALL_PREFIX[entry.get("install_dir", "site")]}]
            (Path(tmp) / "jobs.json").write_text(json.dumps(job))
            r = subprocess.run([python, str(ROOT / "tools" / "compile_pyc.py"), str(Path(tmp) / "jobs.json")],
                               capture_output=True, text=True)
            if r.returncode != 0:
                return {"ok": False, "error": f"byte-compiling the rlf wheel failed: {r.stderr.strip()[-1500:]}",
                        "file": "py/", "cell": None, "line": None}
            wheel = Path(job[0]["dst"])
        shutil.copy2(wheel, target)
    entry["sha256"] = hashlib.sha256(target.read_bytes()).hexdigest()
    site.write("lite/static/pyodide/pyodide-lock.json").write_text(json.dumps(lock, indent=1, sort_keys=True) + "\n")
    return {"ok": True, "file": entry["file_name"], "seconds": round(time.perf_counter() - t0, 3)}


def answer(req: dict) -> dict:
    """The answer to one request (the module docstring lists them)."""
    site = Site(Path(req.get("dist") or ROOT / "dist"), Path(req.get("out") or ROOT / "build" / "dev-overlay"))
    if req["op"] == "lesson":
        return build_lesson(Path(req["path"]).resolve(), site)
    if req["op"] == "wheel":
        return rebuild_wheel(site)
    return {"ok": False, "error": f"unknown op {req['op']!r}"}


def main() -> None:
    print(json.dumps({"ready": True}), flush=True)  # the imports above are done
    for line in filter(str.strip, sys.stdin):
        req = {}
        try:
            req = json.loads(line)
            out = answer(req)
        except Exception as e:  # a failed rebuild is an answer, never the end of the session
            out = {"ok": False, "error": f"{type(e).__name__}: {e}", "traceback": traceback.format_exc(limit=6)}
        print(json.dumps({**out, "id": req.get("id") if isinstance(req, dict) else None}), flush=True)


if __name__ == "__main__":
    main()
