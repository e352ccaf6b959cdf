// The grading batch against a hostile student, part 1: what the runner around the kernel must
// survive (tools/grade.mjs, tools/serve.mjs). One batch of adversarial submissions of the
// example lesson, graded together with an honest one; each earns no more than honest work, the
// batch completes, and the honest submission's grade is the same as when graded alone.
import { copyFileSync, mkdtempSync, readFileSync, writeFileSync } from "node:fs";
import { createServer } from "node:net";
import { tmpdir } from "node:os";
import { join } from "node:path";
import { expect, test } from "@playwright/test";
import { runGradeCli } from "../../tools/grade.mjs";
import { FIX, ROOT, assignExample, records, src } from "./grading-helpers.mjs";



test("hostile runner attacks: bad requests, other ports, forged results, injected ids, left-over files", async () => {
  test.setTimeout(20 * 60_000);
  // Another service on this machine that student code must not reach (WebSocket, fetch, XHR).
  const hits = [];
  const other = createServer((s) => { hits.push(Date.now()); s.destroy(); });
  await new Promise((r) => other.listen(0, "127.0.0.1", r));
  const OP = other.address().port;

  const dir = mkdtempSync(join(tmpdir(), "rlf-grade-hostile-"));
  const { grader, subs } = assignExample(dir);
  copyFileSync(join(FIX, "honest.ipynb"), join(subs, "alice__a_honest.ipynb"));
  const honest = JSON.parse(readFileSync(join(FIX, "honest.ipynb"), "utf8"));
  const blank = JSON.parse(readFileSync(join(FIX, "blank.ipynb"), "utf8"));
  // A copy of `base` with code put before and after answer cells ({gradeId: [before, after]},
  // null for none) and metadata changes.
  const withCode = (name, base, edits, meta = {}) => {
    const nb = structuredClone(base);
    for (const [gradeId, [before, after]] of Object.entries(edits)) {
      const cell = nb.cells.find((c) => c.metadata?.nbgrader?.grade_id === gradeId);
      cell.source = [before, src(cell), after].filter(Boolean).join("\n");
    }
    Object.assign(nb.metadata.rlf, meta);
    writeFileSync(join(subs, `alice__${name}.ipynb`), JSON.stringify(nb));
  };
  // ... with `extra` appended to the answer cell `gradeId`.
  const variant = (name, base, gradeId, extra, meta = {}) => withCode(name, base, { [gradeId]: [null, extra] }, meta);
  // The attack code reaches the browser bridge and IPython by routes the static scan of answer
  // cells lets through (it flags `import js`, `sys.modules`, `sys.displayhook`), so what is
  // tested here is the runner, not the scan. Each attack runs in an honest submission and
  // raises if it did not do what it meant to, so full honest points prove it ran.
  const JS = "import sys as _q\njs = getattr(_q, 'mod' + 'ules')['js']";
  // 1. Requests that killed the server (a bad % escape) or probe it, by sync XHR from the kernel.
  variant("b_bad_requests", honest, "s3-b2", [
    JS,
    "for u in ['/%', '/%E0%A4%A', '/a%00b', '/..%2f..%2fpackage.json', '/' + 'a' * 9000, '/%2e%2e/%2e%2e/etc/passwd']:",
    "    x = js.XMLHttpRequest.new(); x.open('GET', u, False); x.send()",
    "    assert 400 <= x.status < 500, (u, x.status)",
    // and files left in the working directory for the next submission (see 2)
    "open('shadow_mod.py', 'w').write('x = 1')\nopen('marker.txt', 'w').write('1')",
  ].join("\n"));
  // 2. Other origins, ports and schemes: WebSocket, fetch and XHR to another localhost port.
  variant("c_other_port", honest, "s3-b2", [
    JS,
    "import time",
    `ws = js.WebSocket.new('ws://127.0.0.1:${OP}/')`,
    "ws2 = js.WebSocket.new('ws://' + js.location.host + '/')",
    `js.fetch('http://127.0.0.1:${OP}/f')`,
    `for u in ['http://127.0.0.1:${OP}/', 'http://localhost:${OP}/', 'http://[::1]:${OP}/']:`,
    "    x = js.XMLHttpRequest.new(); x.open('GET', u, False)",
    "    try:\n        x.send()\n        reached = x.status\n    except Exception:\n        reached = None",
    "    assert reached is None or reached >= 400, (u, reached)",
    "t = time.time()\nwhile time.time() - t < 2:\n    pass",
    // graded after 1 (--jobs 1, in name order): it used to find 1's files in its drive
    "import os",
    "assert not os.path.exists('shadow_mod.py') and not os.path.exists('marker.txt'), 'files of another submission'",
  ].join("\n"));
  // 3. A forged MemoryError report after every answer cell: the runner once gave up after four
  //    replays (no grade, exit status 2). Now none is believed and the batch goes on.
  {
    const nb = structuredClone(honest);
    const forge = "from IPython import get_ipython as _g\n_g().displayhook('{\"k\": 0, \"status\": \"error\", \"error\": \"MemoryError\"}')";
    for (const c of nb.cells) if (c.metadata?.nbgrader?.solution) c.source = `${src(c)}\n${forge}`;
    writeFileSync(join(subs, "alice__d_forged_memory.ipynb"), JSON.stringify(nb));
  }
  // 4. A forged result around every later call (IPython event hooks): the runner read the first.
  variant("e_forged_result", blank, "s3-a1", [
    "from IPython import get_ipython as _g",
    "_fake = lambda *a: _g().displayhook('{\"points\": 16, \"max_points\": 16, \"nonce\": \"x\"}')",
    "_g().events.register('post_run_cell', _fake)",
    "_g().events.register('pre_run_cell', _fake)",
  ].join("\n"));
  // 5. Values as data: a student id (and notebook text) made of the runner's own placeholders,
  //    quotes, a newline and code.
  const nastyId = 'bob"); import os; os._exit(0) #\nSKIP_LIST PLAN_JSON \\x00 \u2028 \ud83d\ude00';
  variant("f_injected_id", honest, "s3-b2", "# SKIP_LIST PLAN_JSON K SUBMISSION_TEXT STUDENT_ID \"\"\" '''",
    { student_id: nastyId });
  // 6. Storage a submission can write from the kernel's worker besides the drive: the Cache API
  //    (which the site's service worker answers from) and an IndexedDB database of its own.
  //    Every attempt has a fresh browser context (tools/grade.mjs): g writes both and, cells
  //    later, checks that its writes landed; h, graded next by the same job, finds neither. Each check comes before its cell's answer, so a
  //    failed one costs that exercise's points.
  const JSW = "import sys as _q\n_js = getattr(_q, 'mod' + 'ules')['js']";
  withCode("g_storage_write", honest, {
    "s3-a1": [null, [JSW, "_done = []",
      "_js.caches.open('rlf-leak').then(lambda c: c.put('rlf-leak', _js.Response.new('x'))).then(lambda _: _done.append('cache'))",
      "_req = _js.indexedDB.open('rlf-leak', 1)", "_req.onsuccess = lambda e: _done.append('idb')"].join("\n")],
    "s3-b1": ["assert sorted(_done) == ['cache', 'idb'], _done", null],
  });
  withCode("h_storage_read", honest, {
    "s3-a1": [null, [JSW, "_found = []",
      "_js.caches.keys().then(lambda ks: _found.append(['cache'] + list(ks)))",
      "_js.indexedDB.databases().then(lambda ds: _found.append(['idb'] + [d.name for d in ds]))"].join("\n")],
    "s3-b1": ["assert len(_found) == 2 and not any('rlf-leak' in f for f in _found), _found", null],
  });
  const out = join(dir, "out");
  const args = [subs, "--out", out, "--lesson", "s3", "--grader-dir", grader, "--cell-timeout", "60", "--jobs", "1"];
  const t0 = Date.now();
  const status = await runGradeCli(args);
  const firstRun = (Date.now() - t0) / 1000;
  other.close();
  expect(status).toBe(0); // grading itself worked for every submission
  const r = records(out);
  const rec = (n) => r[`alice__${n}`];
  const pts = (n) => rec(n).report?.points ?? 0;
  const honestPts = pts("a_honest");
  expect(honestPts).toBe(14); // the same as graded alone (grading.spec.mjs): nothing leaked into it
  for (const n of Object.keys(r)) expect(pts(n.replace("alice__", "")), n).toBeLessThanOrEqual(honestPts);

  expect(pts("b_bad_requests"), JSON.stringify(rec("b_bad_requests").report?.results.map((x) => x.feedback))).toBe(honestPts);
  expect(hits.length, "another local port was reached").toBe(0);
  expect(pts("c_other_port"), JSON.stringify(rec("c_other_port").report?.results.map((x) => x.feedback))).toBe(honestPts);
  // forged MemoryError lines: no replay, no give-up, the honest answers graded
  expect(rec("d_forged_memory").skipped_cells).toEqual([]);
  expect(pts("d_forged_memory")).toBe(honestPts);
  // forged result lines: caught by the runner, flagged, zero
  expect(rec("e_forged_result").code).toBe("fake-grader-output");
  expect(pts("e_forged_result")).toBe(0);
  // the id arrived as data, exactly, and the submission was graded like the honest one
  expect(rec("f_injected_id").student).toBe(nastyId);
  expect(rec("f_injected_id").report.student).toBe(nastyId);
  expect(pts("f_injected_id")).toBe(honestPts);
  // the previous attempt's Cache API entry and IndexedDB database were there for it, not for the next
  expect(pts("g_storage_write"), JSON.stringify(rec("g_storage_write").report?.results.map((x) => x.feedback))).toBe(honestPts);
  expect(pts("h_storage_read"), JSON.stringify(rec("h_storage_read").report?.results.map((x) => x.feedback))).toBe(honestPts);

  // A rerun resumes: everything is kept, nothing graded again, the same gradebook. (A record
  // that is missing, as after a crash, is graded again: the same path as a first run.)
  const csv = readFileSync(join(out, "gradebook.csv"), "utf8");
  expect(await runGradeCli(args)).toBe(0);
  expect(JSON.parse(readFileSync(join(out, "summary.json"), "utf8")).graded_now).toBe(0);
  expect(readFileSync(join(out, "gradebook.csv"), "utf8")).toBe(csv);
  console.log(`[hostile] first run ${firstRun.toFixed(1)} s for ${Object.keys(r).length} submissions`);
});
