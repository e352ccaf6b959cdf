// The grader's host page (lite/grade/, tools/build.py GRADER_PAGE) runs the students' own kernel
// without the notebook UI: the same Pyodide, packages and kernel extension as the notebook page,
// with none of the notebook's UI plugins started, and no drive: the kernel's files are its own,
// in memory, so nothing in the browser's storage reaches it.
import { expect, test } from "@playwright/test";
import { execute, openKernelHost, startKernel } from "../../tools/kernel-exec.mjs";
import { outputText } from "../../tools/run-lessons.mjs";

const PROBE = `
import json, os, sys, pyodide, numpy, matplotlib, gymnasium, rlf
from importlib.metadata import version
open("probe.txt", "w").write("written")
print(json.dumps({"pyodide": pyodide.__version__, "python": sys.version, "cwd": os.getcwd(),
  "versions": {p: version(p) for p in ("numpy", "matplotlib", "gymnasium", "ipykernel", "pyodide-kernel", "rlf")},
  "modules": sorted(m for m in ("IPython", "ipykernel", "pyodide_kernel", "comm", "jedi") if m in sys.modules),
  "read_back": open("probe.txt").read()}))
`;

async function probe(browser, baseURL, app) {
  const host = await openKernelHost(browser, baseURL, { page: app });
  try {
    const id = await startKernel(host);
    const r = await execute(host, id, PROBE, { timeoutMs: 120_000 });
    expect(r.status, JSON.stringify(r.error)).toBe("ok");
    const plugins = await host.page.evaluate(() => window.jupyterapp.listPlugins()
      .filter((p) => window.jupyterapp.isPluginActivated(p)));
    expect(host.external, "requests that left the site").toEqual([]);
    return { report: JSON.parse(outputText(r.outputs).trim().split("\n").pop()), plugins };
  } finally {
    await host.close();
  }
}

test("the grader's page runs the students' kernel, with the notebook UI left out", async ({ browser, baseURL }) => {
  test.setTimeout(5 * 60_000);
  const grade = await probe(browser, baseURL, "grade");
  const notebooks = await probe(browser, baseURL, "notebooks");
  const { cwd: gradeCwd, ...gradeRest } = grade.report;
  const { cwd: notebookCwd, ...notebookRest } = notebooks.report;
  expect(gradeRest).toEqual(notebookRest);
  expect(notebookCwd).toBe("/drive");
  expect(gradeCwd).toBe("/home/pyodide"); // Pyodide's own, in memory: no drive is mounted
  expect(grade.report.read_back).toBe("written");
  // jedi is loaded on the first completion, not at start (tools/kernel_prewarm.py)
  expect(grade.report.modules).toEqual(["IPython", "comm", "ipykernel", "pyodide_kernel"]);
  for (const p of ["@jupyterlite/pyodide-kernel-extension:kernel", "@jupyterlite/services-extension:kernel-manager"]) {
    expect(grade.plugins, p).toContain(p);
  }
  expect(grade.plugins).not.toContain("@jupyterlite/application-extension:service-worker-manager");
  expect(notebooks.plugins).toContain("@jupyterlite/application-extension:service-worker-manager");
  // the notebook page starts ~190 plugins; the grader's, a few dozen, none of a notebook's UI
  expect(notebooks.plugins.length).toBeGreaterThan(150);
  expect(grade.plugins.length).toBeLessThan(notebooks.plugins.length / 2);
  expect(grade.plugins.filter((p) => /notebook-extension|codemirror|completer|jupyterlab-manager|anywidget/.test(p))).toEqual([]);
});
