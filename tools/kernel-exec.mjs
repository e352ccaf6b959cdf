// Execute code in JupyterLite's own Pyodide kernel from a headless page, without the notebook
// UI: the same runtime a student uses, driven through JupyterLite's kernel service. Used by the
// headless grader, which needs output caps, time limits and a fresh kernel per submission.
import { errorOf, guardNetwork } from "./run-lessons.mjs";

/**
 * A page of the built JupyterLite site that can start kernels: lite/grade/, the notebook app with
 * its UI plugins left out (tools/build.py, GRADER_PAGE), no notebook open. `page: "notebooks"`
 * opens the students' own notebook page instead.
 */
export async function openKernelHost(browser, baseUrl, { page: app = "grade" } = {}) {
  const context = await browser.newContext();
  const external = await guardNetwork(context, baseUrl);
  const page = await context.newPage();
  await loadKernelPage(page, baseUrl, app);
  return { context, page, external, close: () => context.close() };
}

/** Load lite/<app>/ in `page` and wait until it can start kernels. */
export async function loadKernelPage(page, baseUrl, app = "grade") {
  // The kernel is the students' own; as on their notebook page, its worker starts booting
  // Pyodide while the app loads (tools/kernel_prewarm.py), and the first kernel started here
  // adopts it.
  await page.goto(`${baseUrl}lite/${app}/index.html`);
  await page.waitForFunction(() => window.jupyterapp && window.jupyterapp.serviceManager
    && window.jupyterapp.serviceManager.kernelspecs, null, { timeout: 120_000 });
  await page.evaluate(async () => {
    const sm = window.jupyterapp.serviceManager;
    await sm.ready;
    await sm.kernelspecs.ready;
    // In-page registry of running kernels, so Node can refer to them by id.
    window.__rlfKernels = new Map();
  });
}

/** Start a fresh kernel; resolves when it answered kernel_info. Returns its id. */
export async function startKernel(host, { timeoutMs = 120_000 } = {}) {
  return host.page.evaluate(async (timeoutMs) => {
    const sm = window.jupyterapp.serviceManager;
    // The kernel extension registers its factory while the app starts; until then startNew
    // says "No factory for kernel python".
    let kernel = null;
    for (const t0 = Date.now(); !kernel;) {
      try {
        kernel = await sm.kernels.startNew({ name: "python" });
      } catch (err) {
        if (!/No factory/.test(String(err)) || Date.now() - t0 > timeoutMs) throw err;
        await new Promise((r) => setTimeout(r, 50));
      }
    }
    const deadline = Date.now() + timeoutMs;
    await Promise.race([
      kernel.info,
      new Promise((_, rej) => setTimeout(() => rej(new Error("kernel did not start")), timeoutMs)),
    ]);
    while (kernel.status !== "idle") {
      if (Date.now() > deadline) throw new Error(`kernel not idle after ${timeoutMs / 1000} s`);
      await new Promise((r) => setTimeout(r, 50));
    }
    window.__rlfKernels.set(kernel.id, kernel);
    return kernel.id;
  }, timeoutMs);
}

/**
 * Run `code` in kernel `id`. Resolves with {status, outputs, truncated, seconds, error?}; status is
 * "ok", "error" or "timeout". Outputs beyond `maxOutputBytes` are dropped (and `truncated` set),
 * so a student's print storm cannot exhaust the grader. On timeout the kernel is shut down.
 */
export async function execute(host, id, code, { timeoutMs = 60_000, maxOutputBytes = 1 << 20 } = {}) {
  const r = await host.page.evaluate(async ({ id, code, timeoutMs, maxOutputBytes }) => {
    const kernel = window.__rlfKernels.get(id);
    if (!kernel) return { status: "dead", outputs: [], truncated: false, seconds: 0 };
    const t0 = performance.now();
    const outputs = [];
    let bytes = 0;
    let truncated = false;
    const future = kernel.requestExecute({ code, stop_on_error: true, allow_stdin: false, store_history: false });
    future.onIOPub = (msg) => {
      const t = msg.header.msg_type;
      if (!["stream", "execute_result", "display_data", "error"].includes(t)) return;
      const size = JSON.stringify(msg.content).length;
      if (t !== "error" && bytes + size > maxOutputBytes) {
        truncated = true;
        return;
      }
      bytes += size;
      outputs.push({ output_type: t, ...msg.content });
    };
    let timer;
    const timeout = new Promise((resolve) => { timer = setTimeout(() => resolve("timeout"), timeoutMs); });
    const reply = await Promise.race([future.done.then((m) => m.content), timeout]);
    clearTimeout(timer);
    const seconds = (performance.now() - t0) / 1000;
    if (reply === "timeout") {
      window.__rlfKernels.delete(id);
      try { await kernel.shutdown(); } catch { /* a wedged worker may not answer */ }
      try { kernel.dispose(); } catch { /* already gone */ }
      return { status: "timeout", outputs, truncated, seconds };
    }
    return { status: reply.status, outputs, truncated, seconds, reply: { ename: reply.ename, evalue: reply.evalue } };
  }, { id, code, timeoutMs, maxOutputBytes });
  const err = errorOf(r.outputs);
  if (err) r.error = err;
  return r;
}

export async function shutdownKernel(host, id) {
  await host.page.evaluate(async (id) => {
    const kernel = window.__rlfKernels.get(id);
    if (!kernel) return;
    window.__rlfKernels.delete(id);
    try { await kernel.shutdown(); } catch { /* ignore */ }
    try { kernel.dispose(); } catch { /* ignore */ }
  }, id);
}
