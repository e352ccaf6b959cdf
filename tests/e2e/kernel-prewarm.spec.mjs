// The kernel's worker boots Pyodide while the notebook app loads (tools/kernel_prewarm.py,
// site/lite/rlf-kernel-prewarm.js): the kernel adopts that worker when its options match, and
// ends it and starts its own when they do not. Either way exactly one kernel worker runs.
import { readFileSync, rmSync } from "node:fs";
import { join } from "node:path";
import { expect, test } from "@playwright/test";
import { serve } from "../../tools/serve.mjs";
import { cellText, copyOfDist, manifest, notebookFrame, redeployFile, runNewCell, waitForKernelIdle } from "./shell-helpers.mjs";

const lesson = manifest().lessons[0];
const kernelWorkers = (page) => page.workers().filter((w) => w.url().includes("/pyodide-kernel-extension/static/"));

async function openAndRun(page, url) {
  await page.goto(url);
  await waitForKernelIdle(page);
  const index = await runNewCell(page, "import numpy as np\nprint('kernel ok', int(np.arange(5).sum()))");
  expect(await cellText(page, index)).toBe("kernel ok 10\n");
  return notebookFrame(page).evaluate(() => self.rlfPrewarm);
}

test("the kernel adopts the worker started early, and it is the only kernel worker", async ({ page, baseURL }) => {
  const state = await openAndRun(page, `${baseURL}lesson.html?id=${lesson.id}`);
  expect(state).toMatchObject({ started: true, adopted: true, reason: "" });
  // the worker started long before the kernel asked for it
  expect(state.at.worker).toBeLessThan(state.at.adopted);
  expect(kernelWorkers(page)).toHaveLength(1);
  // piplite was imported early and configured by the kernel afterwards: %pip still installs
  // from the site's own index (no PyPI: the kernel is configured without that fallback)
  const index = await runNewCell(page, "%pip install widgetsnbextension\nimport widgetsnbextension\nprint('pip ok')");
  expect(await cellText(page, index)).toContain("pip ok");
});

test("a worker booted with other options is ended and the kernel starts its own", async ({ browser }) => {
  const dir = copyOfDist();
  const rel = "lite/rlf-kernel-prewarm.js";
  const script = readFileSync(join(dir, rel), "utf8");
  const changed = script.replace("loadPyodideOptions: kernel.loadPyodideOptions || {},", 'loadPyodideOptions: { packages: ["micropip"] },');
  expect(changed).not.toBe(script);
  redeployFile(dir, rel, changed);
  const site = await serve({ root: dir, port: 0 });
  const context = await browser.newContext();
  const page = await context.newPage();
  try {
    const state = await openAndRun(page, `${site.url}lesson.html?id=${lesson.id}`);
    expect(state).toMatchObject({ started: true, adopted: false, reason: "the kernel's options differ" });
    await expect.poll(() => kernelWorkers(page).length).toBe(1);
  } finally {
    await context.close();
    site.server.close();
    rmSync(dir, { recursive: true, force: true });
  }
});

// What a lesson does not need to start is not loaded at start, and comes when used: jedi on the
// notebook's first completion (the worker loads it first), ssl when a cell imports it.
test("ssl and jedi are not loaded at start; Tab completion and `import ssl` still work", async ({ page, baseURL }) => {
  await page.goto(`${baseURL}lesson.html?id=${lesson.id}`);
  await waitForKernelIdle(page);
  let index = await runNewCell(page, "import sys\nprint(sorted(m for m in ('jedi', 'parso', 'ssl', '_ssl') if m in sys.modules))");
  expect(await cellText(page, index)).toBe("[]\n");
  const matches = await notebookFrame(page).evaluate(async () => {
    const kernel = window.jupyterapp.shell.currentWidget.sessionContext.session.kernel;
    const code = "import json\njson.dumps({}).up";
    const reply = await kernel.requestComplete({ code, cursor_pos: code.length });
    return reply.content.matches;
  });
  expect(matches).toContain("upper");
  index = await runNewCell(page, "import ssl\nprint('ssl', ssl.OPENSSL_VERSION.split()[0], 'jedi' in sys.modules)");
  expect(await cellText(page, index)).toBe("ssl OpenSSL True\n");
});
