// Loaded by lite/notebooks/index.html (tools/build.py). JupyterLite 0.6.4's in-browser kernels
// never answer comm_info_request, and the Jupyter widget manager asks for it before it restores
// the widget state saved in a notebook: a reopened lesson showed "Loading widget..." for ever
// instead of its last widgets (rlf.viz.GridWorldWidget). A Pyodide kernel never outlives its
// page, so a kernel that has not answered within 2 s has no live comms, and this answers for it:
// none. A real answer, from a kernel that gives one, wins the race.
(function () {
  "use strict";
  const NO_COMMS_AFTER_MS = 2000;

  function wrap(conn) {
    if (!conn || conn.__rlfCommInfo || typeof conn.requestCommInfo !== "function") return conn;
    conn.__rlfCommInfo = true;
    const ask = conn.requestCommInfo.bind(conn);
    conn.requestCommInfo = (content) =>
      Promise.race([
        ask(content),
        new Promise((resolve) => setTimeout(() => resolve({ header: { msg_type: "comm_info_reply" }, content: { status: "ok", comms: {} } }), NO_COMMS_AFTER_MS)),
      ]);
    return conn;
  }

  function patch(kernels) {
    if (kernels.__rlfCommInfo) return;
    kernels.__rlfCommInfo = true;
    const connectTo = kernels.connectTo.bind(kernels);
    kernels.connectTo = (options) => wrap(connectTo(options));
  }

  (function wait(tries) {
    const kernels = window.jupyterapp && window.jupyterapp.serviceManager && window.jupyterapp.serviceManager.kernels;
    if (kernels && typeof kernels.connectTo === "function") return patch(kernels);
    if (tries > 0) setTimeout(() => wait(tries - 1), 10);
  })(3000);
})();
