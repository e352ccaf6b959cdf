// The lesson runner must be able to fail: a raising cell is reported with its lesson, cell index
// and traceback, later cells do not run; an endless loop is reported as a timeout.
import { join } from "node:path";
import { expect, test } from "@playwright/test";
import { readNotebook, runNotebook } from "../../tools/run-lessons.mjs";

const FIXTURES = join(import.meta.dirname, "..", "fixtures", "lessons");
const source = (cell) => [].concat(cell.source).join("");

test("a raising cell is reported as a failure with cell index and traceback", async ({ browser, baseURL }) => {
  const notebook = readNotebook(join(FIXTURES, "99-raises.md"));
  const raising = notebook.cells.findIndex((c) => source(c).includes("raise ValueError"));
  const r = await runNotebook(browser, baseURL, { name: "99-raises", notebook });
  expect(r.ok).toBe(false);
  expect(r.error.cell).toBe(raising);
  expect(r.error.ename).toBe("ValueError");
  expect(r.error.evalue).toBe("deliberate failure, total=6.0");
  expect(r.error.traceback).toContain("ValueError");
  expect(r.cells.map((c) => c.index)).not.toContain(raising + 1);
  expect(r.cells[0].text).toContain("first cell ran 2");
});

test("an endless loop is reported as a cell timeout", async ({ browser, baseURL }) => {
  const notebook = readNotebook(join(FIXTURES, "99-endless.md"));
  const r = await runNotebook(browser, baseURL, { name: "99-endless", notebook }, { cellTimeoutMs: 5_000 });
  expect(r.ok).toBe(false);
  expect(r.timedOut).toBe(true);
  expect(r.error.ename).toBe("CellTimeout");
  expect(r.error.cell).toBe(notebook.cells.findIndex((c) => source(c).includes("while True")));
});

test("the network guard records and blocks a request to an outside host", async ({ browser, baseURL }) => {
  const notebook = {
    nbformat: 4, nbformat_minor: 5, metadata: { kernelspec: { name: "python", display_name: "Python (Pyodide)" } },
    cells: [{ cell_type: "code", metadata: {}, outputs: [], execution_count: null,
      source: "import js\ntry:\n    await js.fetch('https://cdn.jsdelivr.net/pyodide/v0.27.7/full/pyodide.js')\nexcept Exception as e:\n    print('blocked', type(e).__name__)" }],
  };
  const r = await runNotebook(browser, baseURL, { name: "fetches-outside", notebook });
  expect(r.externalRequests).toEqual(["https://cdn.jsdelivr.net/pyodide/v0.27.7/full/pyodide.js"]);
  expect(r.ok).toBe(false);
});
