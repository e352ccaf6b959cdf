// `npm run dev` (tools/dev.mjs + tools/dev_worker.py): a saved lesson is rebuilt into the
// overlay and the page told to reload; a bad one reports file, cell and line; dist/ is never
// written. Runs the real watcher, worker (jupytext + the assign pipeline) and server on a temp
// copy of a lesson and a small stand-in for dist/.
import { mkdirSync, mkdtempSync, readFileSync, renameSync, rmSync, writeFileSync, copyFileSync, readdirSync } from "node:fs";
import { tmpdir } from "node:os";
import { join, resolve } from "node:path";
import { afterAll, beforeAll, describe, expect, it } from "vitest";
import { classify, dev, injectClient } from "../../tools/dev.mjs";

const ROOT = resolve(import.meta.dirname, "../..");
const ID = "04c-q-learning"; // a graded lesson: the assign pipeline runs on every save

describe("classify", () => {
  it("maps a changed path to the rebuild it needs", () => {
    expect(classify("lessons/04c-q-learning.md")).toEqual({ kind: "lesson", id: "04c-q-learning", path: "lessons/04c-q-learning.md" });
    expect(classify("lessons/README.md")).toBeNull();
    expect(classify("lessons/.04c-q-learning.md.swp")).toBeNull();
    expect(classify("py/rlf/tabular/dp.py")).toEqual({ kind: "wheel" });
    expect(classify("py/rlf/__pycache__/x.cpython-312.pyc")).toBeNull();
    expect(classify("site/src/shell/style.css")).toEqual({ kind: "site" });
    expect(classify("tests/js/x.test.js")).toBeNull();
    expect(injectClient("<html><body>x</body></html>")).toBe('<html><body>x<script src="/__dev/client.js"></script></body></html>');
  });
});

