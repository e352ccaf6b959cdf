// The lesson runner must be able to fail: a raising cell is reported with its lesson, cell index
// and traceback, later cells do not run; an endless loop is reported as a timeout.
import { join } from "node:path";
import { expect, test } from "@playwright/test";
import { createServer } from "node:net";
import { openWarmProfile, readNotebook, runNotebook } from "../../tools/run-lessons.mjs";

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

// The warm profile's guard is a proxy that drops every connection, not request routing: the site
// still loads (the lesson runs), and a name, an IP literal and another port of this machine are
// all blocked and recorded. The same profile then runs a second notebook with nothing recorded
// and the first one's file gone from the drive.
test("the warm profile blocks and records outside hosts, IP literals and other local ports", async ({ baseURL }) => {
  const hits = [];
  const other = createServer((s) => { hits.push(Date.now()); s.destroy(); });
  await new Promise((r) => other.listen(0, "127.0.0.1", r));
  const OP = other.address().port;
  const urls = ["https://cdn.jsdelivr.net/pyodide/v0.27.7/full/pyodide.js", "http://93.184.216.34/x", `http://127.0.0.1:${OP}/`,
    `http://localhost:${OP}/`];
  const cell = (source) => ({ cell_type: "code", metadata: {}, outputs: [], execution_count: null, source });
  const nb = (cells) => ({ nbformat: 4, nbformat_minor: 5, metadata: { kernelspec: { name: "python", display_name: "Python (Pyodide)" } }, cells });
  const probe = nb([
    cell(`import js\nreached = []\nfor u in ${JSON.stringify(urls)}:\n    x = js.XMLHttpRequest.new(); x.open('GET', u, False)\n`
      + "    try:\n        x.send(); reached.append((u, x.status))\n    except Exception:\n        pass\nprint('reached', reached)"),
    cell("open('left-behind.txt', 'w').write('x')\nimport os; print('files', sorted(os.listdir('.')))"),
  ]);
  const profile = await openWarmProfile(baseURL);
  try {
    const r = await runNotebook(null, baseURL, { name: "probe", notebook: probe }, { profile });
    expect(r.cells[0].text).toContain("reached []");
    expect(r.cells[1].text).toContain("left-behind.txt");
    expect([...r.externalRequests].sort()).toEqual([...urls].sort());
    expect(r.ok).toBe(false);
    expect(hits).toEqual([]);
    const again = await runNotebook(null, baseURL, { name: "second", notebook: nb([cell("import os\nprint('files', sorted(os.listdir('.')))")]) }, { profile });
    expect(again.ok, JSON.stringify(again.error)).toBe(true);
    expect(again.externalRequests).toEqual([]);
    expect(again.cells[0].text).not.toContain("left-behind.txt");
    expect(again.cells[0].text).not.toContain("probe.ipynb");
  } finally {
    await profile.close();
    other.close();
  }
});
