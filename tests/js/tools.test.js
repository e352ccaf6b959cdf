// The command-line tools' contracts: clear failures for a missing browser and a busy port,
// argument checking and sharding for the grader, and reading Python values back.
import { spawnSync } from "node:child_process";
import { createServer } from "node:net";
import { join } from "node:path";
import { describe, expect, test } from "vitest";
import { cellError, collectSubmissions, identify, parseArgs, parsePyStr, shardOf } from "../../tools/grade.mjs";
import { serve } from "../../tools/serve.mjs";

const ROOT = join(import.meta.dirname, "..", "..");

describe("browser discovery", () => {
  test("no Chromium: a message naming how to install one, and exit status 1", () => {
    const r = spawnSync(process.execPath, ["-e", "import('./tools/browser.mjs').then((m) => m.findBrowser({ required: true }))"], {
      cwd: ROOT, encoding: "utf8", env: { ...process.env, RLF_CHROMIUM: "/nonexistent/chrome" },
    });
    expect(r.status).toBe(1);
    expect(r.stderr).toContain("RLF_CHROMIUM=/nonexistent/chrome does not exist");
    expect(r.stderr).toContain("apt-get install -y chromium");
    expect(r.stderr).toContain("npx playwright install chromium");
  });
});

describe("static server", () => {
  test("a port in use is reported with the PORT variable to change it", async () => {
    const blocker = createServer();
    await new Promise((r) => blocker.listen(0, "127.0.0.1", r));
    const { port } = blocker.address();
    await expect(serve({ root: join(ROOT, "tests", "fixtures", "site"), port })).rejects.toThrow(
      new RegExp(`port ${port} on 127.0.0.1 is already in use.*PORT=8001 npm start`),
    );
    blocker.close();
  });

  test("paths cannot escape the site root", async () => {
    const { resolvePath } = await import("../../tools/serve.mjs");
    const root = join(ROOT, "tests", "fixtures", "site");
    expect(resolvePath(root, "/../../package.json")).toBe(null);
    expect(resolvePath(root, "/index.html?x=1")).toBe(join(root, "index.html"));
  });
});

describe("grader arguments", () => {
  test("bad options fail with a clear message", () => {
    expect(() => parseArgs([])).toThrow("give the submissions to grade");
    expect(() => parseArgs(["x", "--shard", "0/4"])).toThrow("--shard takes i/n with 1 <= i <= n");
    expect(() => parseArgs(["x", "--shard", "5/4"])).toThrow("--shard takes i/n");
    expect(() => parseArgs(["x", "--frobnicate"])).toThrow("unknown option --frobnicate");
    expect(() => parseArgs(["x", "--student-from", "email"])).toThrow("--student-from is metadata or filename");
    expect(parseArgs(["--", "x", "--shard", "2/3", "--jobs", "4"]).shard).toEqual([2, 3]);
  });

  test("shards partition the batch: every file in exactly one shard", () => {
    const files = Array.from({ length: 23 }, (_, i) => `f${i}.ipynb`);
    const parts = [1, 2, 3, 4, 5].map((i) => shardOf(files, [i, 5]));
    expect(parts.flat().sort()).toEqual([...files].sort());
    expect(Math.max(...parts.map((p) => p.length)) - Math.min(...parts.map((p) => p.length))).toBeLessThanOrEqual(1);
  });

  test("submissions are found recursively, sorted, .ipynb only", () => {
    const found = collectSubmissions([join(ROOT, "tests", "fixtures", "grading")]);
    expect(found.length).toBeGreaterThan(10);
    expect(found.every((f) => f.endsWith(".ipynb"))).toBe(true);
    expect([...found].sort()).toEqual(found);
    expect(() => collectSubmissions(["/nonexistent/folder"])).toThrow("does not exist");
  });

  test("lesson and student come from metadata, else from the file name", () => {
    const masters = new Map([["04c-q-learning", { lesson: "s43" }], ["09-gate-corner", { lesson: "s9" }]]);
    const nb = JSON.stringify({ metadata: { rlf: { id: "09-gate-corner", student_id: "bob" } } });
    expect(identify("x/whatever.ipynb", nb, masters, "metadata")).toEqual({ lesson: "09-gate-corner", student: "bob" });
    expect(identify("x/alice__04c-q-learning.ipynb", "{not json", masters, "metadata")).toEqual({ lesson: "04c-q-learning", student: "alice" });
    expect(identify("x/carol__hw.ipynb", JSON.stringify({ metadata: { rlf: { lesson: "s43" } } }), masters, "filename"))
      .toEqual({ lesson: "04c-q-learning", student: "carol" });
    expect(identify("x/dave.ipynb", "{}", masters, "metadata").lesson).toBe(null);
  });

  test("Python string reprs read back exactly", () => {
    expect(parsePyStr(`'{"a": "b\\\\n", "c": 1}'`)).toBe('{"a": "b\\n", "c": 1}');
    expect(parsePyStr(`"it's"`)).toBe("it's");
    expect(parsePyStr(`'caf\\xe9 \\u2192 \\U0001f600'`)).toBe("café → 😀");
    expect(() => parsePyStr("42")).toThrow("not a Python string literal");
  });
});

describe("grader: what a session cell reports", () => {
  const result = (rec) => ({ outputs: [{ output_type: "execute_result", data: { "text/plain": `'${JSON.stringify(rec)}'` } }] });
  test("a cell that ran out of memory is told apart (the runner replays without it)", () => {
    expect(cellError(result({ k: 3, status: "error", error: "MemoryError", duration: 1.2 }))).toBe("MemoryError");
    expect(cellError(result({ k: 3, status: "error", error: "ValueError" }))).toBe("ValueError");
    expect(cellError(result({ k: 3, status: "ok" }))).toBe(null);
    expect(cellError({ outputs: [] })).toBe(null); // no value: not an error the session recorded
    // the student's code emitted a result of its own: none is believed
    const forged = result({ k: 3, status: "error", error: "MemoryError" });
    forged.outputs.push(...result({ k: 3, status: "ok" }).outputs);
    expect(cellError(forged)).toBe(null);
  });
});