describe("dev server: edit a lesson, see it rebuilt", () => {
  let tmp, handle, events;
  const received = [];
  const dist = () => join(tmp, "dist");
  const snapshotDist = () => readdirSync(dist(), { recursive: true }).sort().join("\n");
  let before;

  beforeAll(async () => {
    tmp = mkdtempSync(join(tmpdir(), "rlf-dev-"));
    mkdirSync(join(tmp, "src", "lessons"), { recursive: true });
    mkdirSync(join(tmp, "src", "py"), { recursive: true }); // watched from the start, as in the repo
    copyFileSync(join(ROOT, "lessons", `${ID}.md`), join(tmp, "src", "lessons", `${ID}.md`));
    const now = "2026-01-01T00:00:00Z";
    const dir = (name) => ({ content: null, created: now, format: null, hash: null, hash_algorithm: null, last_modified: now, mimetype: null, name, path: name, size: null, type: "directory", writable: true });
    mkdirSync(join(dist(), "lite", "api", "contents", "lessons"), { recursive: true });
    writeFileSync(join(dist(), "index.html"), "<!doctype html><html><body><h1>course</h1></body></html>");
    writeFileSync(join(dist(), "lesson.html"), "<!doctype html><html><body><h1>lesson</h1></body></html>");
    writeFileSync(join(dist(), "lessons.json"), JSON.stringify({ schema: "rlf.lessons/1", lessons: [{ id: ID, path: `lessons/${ID}.ipynb`, content_hash: "old", exercises: [] }] }));
    writeFileSync(join(dist(), "lite", "api", "contents", "all.json"), JSON.stringify({ ...dir(""), content: [dir("lessons")] }));
    writeFileSync(join(dist(), "lite", "api", "contents", "lessons", "all.json"), JSON.stringify({ ...dir("lessons"), content: [] }));
    mkdirSync(join(dist(), "lite", "static", "pyodide"), { recursive: true });
    writeFileSync(join(dist(), "lite", "static", "pyodide", "pyodide-lock.json"),
      JSON.stringify({ info: {}, packages: { rlf: { name: "rlf", file_name: "rlf-0.1.0-py3-none-any.whl", install_dir: "site", sha256: "old" } } }));
    before = snapshotDist();
    handle = await dev({ root: join(tmp, "src"), dist: dist(), overlay: join(tmp, "overlay"), port: 0, quiet: true });
    const res = await fetch(`${handle.url}__dev/events`);
    events = res.body.getReader();
    (async () => {
      const dec = new TextDecoder();
      let buf = "";
      for (;;) {
        const { value, done } = await events.read();
        if (done) return;
        buf += dec.decode(value);
        let i;
        while ((i = buf.indexOf("\n\n")) >= 0) {
          const chunk = buf.slice(0, i);
          buf = buf.slice(i + 2);
          if (chunk.startsWith("data: ")) received.push({ at: Date.now(), ...JSON.parse(chunk.slice(6)) });
        }
      }
    })().catch(() => {});
  }, 60_000);

  afterAll(async () => {
    await events?.cancel().catch(() => {});
    await handle?.close();
    rmSync(tmp, { recursive: true, force: true });
  });

  const waitFor = async (pred, ms = 20_000) => {
    const t0 = Date.now();
    for (;;) {
      const m = received.find(pred);
      if (m) return m;
      if (Date.now() - t0 > ms) throw new Error(`no such event in ${ms} ms; got ${JSON.stringify(received)}`);
      await new Promise((r) => setTimeout(r, 25));
    }
  };
  const src = () => join(tmp, "src", "lessons", `${ID}.md`);

  it("serves pages with the reload client and no service worker", async () => {
    expect(await (await fetch(`${handle.url}lesson.html?id=${ID}`)).text()).toContain('<script src="/__dev/client.js"></script>');
    expect((await fetch(`${handle.url}sw.js`)).status).toBe(404);
    expect(await (await fetch(`${handle.url}__dev/client.js`)).text()).toContain("EventSource");
    const cmp = await (await fetch(`${handle.url}__dev/compare.html?id=${ID}`)).text();
    expect(cmp).toContain(`src="/lesson.html?id=${ID}"`);
    expect(cmp).toContain(`path=instructor/${ID}.ipynb`);
    await waitFor((m) => m.type === "hello");
  });

  it("a saved lesson is rebuilt (student and instructor builds) and its page told to reload, within 3 s", async () => {
    const marker = `Dev-loop marker ${Date.now()}`;
    const t0 = Date.now();
    writeFileSync(src(), readFileSync(src(), "utf8").replace("# 19.3", `${marker}\n\n# 19.3`));
    const ev = await waitFor((m) => m.type === "reload" && m.id === ID && m.at >= t0);
    const seconds = (ev.at - t0) / 1000;
    console.log(`[dev test] lesson ready ${seconds.toFixed(2)} s after the save`);
    expect(seconds).toBeLessThanOrEqual(3);
    const student = await (await fetch(`${handle.url}lite/files/lessons/${ID}.ipynb`)).json();
    const instructor = await (await fetch(`${handle.url}lite/files/instructor/${ID}.ipynb`)).json();
    const text = (nb) => nb.cells.map((c) => [].concat(c.source).join("")).join("\n");
    expect(text(student)).toContain(marker);
    expect(text(instructor)).toContain(marker);
    expect(text(instructor)).toContain("# BEGIN SOLUTION"); // the instructor build keeps solutions
    expect(text(student)).not.toContain("# BEGIN SOLUTION"); // the student build does not
    const listing = await (await fetch(`${handle.url}lite/api/contents/instructor/all.json`)).json();
    expect(listing.content.map((c) => c.path)).toEqual([`instructor/${ID}.ipynb`]);
    const manifest = await (await fetch(`${handle.url}lessons.json`)).json();
    expect(manifest.lessons[0].content_hash).toBe(student.metadata.rlf.content_hash);
    expect(manifest.lessons[0].content_hash).not.toBe("old");
    expect(snapshotDist()).toBe(before); // dist/ untouched: the overlay holds the rebuild
  }, 30_000);

  it("a new lesson file is built and listed (front page, JupyterLite contents)", async () => {
    const t0 = Date.now();
    writeFileSync(join(tmp, "src", "lessons", "16-dev-new.md"),
      "---\nkernelspec: {name: python, display_name: Python (Pyodide), language: python}\nrlf:\n  title: A new lesson\n  section: \"16\"\n---\n\n# A new lesson\n\n```{code-cell} ipython3\nx = 1\n```\n");
    await waitFor((m) => m.type === "reload" && m.id === "16-dev-new" && m.at >= t0);
    const manifest = await (await fetch(`${handle.url}lessons.json`)).json();
    expect(manifest.lessons.map((l) => l.id)).toEqual([ID, "16-dev-new"]);
    const listing = await (await fetch(`${handle.url}lite/api/contents/lessons/all.json`)).json();
    expect(listing.content.map((c) => c.path)).toContain("lessons/16-dev-new.ipynb");
    const nb = await (await fetch(`${handle.url}lite/files/lessons/16-dev-new.ipynb`)).json();
    expect(nb.cells.map((c) => c.cell_type)).toEqual(["markdown", "code"]);
  }, 30_000);

  it("a py/ change rebuilds the rlf wheel, its lock sha256 follows, every page reloads", async () => {
    const t0 = Date.now();
    writeFileSync(join(tmp, "src", "py", "touched.py"), "x = 1\n");
    await waitFor((m) => m.type === "reload" && m.scope === "all" && m.at >= t0, 60_000);
    const lock = await (await fetch(`${handle.url}lite/static/pyodide/pyodide-lock.json`)).json();
    const wheel = Buffer.from(await (await fetch(`${handle.url}lite/static/pyodide/rlf-0.1.0-py3-none-any.whl`)).arrayBuffer());
    const { createHash } = await import("node:crypto");
    expect(lock.packages.rlf.sha256).toBe(createHash("sha256").update(wheel).digest("hex"));
    expect(wheel.subarray(0, 2).toString()).toBe("PK");
    expect(snapshotDist()).toBe(before);
  }, 90_000);

  it("bad metadata: an error with file, cell and line, in the events (the page) and no reload", async () => {
    const good = readFileSync(src(), "utf8");
    const broken = good.replace("grade_id: s43-setup", "grade_id: BAD ID s43-setup");
    expect(broken).not.toBe(good);
    const t0 = Date.now();
    writeFileSync(src(), broken);
    const err = await waitFor((m) => m.type === "error" && m.at >= t0);
    expect(err.file).toMatch(new RegExp(`lessons/${ID}\\.md$`));
    expect(err.error).toMatch(/grad|metadata/i);
    expect(err.cell).toBeGreaterThan(0);
    // the line is that cell's first line in the source, and the bad grade id is in that cell
    const lines = broken.split("\n");
    expect(lines[err.line - 1]).toMatch(/^```\{code-cell\}/);
    const cellText = lines.slice(err.line - 1, err.line + 12).join("\n");
    expect(cellText).toContain("BAD ID");
    await new Promise((r) => setTimeout(r, 300));
    const t1 = Date.now();
    expect(received.some((m) => m.type === "reload" && m.at >= t0 && m.at < t1)).toBe(false); // nothing published
    // fixed again: the error goes, the page reloads
    writeFileSync(src(), good);
    await waitFor((m) => m.type === "fixed" && m.at >= t1);
    await waitFor((m) => m.type === "reload" && m.at >= t1);
  }, 30_000);

  // sed -i and most editors save by writing a temporary file and renaming it over the lesson: after
  // one such save Node's recursive fs.watch never reported the lesson again (tools/watch.mjs)
  it("rename-style saves are noticed, every time", async () => {
    for (const n of [1, 2, 3]) {
      const marker = `Rename save ${n} ${Date.now()}`;
      const t0 = Date.now();
      const tmpFile = join(tmp, "src", "lessons", `sed${n}XXXX`);
      writeFileSync(tmpFile, readFileSync(src(), "utf8").replace(/^Rename save .*\n\n/m, "").replace("# 19.3", `${marker}\n\n# 19.3`));
      renameSync(tmpFile, src());
      await waitFor((m) => m.type === "reload" && m.id === ID && m.at >= t0);
      const student = await (await fetch(`${handle.url}lite/files/lessons/${ID}.ipynb`)).json();
      expect(student.cells.map((c) => [].concat(c.source).join("")).join("\n")).toContain(marker);
    }
  }, 60_000);

  // the dev loop runs the build's own lesson checks: a reference solution that no longer earns full
  // marks against its key is refused with the build's file:line, and nothing is published
  it("a reference solution that disagrees with its key is refused, as npm run build refuses it", async () => {
    const good = readFileSync(src(), "utf8");
    const broken = good.replace("ans_b1 = 0.0 + 0.1 * (0.0 + 0.9 * 0.1 - 0.0)", "ans_b1 = 0.5");
    expect(broken).not.toBe(good);
    const t0 = Date.now();
    writeFileSync(src(), broken);
    const err = await waitFor((m) => m.type === "error" && m.at >= t0);
    expect(err.error).toMatch(/reference solution does not earn full marks/);
    expect(err.error).toContain("s43-b1");
    expect(err.cell).toBeGreaterThan(0);
    const lines = broken.split("\n");
    const next = lines.findIndex((l, k) => k >= err.line && l.startsWith("```{code-cell}"));
    expect(lines.slice(err.line - 1, next).join("\n")).toContain("ans_b1 = 0.5"); // in the cell it names
    const t1 = Date.now();
    expect(received.some((m) => m.type === "reload" && m.at >= t0 && m.at < t1)).toBe(false);
    writeFileSync(src(), good);
    await waitFor((m) => m.type === "fixed" && m.at >= t1);
  }, 30_000);
});
