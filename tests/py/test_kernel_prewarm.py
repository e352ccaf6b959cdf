"""The build's kernel pre-start patch: exact edits, or a build error naming the file."""

import json
import re
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "tools"))
import kernel_prewarm  # noqa: E402
from pyodide_dist import BuildError  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
PAGE = ('x;initWorker(e){return crossOriginIsolated?new Worker(new URL(n.p+n.u(620),n.b),{type:void 0})'
        ':new Worker(new URL(n.p+n.u(352),n.b),{type:void 0})}initRemote(e){}')
WORKER = ('async initialize(e){await this.initRuntime(e),await this.initFilesystem(e)}'
          'async initKernel(e){let t=[],n=["ssl","sqlite3","ipykernel","comm","pyodide_kernel","jedi","ipython"],i=[];'
          'i.push("import pyodide_kernel"),await this._pyodide.runPythonAsync(i.join("\\n"))}'
          'async complete(e,t){await this.setup(t);let n=this._kernel.complete(e.code,e.cursor_pos);return n}'
          '},Fd=new ms;$t(Fd)},476:e=>{}')
HTML = '<head>\n    <script\n      id="jupyter-config-data"\n      type="application/json">{}</script></head>'


def _lite(tmp_path, page=PAGE, worker=WORKER, html=HTML):
    static = tmp_path / "lite" / kernel_prewarm.EXTENSION
    static.mkdir(parents=True)
    (static / "592.aaaa.js").write_text(page)
    (static / "352.cc74f63a8f779ace30b6.js").write_text(worker)
    (tmp_path / "lite" / "notebooks").mkdir()
    (tmp_path / "lite" / "notebooks" / "index.html").write_text(html)
    return tmp_path / "lite"


def test_the_patch_makes_the_kernel_adopt_and_the_worker_boot_early(tmp_path):
    lite = _lite(tmp_path)
    out = kernel_prewarm.apply(lite, ROOT / "site" / "lite" / kernel_prewarm.SCRIPT)
    static = lite / kernel_prewarm.EXTENSION
    assert out["worker_url"].endswith("static/352.cc74f63a8f779ace30b6.js?v=cc74f63a8f779ace30b6")
    page = (static / "592.aaaa.js").read_text()
    assert "self.rlfPrewarmedKernel(this.initRemoteOptions(e));if(w)return w;" in page
    assert page.endswith("initRemote(e){}") and "n.u(620)" in page and "n.u(352)" in page
    worker = (static / "352.cc74f63a8f779ace30b6.js").read_text()
    assert "await (this._rlfBoot?this._rlfBoot.catch(()=>this.initRuntime(e)):this.initRuntime(e))," in worker
    assert 'Fd=new ms;addEventListener("message",m=>{const o=m.data&&m.data.rlfPrewarm,q=m.data&&m.data.rlfPreImport;' in worker
    assert "Fd._pyodide.runPythonAsync(q).catch(()=>{})" in worker
    assert worker.endswith("$t(Fd)},476:e=>{}")
    # the output limits (site/lite/rlf_output_limit.py) run right after the kernel's own import
    pushed = re.search(r'i\.push\("import pyodide_kernel"\),i\.push\(("(?:[^"\\]|\\.)*")\)', worker)
    code = json.loads(pushed.group(1))
    assert "_m.install()" in code and "class OutputLimiter" in code
    compile(code, "initKernel", "exec")
    # ssl and jedi are not installed at start; jedi is loaded before the first completion
    assert 'n=["sqlite3","ipykernel","comm","pyodide_kernel","ipython"]' in worker
    assert ('_rlfJedi(){return this._rlfJediLoad||(this._rlfJediLoad=this._pyodide.loadPackage(["jedi"]).catch(()=>{}))}'
            "async complete(e,t){await this.setup(t);await this._rlfJedi();let n=this._kernel.complete(") in worker
    script = (lite / kernel_prewarm.SCRIPT).read_text()
    assert out["worker_url"] in script and "__RLF_KERNEL_WORKER__" not in script
    html = (lite / "notebooks" / "index.html").read_text()
    assert html.index('src="../rlf-kernel-prewarm.js"') < html.index('id="jupyter-config-data"')


@pytest.mark.parametrize("what, kwargs, message", [
    ("page", {"page": "initWorker(e){return new Worker(x)}"}, "expected PyodideKernel.initWorker in one chunk, found 0"),
    ("worker boot", {"worker": WORKER.replace("await this.initRuntime(e),", "")}, r"352\..*\.js: expected 'await this\.initRuntime"),
    ("worker expose", {"worker": WORKER.replace("$t(Fd)}", "")}, r"352\..*\.js: expected .* once, found it 0 times"),
    ("worker kernel import", {"worker": WORKER.replace('i.push("import pyodide_kernel"),', "")}, r"352\..*\.js: expected .*import pyodide_kernel"),
    ("start list", {"worker": WORKER.replace('"jedi",', "")}, r"352\..*\.js: expected '\[\"ssl\""),
    ("complete", {"worker": WORKER.replace("async complete(e,t){", "async complete(e){")}, r"352\..*\.js: expected 'async complete"),
    ("html", {"html": "<head></head>"}, r"index\.html: expected '<script"),
])
def test_a_bundle_that_changed_stops_the_build_naming_the_file(tmp_path, what, kwargs, message):
    with pytest.raises(BuildError, match=message):
        kernel_prewarm.apply(_lite(tmp_path, **kwargs), ROOT / "site" / "lite" / kernel_prewarm.SCRIPT)


DIST_LITE = ROOT / "dist" / "lite"


@pytest.mark.skipif(not (DIST_LITE / kernel_prewarm.SCRIPT).exists(), reason="site not built")
def test_the_built_site_carries_the_patch():
    static = DIST_LITE / kernel_prewarm.EXTENSION
    texts = {p.name: p.read_text(encoding="utf-8") for p in static.glob("*.js")}
    assert sum("self.rlfPrewarmedKernel(this.initRemoteOptions(e))" in t for t in texts.values()) == 1
    assert sum("this._rlfBoot?this._rlfBoot.catch" in t for t in texts.values()) == 1
    assert sum("await this._rlfJedi();" in t for t in texts.values()) == 1
    assert "__RLF_KERNEL_WORKER__" not in (DIST_LITE / kernel_prewarm.SCRIPT).read_text()
    assert sum("_m.install()" in t for t in texts.values()) == 1
