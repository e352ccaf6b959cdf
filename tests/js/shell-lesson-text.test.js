// The lesson page's reading copy (site/src/shell/lesson-text.js) and its loading line
// (site/src/shell/lesson-loading.js): the pure parts, on the lessons' own markdown.
import { readFileSync, readdirSync, existsSync } from "node:fs";
import { join } from "node:path";
import { describe, expect, test } from "vitest";
import { inlineSpans, lessonTextSpec, markdownBlocks, plainTex } from "../../site/src/shell/lesson-text.js";
import { loadingLine, pythonStartFiles } from "../../site/src/shell/lesson-loading.js";

const flat = (spans) => spans.map((s) => s.text ?? flat(s.spans)).join("");

describe("markdownBlocks", () => {
  test("headings, paragraphs joined, lists with continuation lines, fenced code", () => {
    const blocks = markdownBlocks("# Title $Q^*$\n\nOne line\nand the next.\n\n- first item\n  goes on\n- second\n\n```python\nx = 1\n\ny = 2\n```\n");
    expect(blocks).toEqual([
      { type: "heading", level: 1, text: "Title $Q^*$" },
      { type: "p", text: "One line and the next." },
      { type: "list", ordered: false, items: ["first item goes on", "second"] },
      { type: "code", text: "x = 1\n\ny = 2" },
    ]);
  });
  test("ordered lists, tables, quotes and rules", () => {
    const blocks = markdownBlocks("1. a\n2. b\n\n| s | v |\n|---|--:|\n| A | 0.1 |\n\n> quoted *text*\n\n---\n");
    expect(blocks[0]).toEqual({ type: "list", ordered: true, items: ["a", "b"] });
    expect(blocks[1]).toEqual({ type: "table", head: ["s", "v"], rows: [["A", "0.1"]] });
    expect(blocks[2]).toEqual({ type: "quote", blocks: [{ type: "p", text: "quoted *text*" }] });
    expect(blocks[3]).toEqual({ type: "rule" });
  });
});

describe("inlineSpans", () => {
  test("code, math, strong, emphasis and links; identifiers with underscores stay text", () => {
    const spans = inlineSpans("use `q_learning_update` on $Q(s,a)$, **one step per episode**, *sampled*; q_learning [see](lesson.html?id=x)");
    expect(spans.map((s) => s.kind)).toEqual(["text", "code", "text", "math", "text", "strong", "text", "em", "text", "link"]);
    expect(spans[1].text).toBe("q_learning_update");
    expect(spans[3].text).toBe("Q(s,a)");
    expect(flat(spans[5].spans)).toBe("one step per episode");
    expect(spans[8].text).toBe("; q_learning ");
  });
  test("HTML is never markup: tags are dropped, a javascript: link loses its href", () => {
    const spans = inlineSpans('a <img src=x onerror="alert(1)"> b [x](javascript:alert(1))');
    expect(spans.filter((s) => s.kind === "text").map((s) => s.text).join("")).toBe("a  b ");
    expect(spans.at(-1)).toMatchObject({ kind: "link", href: null });
  });
});

test("TeX is shown as readable text until the notebook typesets it", () => {
  expect(plainTex("Q^*(s,a) = \\mathbb E\\big[r + \\gamma \\max_{a'} Q^*(s',a') \\,\\big|\\, s, a\\big]"))
    .toBe("Q^*(s,a) = 𝔼[r + γ max_(a') Q^*(s',a') | s, a]");
  expect(plainTex("\\sum_{t} \\alpha_t = \\infty, Q(C,\\text{right})")).toBe("Σ_t α_t = ∞, Q(C,right)");
  expect(plainTex("\\unknown{x}")).toBe("\\unknownx");
});

describe("lessonTextSpec on the built lessons", () => {
  const dir = join(import.meta.dirname, "..", "..", "dist", "lite", "files", "lessons");
  const files = existsSync(dir) ? readdirSync(dir).filter((f) => f.endsWith(".ipynb")) : [];
  test.skipIf(!files.length)("every non-empty cell is in the copy, in order, with the title first", () => {
    for (const f of files) {
      const nb = JSON.parse(readFileSync(join(dir, f), "utf8"));
      const spec = lessonTextSpec(nb);
      const cells = nb.cells.filter((c) => [].concat(c.source).join("").trim());
      expect(spec.map((p) => p.kind), f).toEqual(cells.map((c) => c.cell_type));
      expect(spec[0].blocks[0].type, f).toBe("heading");
      const codeCell = cells.find((c) => c.cell_type === "code");
      if (codeCell) expect(spec.find((p) => p.kind === "code").text, f).toBe([].concat(codeCell.source).join("").trimEnd());
    }
  });
});

describe("the loading line", () => {
  const lock = { packages: {
    numpy: { file_name: "numpy-2.whl", depends: [] },
    ipython: { file_name: "ipython-8.whl", depends: ["traitlets", "Pygments"] },
    traitlets: { file_name: "traitlets-5.whl", depends: [] },
    pygments: { file_name: "pygments-2.whl", depends: [] },
    jedi: { file_name: "jedi-0.19.whl", depends: [] },
  } };
  const config = { "jupyter-config-data": { litePluginSettings: { "@jupyterlite/pyodide-kernel-extension:kernel":
    { loadPyodideOptions: { packages: ["numpy", "ipython"] } } } } };
  test("Python's start files: the runtime and the start packages' closure, nothing else", () => {
    const files = pythonStartFiles(lock, config);
    expect(files.slice(0, 4)).toEqual(["pyodide.asm.wasm", "pyodide.asm.js", "python_stdlib.zip", "pyodide-lock.json"]);
    expect(files.slice(4).sort()).toEqual(["ipython-8.whl", "numpy-2.whl", "pygments-2.whl", "traitlets-5.whl"]);
  });
  test("says how much of what is loading and how long is left", () => {
    const files = [
      { name: "pyodide.asm.wasm", size: 8e6, arrived: 2e6, done: false },
      { name: "numpy-2.whl", size: 2e6, arrived: 2e6, done: true },
      { name: "ipython-8.whl", size: 1e6, arrived: 0, done: false },
    ];
    const r = loadingLine({ files, appBytes: 1.5e6, notebookShown: false, rate: 1e6 });
    expect(r.text).toBe("Loading the notebook app (1.5 MB so far) and Python: 4.0 of 11.0 MB, about 7 s left (now: the Python runtime)");
    expect(r.fraction).toBeCloseTo(4 / 11);
    expect(loadingLine({ files, notebookShown: true, rate: 0 }).text).toBe("Notebook ready. Loading Python: 4.0 of 11.0 MB (now: the Python runtime)");
    expect(loadingLine({ files, notebookShown: true, rate: 2e4 }).text).toMatch(/, about 6 min left \(now/);
    expect(loadingLine({ files: files.map((f) => ({ ...f, done: true })), notebookShown: true, rate: 1 }).text)
      .toBe("Notebook ready. Starting Python (all 11.0 MB loaded)…");
    expect(loadingLine({ files: [], notebookShown: false, rate: 0 })).toEqual({ text: "Loading the notebook app and Python…", fraction: null });
  });
});
