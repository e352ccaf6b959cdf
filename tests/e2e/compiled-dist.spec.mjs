// The byte-compiled distribution (tools/compile_pyc.py) still works in the browser: the stdlib
// and the wheels import, library tracebacks name the file and line as Pyodide has it, and the
// course's packages (numpy, gymnasium, matplotlib, rlf) run.
import { join } from "node:path";
import { expect, test } from "@playwright/test";
import { readNotebook, runNotebook } from "../../tools/run-lessons.mjs";

const FIXTURES = join(import.meta.dirname, "..", "fixtures", "lessons");

test("compiled stdlib and wheels import, and their tracebacks name files and lines", async ({ browser, baseURL }) => {
  const notebook = readNotebook(join(FIXTURES, "98-compiled.md"));
  const r = await runNotebook(browser, baseURL, { name: "98-compiled", notebook });
  expect(r.error ? `${r.error.ename}: ${r.error.evalue}`.slice(0, 2000) : null).toBe(null);
  expect(r.ok).toBe(true);
  const text = r.cells.map((c) => c.text).join("\n");
  expect(text).toContain('File "/lib/python312.zip/json/decoder.py", line');
  expect(text).toContain('File "/lib/python3.12/site-packages/numpy/_core/function_base.py", line');
  expect(text).toContain("(0, {'prob': 1})");
  expect(text).toMatch(/\/lib\/python3\.12\/site-packages\/rlf\/__init__\.pyc?\n/);
  expect(text).toContain("jedi completes: ['upper']");
  expect(text).toContain("at start, prompt_toolkit imported: False");
  expect(text).toContain("font cache rebuilt: False 39");
});
