// SIGTERM (a CI runner cancelling, `kill`, a container stopping) stops the grader as Ctrl+C does
// (issue 32): it exits soon, keeps every record written so far, and the same command resumes from
// them. Before, Playwright's own SIGTERM handler closed the browser and the grader went on grading
// to the end of the batch.
import { spawn } from "node:child_process";
import { copyFileSync, existsSync, mkdtempSync, readdirSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";
import { expect, test } from "@playwright/test";
import { FIX, ROOT, assignExample } from "./grading-helpers.mjs";

const grade = (args) => {
  const child = spawn(process.execPath, [join(ROOT, "tools", "grade-main.mjs"), ...args], { cwd: ROOT, stdio: ["ignore", "pipe", "pipe"] });
  let out = "";
  child.stdout.on("data", (d) => (out += d));
  child.stderr.on("data", (d) => (out += d));
  const done = new Promise((res) => child.on("exit", (code, signal) => res({ code, signal })));
  return { child, done, out: () => out };
};

test("SIGTERM stops a batch, keeps its records, and the same command resumes", async () => {
  const dir = mkdtempSync(join(tmpdir(), "rlf-sigterm-"));
  const { grader, subs } = assignExample(dir);
  for (let i = 0; i < 6; i++) copyFileSync(join(FIX, "honest.ipynb"), join(subs, `s${100 + i}__sub.ipynb`));
  const out = join(dir, "out");
  const args = [subs, "--out", out, "--grader-dir", grader, "--jobs", "1", "--student-from", "filename"];
  const first = grade(args);
  const recs = () => (existsSync(join(out, "records")) ? readdirSync(join(out, "records")).filter((f) => f.endsWith(".json")) : []);
  await expect.poll(recs, { timeout: 300_000, intervals: [250] }).not.toHaveLength(0);
  const t = Date.now();
  first.child.kill("SIGTERM");
  const end = await first.done;
  expect(end.code, first.out()).toBe(143);
  expect(first.out()).toContain("SIGTERM: stopping");
  expect((Date.now() - t) / 1000).toBeLessThan(60); // not the rest of the batch
  const kept = recs();
  expect(kept.length).toBeGreaterThan(0);
  expect(kept.length).toBeLessThan(6);
  const second = grade(args);
  const again = await second.done;
  expect(again.code, second.out()).toBe(0);
  expect(second.out()).toContain(`${kept.length} already graded in ${out}, kept`);
  expect(recs()).toHaveLength(6);
});
