// Boot the Pyodide kernel's worker while the notebook app loads (see tools/kernel_prewarm.py,
// which fills in the worker's URL and loads this first from lite/notebooks/index.html).
// The kernel takes this worker only if its own runtime options are the same; otherwise the
// worker is ended and the kernel starts one as usual. State for tests: self.rlfPrewarm.
(function () {
  "use strict";
  // times in ms since this page's navigation started
  // What `import pyodide_kernel` imports, minus pyodide_kernel (it makes the shell, whose
  // state must come from the kernel's own start): importing it while the notebook app is
  // still loading takes that time off the start. Plain imports, no other effect.
  // (Not jedi: it is loaded on the first completion, tools/kernel_prewarm.py.)
  const PRE_IMPORT = "import micropip, piplite.piplite, comm, ipykernel, IPython, IPython.display, "
    + "IPython.core.interactiveshell, IPython.core.completer, IPython.core.magics";
  const state = { started: false, adopted: false, reason: "", at: { script: performance.now() } };
  self.rlfPrewarm = state;
  if (self.crossOriginIsolated || typeof Worker === "undefined") {
    state.reason = "not available here";
    return;
  }
  // the lite/ folder: this script's own, or the parent of the notebooks/ page
  const lite = document.currentScript ? new URL(".", document.currentScript.src) : new URL("..", location.href);
  let worker = null;
  let options = null;
  let taken = false;
  const end = (why) => {
    if (worker) worker.terminate();
    worker = null;
    state.reason = why;
  };

  fetch(new URL("jupyter-lite.json", lite))
    .then((res) => {
      if (!res.ok) throw new Error(`jupyter-lite.json: HTTP ${res.status}`);
      return res.json();
    })
    .then((config) => {
      const data = config["jupyter-config-data"] || {};
      const kernel = (data.litePluginSettings || {})["@jupyterlite/pyodide-kernel-extension:kernel"] || {};
      if (taken) return;
      if (!kernel.pyodideUrl) throw new Error("jupyter-lite.json names no pyodideUrl");
      const pyodideUrl = new URL(kernel.pyodideUrl, lite).href;
      options = {
        pyodideUrl,
        indexUrl: pyodideUrl.slice(0, pyodideUrl.lastIndexOf("/") + 1),
        loadPyodideOptions: kernel.loadPyodideOptions || {},
      };
      worker = new Worker(new URL("__RLF_KERNEL_WORKER__", lite));
      worker.postMessage({ rlfPrewarm: options, rlfPreImport: PRE_IMPORT });
      state.started = true;
      state.at.worker = performance.now();
      // a page that never starts a kernel does not keep a Python running
      setTimeout(() => {
        if (!taken) {
          taken = true;
          end("no kernel asked for it");
        }
      }, 120_000);
    })
    .catch((err) => {
      state.reason = `no early start: ${err.message}`;
    });

  // Called once by PyodideKernel.initWorker with the options it will initialize with.
  self.rlfPrewarmedKernel = (real) => {
    if (taken) return null;
    taken = true;
    if (!worker) {
      state.reason ||= "the kernel asked before the worker started";
      return null;
    }
    const same = real.pyodideUrl === options.pyodideUrl && real.indexUrl === options.indexUrl
      && JSON.stringify(real.loadPyodideOptions) === JSON.stringify(options.loadPyodideOptions);
    if (!same) {
      end("the kernel's options differ");
      return null;
    }
    state.adopted = true;
    state.at.adopted = performance.now();
    const w = worker;
    worker = null;
    return w;
  };
})();
