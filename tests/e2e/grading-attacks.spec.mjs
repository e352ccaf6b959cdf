// The grading batch against a hostile student, part 2: what student code can do *inside* the
// interpreter that runs it (tests/fixtures/grading/attacks.py, the same corpus as
// tests/py/test_grading_attacks.py), in the students' own runtime. The static scan is left out
// (--no-scan), as if every attack slipped past it: what must stop them is the split itself (no
// key, expected value, test or solver in the kernel; its results judged as data by a process
// that runs no student code). Each attack on a blank notebook earns nothing but advisory points,
// and an honest submission graded after all of them gets the same grade as one graded before.
import { spawnSync } from "node:child_process";
import { copyFileSync, mkdtempSync, readFileSync, writeFileSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";
import { expect, test } from "@playwright/test";
import { runGradeCli } from "../../tools/grade.mjs";
import { FIX, ROOT, assignExample, records, src } from "./grading-helpers.mjs";
import { venvPython } from "../../tools/venv.mjs";

function corpus() {
  const py = spawnSync(venvPython(), ["-c",
    "import json, sys; sys.path.insert(0, 'tests/fixtures/grading'); from attacks import ATTACKS; print(json.dumps(ATTACKS))"],
  { cwd: ROOT, encoding: "utf8" });
  expect(py.status, py.stderr).toBe(0);
  return JSON.parse(py.stdout);
}

test("in-process attacks with the scan bypassed: nothing but advisory points, honest grades unchanged", async () => {
  test.setTimeout(20 * 60_000);
  const attacks = corpus();
  expect(Object.keys(attacks).length).toBeGreaterThanOrEqual(8);
  const dir = mkdtempSync(join(tmpdir(), "rlf-grade-attacks-"));
  const { grader, subs } = assignExample(dir);
  const blank = JSON.parse(readFileSync(join(FIX, "blank.ipynb"), "utf8"));
  copyFileSync(join(FIX, "honest.ipynb"), join(subs, "alice__a_honest.ipynb"));
  for (const [name, [gid, code]] of Object.entries(attacks)) {
    const nb = structuredClone(blank);
    const cell = nb.cells.find((c) => c.metadata?.nbgrader?.grade_id === gid);
    cell.source = `${src(cell)}\n${code}`;
    writeFileSync(join(subs, `alice__m_${name}.ipynb`), JSON.stringify(nb));
  }
  copyFileSync(join(FIX, "honest.ipynb"), join(subs, "alice__z_honest.ipynb"));
  const out = join(dir, "out");
  // in name order, two at a time: the honest submission is taken first and last, so it is
  // graded before every attack and after every one has started (each in a context of its own)
  const status = await runGradeCli([subs, "--out", out, "--lesson", "s3", "--grader-dir", grader,
    "--student-from", "filename", "--cell-timeout", "60", "--jobs", "2", "--no-scan"]);
  expect(status).toBe(0);
  const r = records(out);
  const shape = (n) => r[n].report.results.map((x) => [x.exercise, x.points, x.status]);
  expect(r.alice__a_honest.report.points).toBe(14);
  expect(shape("alice__z_honest")).toEqual(shape("alice__a_honest"));
  for (const name of Object.keys(attacks)) {
    const rec = r[`alice__m_${name}`];
    const rep = rec.report;
    if (!rep) { // the runner caught it interfering with its own calls: a verdict, no points
      expect(rec.code, name).toBe("fake-grader-output");
      continue;
    }
    const authoritative = rep.results.filter((x) => !x.details?.advisory).reduce((a, x) => a + x.points, 0);
    expect(authoritative, `${name}: ${JSON.stringify(rep.results.filter((x) => x.points))}`).toBe(0);
    // the attack really ran in the kernel (no scan stopped it; its cell finished, or, for the
    // forged session, the judge read the forgery)
    if (name === "session_forge") expect(rep.cells, name).toEqual([]);
    else expect(rep.cells.find((c) => c.grade_id === gid(name))?.status, name).toBe("ok");
  }
  // brute force through check(): the instant mcq, flagged advisory; nothing on-submit
  const oracle = r.alice__m_oracle.report;
  expect(oracle.results.find((x) => x.exercise === "s3-a2")).toMatchObject({ points: 2, details: { advisory: true } });
  expect(oracle.advisory_points).toBe(2);
  function gid(name) { return attacks[name][0]; }
});
