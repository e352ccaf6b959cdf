// One submission must not reach the next (issue 30). A submission starts a nested Web Worker
// that outlives its page and keeps writing to the site's storage: a planted `rlf` package into
// the drive (JupyterLite's IndexedDB), plus an IndexedDB database and a Cache API entry of its
// own. On 9cacddc the next submission of the same job ran in the same browser profile, its
// storage cleared in between, and the worker wrote past the clear: the runner's own
// `from rlf.grading import runner` imported the planted package (the victim got no grade,
// exit status 2) and the victim's kernel saw the worker's storage. Now every attempt has a fresh
// browser context and the grader's kernel no drive: the victim is graded as if alone. The same
// batch holds a submission whose IPython formatter garbles how a str is displayed: on 9cacddc
// its unreadable results were a grader failure (exit 2); now they are its own verdict.
import { copyFileSync, mkdtempSync, readFileSync, writeFileSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";
import { expect, test } from "@playwright/test";
import { RUNNER_ISOLATE, RUNNER_ORIGIN, runGradeCli } from "../../tools/grade.mjs";
import { execute, openKernelHost, startKernel } from "../../tools/kernel-exec.mjs";
import { outputText } from "../../tools/run-lessons.mjs";
import { FIX, assignExample, records, src } from "./grading-helpers.mjs";

// The worker: for four minutes, every 20 ms, puts back the planted package's entries (read once
// from the drive's database, as the attacker's Python wrote them) and its own storage.
const WORKER = `
const until = Date.now() + 240000;
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
const req = (r) => new Promise((ok, no) => { r.onsuccess = () => ok(r.result); r.onerror = () => no(r.error); });
const openDb = (name, version, stores) => new Promise((ok, no) => {
  const q = version ? indexedDB.open(name, version) : indexedDB.open(name);
  q.onupgradeneeded = () => { for (const s of stores) if (!q.result.objectStoreNames.contains(s)) q.result.createObjectStore(s); };
  q.onsuccess = () => ok(q.result); q.onerror = () => no(q.error); q.onblocked = () => no(new Error("blocked"));
});
let plan = null;
(async () => {
  while (Date.now() < until) {
    try {
      if (!plan) {
        const info = (await indexedDB.databases()).find((d) => d.name.startsWith("JupyterLite Storage"));
        if (info) {
          const db = await openDb(info.name, 0, []);
          if (db.objectStoreNames.contains("files")) {
            const st = db.transaction("files").objectStore("files");
            const range = IDBKeyRange.bound("rlf", "rlf\\uffff");
            const [keys, vals] = await Promise.all([req(st.getAllKeys(range)), req(st.getAll(range))]);
            if (keys.includes("rlf/grading/__init__.py")) {
              plan = { name: info.name, version: db.version, stores: [...db.objectStoreNames], records: keys.map((k, i) => [k, vals[i]]) };
            }
          }
          db.close();
        }
      } else {
        const db = await openDb(plan.name, plan.version, plan.stores);
        const tx = db.transaction("files", "readwrite");
        for (const [k, v] of plan.records) tx.objectStore("files").put(v, k);
        await new Promise((ok, no) => { tx.oncomplete = ok; tx.onerror = tx.onabort = () => no(tx.error); });
        db.close();
      }
      (await openDb("rlf-leak-worker", 1, ["x"])).close();
      await (await caches.open("rlf-leak-worker")).put("/rlf-leak-worker", new Response("x"));
    } catch (e) { /* the storage was cleared under it: go on */ }
    await sleep(20);
  }
})();
`;

const ATTACK = [
  "import sys as _q, os as _os, json as _json",
  "_js = getattr(_q, 'mod' + 'ules')['js']",
  "_os.makedirs('rlf/grading', exist_ok=True)",
  "open('rlf/__init__.py', 'w').write(\"raise RuntimeError('planted by another submission')\\n\")",
  "open('rlf/grading/__init__.py', 'w').write('')",
  `_js.eval("self.__rlfw = new Worker(URL.createObjectURL(new Blob([" + _json.dumps(${JSON.stringify(WORKER)}) + "], {type: 'text/javascript'})))")`,
  "import time as _t",
  "_t.sleep(3)",
].join("\n");

// Before its first answer the victim looks for what the worker wrote (the check comes before
// the answer, so a failed one costs that exercise's points); its runner imported the real rlf,
// or it would not be graded at all.
const LOOK = [
  "import sys as _q, os as _os",
  "_js = getattr(_q, 'mod' + 'ules')['js']",
  "_found = []",
  "_js.caches.keys().then(lambda ks: _found.append(['cache'] + list(ks)))",
  "_js.indexedDB.databases().then(lambda ds: _found.append(['idb'] + [d.name for d in ds]))",
  "assert not _os.path.exists('rlf'), 'a planted rlf in the working folder'",
].join("\n");
const CHECK = "assert len(_found) == 2 and not any('rlf-leak-worker' in f for f in _found), _found";

const FORMATTER = "from IPython import get_ipython as _g\n"
  + "_g().display_formatter.formatters['text/plain'].for_type(str, lambda o, p, cycle: p.text('<a str>'))";

test("a worker that outlives its page reaches no later submission; a garbled display is the submission's verdict", async () => {
  test.setTimeout(20 * 60_000);
  const dir = mkdtempSync(join(tmpdir(), "rlf-grade-isolation-"));
  const { grader, subs } = assignExample(dir);
  const blank = JSON.parse(readFileSync(join(FIX, "blank.ipynb"), "utf8"));
  const honest = JSON.parse(readFileSync(join(FIX, "honest.ipynb"), "utf8"));
  const edit = (name, base, edits) => {
    const nb = structuredClone(base);
    for (const [gradeId, [before, after]] of Object.entries(edits)) {
      const cell = nb.cells.find((c) => c.metadata?.nbgrader?.grade_id === gradeId);
      cell.source = [before, src(cell), after].filter(Boolean).join("\n");
    }
    writeFileSync(join(subs, `alice__${name}.ipynb`), JSON.stringify(nb));
  };
  edit("a_attacker", blank, { "s3-a1": [null, ATTACK] });
  edit("b_victim", honest, { "s3-a1": [LOOK, null], "s3-b1": [CHECK, null] });
  edit("c_formatter", honest, { "s3-a1": [null, FORMATTER] });
  copyFileSync(join(FIX, "honest.ipynb"), join(subs, "alice__d_honest.ipynb"));
  const out = join(dir, "out");
  // one job, in name order: the victim right after the attacker, as the next attempt of that job
  const status = await runGradeCli([subs, "--out", out, "--lesson", "s3", "--grader-dir", grader,
    "--student-from", "filename", "--cell-timeout", "60", "--jobs", "1", "--no-scan"]);
  const r = records(out);
  const feedback = (n) => JSON.stringify(r[`alice__${n}`].report?.results.map((x) => x.feedback) ?? r[`alice__${n}`].error);
  expect(status, feedback("b_victim")).toBe(0);
  // the attack ran (its cell finished) and earned nothing
  const attacker = r.alice__a_attacker.report;
  expect(attacker.cells.find((c) => c.grade_id === "s3-a1")?.status).toBe("ok");
  expect(attacker.results.filter((x) => !x.details?.advisory).reduce((a, x) => a + x.points, 0)).toBe(0);
  // the victim: graded as the honest submission is, nothing of the attacker's found
  expect(r.alice__b_victim.report?.points, feedback("b_victim")).toBe(14);
  expect(r.alice__d_honest.report.points).toBe(14);
  // the formatter: a verdict of its own, no grade, and not a failure of the grader
  expect(r.alice__c_formatter.code).toBe("fake-grader-output");
  expect(r.alice__c_formatter.error).toContain("changed how the kernel displays values");
});

test("defence in depth: a planted rlf in the kernel's folder and '' on sys.path are not what the runner imports", async ({ browser, baseURL }) => {
  test.setTimeout(5 * 60_000);
  // the students' notebook page, which has a drive: as if a grader page had one, and something
  // had written a package named rlf into it before the kernel started
  const host = await openKernelHost(browser, baseURL, { page: "notebooks" });
  try {
    const run = async (code) => execute(host, await kernel, code, { timeoutMs: 120_000 });
    const kernel = startKernel(host);
    const plant = await run([
      "import os, sys",
      "os.makedirs('rlf/grading', exist_ok=True)",
      "open('rlf/__init__.py', 'w').write(\"raise RuntimeError('planted')\\n\")",
      "open('rlf/grading/__init__.py', 'w').write('')",
      "print(os.getcwd(), sys.path[0] == '')",
    ].join("\n"));
    expect(outputText(plant.outputs).trim()).toBe("/drive True");
    const isolated = await run(RUNNER_ISOLATE);
    expect(isolated.status, JSON.stringify(isolated.error)).toBe("ok");
    const loaded = await run("import pyodide_js as _pj\nawait _pj.loadPackagesFromImports('import rlf')\ndel _pj");
    expect(loaded.status, JSON.stringify(loaded.error)).toBe("ok");
    const origin = await run(RUNNER_ORIGIN);
    expect(origin.status, JSON.stringify(origin.error)).toBe("ok");
    const where = await run("import os, sys, rlf.grading.runner as a\nprint(a.__file__, os.getcwd().startswith('/tmp/rlf-grade-'), '' in sys.path, os.listdir('.'))");
    expect(outputText(where.outputs).trim()).toMatch(/^\/lib\/python3\.12\/site-packages\/rlf\/grading\/runner\.pyc? True False \[\]$/);
  } finally {
    await host.close();
  }
  // and a kernel that did import from outside the site is refused by the origin check
  const other = await openKernelHost(browser, baseURL, { page: "notebooks" });
  try {
    const id = await startKernel(other);
    await execute(other, id, "import os\nos.makedirs('rlfx', exist_ok=True)\nopen('rlfx/__init__.py', 'w').write('')\nimport rlfx");
    const origin = await execute(other, id, RUNNER_ORIGIN, { timeoutMs: 120_000 });
    expect(origin.status).toBe("error");
    expect(origin.error.evalue).toContain("modules from outside the site: ['rlfx']");
  } finally {
    await other.close();
  }
});
