"""Byte-compile the .py files of wheels and zips for Pyodide 0.27.7 (CPython 3.12.7).

Run by tools/pyodide_dist.py under a CPython 3.12 (any 3.12.x: they share the .pyc magic
number), because the build's own venv may be another Python:

    python3.12 tools/compile_pyc.py JOBS.json

JOBS.json is a list of {"src": path, "dst": path, "prefix": "/lib/python3.12/site-packages/",
"mode": "sourceless" | "pycache"}. Each archive is rewritten deterministically (same input,
same bytes): entries in their original order, fixed timestamps and permissions, and
unchecked-hash .pycs (PEP 552: no timestamp inside, the source is not re-read at import).

* "sourceless": every `x.py` is replaced by `x.pyc` next to it (what zipimport and
  SourcelessFileLoader load; tracebacks name the file and line but show no source).
* "pycache": `x.py` stays and `__pycache__/x.cpython-312.pyc` is added (the source stays
  available to tracebacks and inspect; more bytes and more files to unpack). An archive that
  is imported as a zip (job "zipimport": true, the stdlib's /lib/python312.zip) gets `x.pyc`
  next to `x.py` instead: zipimport never looks in `__pycache__`.

The code objects' file names are the paths the modules have inside Pyodide (`prefix` + the
path in the archive), so tracebacks and `__file__`-relative lookups name the real files.
Wheels get a fresh RECORD (path, sha256, size) for what they now contain.
"""

from __future__ import annotations

import base64
import hashlib
import importlib.util
import io
import json
import sys
import zipfile
from importlib._bootstrap_external import _code_to_hash_pyc  # the stdlib's own .pyc writer

EPOCH = (1980, 1, 1, 0, 0, 0)
TAG = sys.implementation.cache_tag  # "cpython-312"


def _record_line(name: str, data: bytes) -> str:
    digest = base64.urlsafe_b64encode(hashlib.sha256(data).digest()).rstrip(b"=").decode()
    return f"{name},sha256={digest},{len(data)}"


def _pyc(source: bytes, filename: str) -> bytes:
    code = compile(source, filename, "exec", dont_inherit=True, optimize=0)
    return bytes(_code_to_hash_pyc(code, importlib.util.source_hash(source), checked=False))


def compile_archive(data: bytes, prefix: str, mode: str, zipimport: bool = False) -> tuple[bytes, dict]:
    stats = {"compiled": 0, "failed": []}
    out: list[tuple[str, bytes]] = []
    record_name = None
    with zipfile.ZipFile(io.BytesIO(data)) as z:
        for info in z.infolist():
            if info.is_dir():
                continue
            name, body = info.filename, z.read(info)
            if name.endswith(".dist-info/RECORD"):
                record_name = name
                continue
            if not name.endswith(".py") or ".dist-info/" in name:
                out.append((name, body))
                continue
            try:
                pyc = _pyc(body, prefix + name)
            except SyntaxError as e:  # e.g. a py2-only test file: ship it as it is
                stats["failed"].append(f"{name}: {e.msg}")
                out.append((name, body))
                continue
            stats["compiled"] += 1
            if mode == "sourceless":
                out.append((name + "c", pyc))
            elif zipimport:
                out.append((name, body))
                out.append((name + "c", pyc))
            else:
                head, _, base = name.rpartition("/")
                out.append((name, body))
                out.append(((head + "/" if head else "") + f"__pycache__/{base[:-3]}.{TAG}.pyc", pyc))
    if record_name:
        lines = [_record_line(n, b) for n, b in out] + [f"{record_name},,"]
        out.append((record_name, ("\n".join(lines) + "\n").encode()))
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED, compresslevel=6) as z:
        for name, body in out:
            info = zipfile.ZipInfo(name, date_time=EPOCH)
            info.external_attr = 0o644 << 16
            info.compress_type = zipfile.ZIP_DEFLATED
            z.writestr(info, body, compresslevel=6)
    return buf.getvalue(), stats


def main(jobs_file: str) -> int:
    if sys.version_info[:2] != (3, 12):
        print(f"compile_pyc.py needs CPython 3.12 (Pyodide 0.27.7), not {sys.version}", file=sys.stderr)
        return 2
    report = {}
    for job in json.load(open(jobs_file)):
        with open(job["src"], "rb") as f:
            data, stats = compile_archive(f.read(), job["prefix"], job["mode"], job.get("zipimport", False))
        with open(job["dst"], "wb") as f:
            f.write(data)
        report[job["dst"]] = stats
    json.dump(report, sys.stdout)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
