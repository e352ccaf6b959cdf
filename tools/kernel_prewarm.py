"""Start the Pyodide kernel's worker while the notebook app is still loading.

JupyterLite creates the kernel's Web Worker only once the whole notebook app has loaded and
opened the notebook (about 1.5 s after navigation on a warm visit here), and the worker then
spends most of the start booting Pyodide and unpacking the start packages, work that needs
nothing from the notebook. This build step lets that boot begin at once, on the other core:

* ``lite/rlf-kernel-prewarm.js`` (from site/lite/rlf-kernel-prewarm.js), loaded first by
  ``lite/notebooks/index.html``, creates the kernel's worker from the same chunk and sends it
  the runtime options from jupyter-lite.json;
* the worker chunk, on that message, starts its own ``initRuntime`` (loadPyodide and the
  start packages), then imports the modules the kernel will import (IPython, micropip, ...,
  not pyodide_kernel itself, which makes the shell); ``initialize`` later awaits that boot
  instead of starting its own;
* ``PyodideKernel.initWorker`` asks the page for that worker first. It gets it only when the
  options the kernel computes are exactly the ones the worker booted with; otherwise the
  early worker is terminated and the kernel makes its own, as without this step.

It also puts site/lite/rlf_output_limit.py into the worker, run right after ``import
pyodide_kernel``: the kernel's output is coalesced and capped per cell, so a printing loop cannot
freeze the page (issue 33; see that file). And it leaves ssl and jedi out of what the kernel
installs at start (a lesson needs neither to start; a cell's `import ssl` loads it, and jedi is
loaded before the first completion).

The changes are exact string replacements in the pinned jupyterlite-pyodide-kernel 0.6.1
bundle; the build stops, naming the file, when a string is not there exactly once.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

from pyodide_dist import BuildError

EXTENSION = Path("extensions") / "@jupyterlite" / "pyodide-kernel-extension" / "static"
SCRIPT = "rlf-kernel-prewarm.js"

# page side: PyodideKernel.initWorker (chunk ids: 620 with cross-origin isolation, else NNN)
_INIT_WORKER = re.compile(
    r"initWorker\(e\)\{return crossOriginIsolated\?new Worker\(new URL\(n\.p\+n\.u\((\d+)\),n\.b\),\{type:void 0\}\)"
    r":new Worker\(new URL\(n\.p\+n\.u\((\d+)\),n\.b\),\{type:void 0\}\)\}")
_ADOPT = ("initWorker(e){{const w=!crossOriginIsolated&&self.rlfPrewarmedKernel&&"
          "self.rlfPrewarmedKernel(this.initRemoteOptions(e));if(w)return w;"
          "return crossOriginIsolated?new Worker(new URL(n.p+n.u({coi}),n.b),{{type:void 0}})"
          ":new Worker(new URL(n.p+n.u({plain}),n.b),{{type:void 0}})}}")
# worker side: the exposed kernel object, and initialize's first step
_EXPOSE = re.compile(r"(\w+)=new (\w+);(\$?\w+)\(\1\)\}")
_BOOT = "await this.initRuntime(e),"
_BOOT_AWAITED = "await (this._rlfBoot?this._rlfBoot.catch(()=>this.initRuntime(e)):this.initRuntime(e)),"
# worker side: initKernel's list of Python lines, whose last is the kernel's own import
_KERNEL_IMPORT = re.compile(r'(\w+)\.push\("import pyodide_kernel"\)')
OUTPUT_LIMIT = "rlf_output_limit.py"
_HTML_ANCHOR = '<script\n      id="jupyter-config-data"'
# worker side: what the kernel installs at start when jupyter-lite.json does not load it. ssl
# (with openssl, 2.1 MB) and jedi (with parso, 1.1 MB) are left out: a lesson needs neither to
# start. `import ssl` in a cell still loads it (the kernel loads what a cell imports, from the
# lock); jedi is loaded before the first completion (_COMPLETE). sqlite3 stays: IPython's
# history module imports it unconditionally.
_START_LIST = '["ssl","sqlite3","ipykernel","comm","pyodide_kernel","jedi","ipython"]'
_START_LIST_DEFERRED = '["sqlite3","ipykernel","comm","pyodide_kernel","ipython"]'
_COMPLETE = "async complete(e,t){await this.setup(t);"
_COMPLETE_JEDI = ("_rlfJedi(){{return this._rlfJediLoad||(this._rlfJediLoad=this._pyodide.loadPackage([\"jedi\"])"
                  ".catch(()=>{{}}))}}async complete(e,t){{await this.setup(t);await this._rlfJedi();")


def _once(text: str, pattern: re.Pattern | str, where: str) -> re.Match | None:
    """The one match of `pattern` in `text` (a regex's match, or None for a plain string)."""
    if isinstance(pattern, re.Pattern):
        found, shown = list(pattern.finditer(text)), pattern.pattern
        n = len(found)
    else:
        found, shown, n = [None], pattern, text.count(pattern)
    if n != 1:
        raise BuildError(f"{where}: expected {shown[:80]!r} once, found it {n} times "
                         "(has jupyterlite-pyodide-kernel changed? see tools/kernel_prewarm.py)")
    return found[0]


def _chunk_url(static: Path, chunk_id: str) -> str:
    files = sorted(static.glob(f"{chunk_id}.*.js"))
    if len(files) != 1:
        raise BuildError(f"{static}: expected one worker chunk {chunk_id}.*.js, found {len(files)}")
    digest = files[0].name.split(".")[1]
    return f"{EXTENSION.as_posix()}/{files[0].name}?v={digest}"  # the URL the kernel itself uses


def _output_limit_code(script_source: Path) -> str:
    """Python that runs site/lite/rlf_output_limit.py as a module and installs it; a failure
    leaves the kernel as it was (and says so on the console)."""
    source = (script_source.parent / OUTPUT_LIMIT).read_text(encoding="utf-8")
    return "\n".join([
        "try:",
        "    import sys as _s, types as _t",
        "    _m = _t.ModuleType('rlf_output_limit')",
        f"    exec(compile({json.dumps(source)}, 'rlf_output_limit.py', 'exec'), _m.__dict__)",
        "    _s.modules['rlf_output_limit'] = _m",
        "    _m.install()",
        "    del _s, _t, _m",
        "except Exception as _e:",
        "    print('rlf: output limits not installed:', repr(_e), file=__import__('sys').__stderr__)",
    ])


def apply(lite: Path, script_source: Path) -> dict:
    """Patch the built JupyterLite site at `lite` (dist/lite); return what was changed."""
    static = lite / EXTENSION
    pages = [p for p in sorted(static.glob("*.js")) if _INIT_WORKER.search(p.read_text(encoding="utf-8"))]
    if len(pages) != 1:
        raise BuildError(f"{static}: expected PyodideKernel.initWorker in one chunk, found {len(pages)}")
    page = pages[0]
    text = page.read_text(encoding="utf-8")
    m = _once(text, _INIT_WORKER, page.name)
    coi, plain = m.group(1), m.group(2)
    page.write_text(text[:m.start()] + _ADOPT.format(coi=coi, plain=plain) + text[m.end():], encoding="utf-8")

    worker = next(iter(sorted(static.glob(f"{plain}.*.js"))), None)
    if worker is None:
        raise BuildError(f"{static}: no worker chunk {plain}.*.js")
    text = worker.read_text(encoding="utf-8")
    _once(text, _BOOT, worker.name)
    text = text.replace(_BOOT, _BOOT_AWAITED)
    k = _once(text, _KERNEL_IMPORT, worker.name)
    text = text[:k.start()] + k.group(0) + f",{k.group(1)}.push({json.dumps(_output_limit_code(script_source))})" + text[k.end():]
    _once(text, _START_LIST, worker.name)
    text = text.replace(_START_LIST, _START_LIST_DEFERRED)
    _once(text, _COMPLETE, worker.name)
    text = text.replace(_COMPLETE, _COMPLETE_JEDI.format())
    e = _once(text, _EXPOSE, worker.name)
    obj = e.group(1)
    # boot, then import what the kernel will import (a failed import only loses the head start)
    listen = (f'{obj}=new {e.group(2)};addEventListener("message",m=>{{const o=m.data&&m.data.rlfPrewarm,'
              f'q=m.data&&m.data.rlfPreImport;o&&!{obj}._rlfBoot&&({obj}._rlfBoot={obj}.initRuntime(o)'
              f'.then(()=>q&&{obj}._pyodide.runPythonAsync(q).catch(()=>{{}})))}});{e.group(3)}({obj})}}')
    worker.write_text(text[:e.start()] + listen + text[e.end():], encoding="utf-8")

    url = _chunk_url(static, plain)
    script = script_source.read_text(encoding="utf-8")
    if script.count("__RLF_KERNEL_WORKER__") != 1:
        raise BuildError(f"{script_source}: no __RLF_KERNEL_WORKER__ placeholder")
    (lite / SCRIPT).write_text(script.replace("__RLF_KERNEL_WORKER__", url), encoding="utf-8")

    html = lite / "notebooks" / "index.html"
    text = html.read_text(encoding="utf-8")
    _once(text, _HTML_ANCHOR, str(html))
    html.write_text(text.replace(_HTML_ANCHOR, f'<script src="../{SCRIPT}"></script>\n    {_HTML_ANCHOR}'),
                    encoding="utf-8")
    return {"page_chunk": page.name, "worker_chunk": worker.name, "worker_url": url}
