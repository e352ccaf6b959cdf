// Every command-line tool reads its arguments strictly (tools/args.mjs): an unknown option is an
// error with the tool's usage and its bad-arguments exit status, before anything is set up,
// built or launched; the options it knows still mean what they meant.
import { execFile } from "node:child_process";
import { join, resolve } from "node:path";
import { describe, expect, test } from "vitest";
import { numberOption, parseCommandLine, UsageError } from "../../tools/args.mjs";
import { benchResult, parseBenchArgs } from "../../tools/bench.mjs";
import { parseReadmeArgs } from "../../tools/bench-readme.mjs";
import { parseArgs as parseGradeArgs } from "../../tools/grade.mjs";
import { parseLessonsArgs } from "../../tools/run-lessons.mjs";
import { parseProxyArgs } from "../../tools/throttle-proxy.mjs";

const ROOT = join(import.meta.dirname, "..", "..");
// {status, stdout, stderr} of `node ARGS`; run side by side (each is a Node start-up, ~0.1 s).
const node = (...args) => new Promise((res) => {
  execFile(process.execPath, args, { cwd: ROOT, encoding: "utf8", timeout: 20_000 },
    (err, stdout, stderr) => res({ status: err ? err.code : 0, stdout, stderr }));
});

// [how it is run, the exit status of a bad command line]
const CLIS = [
  [["tools/grade-main.mjs"], 1], // README: 1 for bad arguments (2: grading itself failed)
  [["tools/bench.mjs"], 2],
  [["tools/run-lessons.mjs"], 2],
  [["tools/bench-readme.mjs"], 2],
  [["tools/dev.mjs"], 2],
  [["tools/serve.mjs"], 2],
  [["tools/throttle-proxy.mjs"], 2],
  [["tools/startup-ab.mjs"], 2],
  [["tools/cli.mjs", "build"], 2],
  [["tools/cli.mjs", "start"], 2],
  [["tools/cli.mjs", "grade"], 1], // npm run grade: the grader's own status, before set-up and build
  [["tools/cli.mjs", "lessons"], 2],
  [["tools/cli.mjs", "bench"], 2],
  [["tools/cli.mjs", "bench", "--readme"], 2],
];

describe("an unknown option: the error and the usage on stderr, nothing started", () => {
  test.concurrent.each(CLIS)("%j", async (cmd, status) => {
    const r = await node(...cmd, "--no-such-flag");
    expect(r.status).toBe(status);
    expect(r.stderr).toMatch(/^error: unknown option --no-such-flag\n\nusage: /);
    expect(r.stdout).toBe(""); // no "[rlf] building…", no server, no browser
  });

  test.concurrent.each(CLIS)("%j --help: the usage on stdout, exit 0", async (cmd) => {
    const r = await node(...cmd, "--help");
    expect(r.status).toBe(0);
    expect(r.stdout).toMatch(/^usage: /);
  });

  test.concurrent("cli.mjs: an unknown command is a usage error too", async () => {
    const r = await node("tools/cli.mjs", "frobnicate");
    expect(r.status).toBe(2);
    expect(r.stderr).toMatch(/^error: unknown command frobnicate\n\nusage: node tools\/cli\.mjs COMMAND/);
  });
});

describe("the options each tool knows", () => {
  test("grade", () => {
    const o = parseGradeArgs(["--", "subs", "--out", "g", "--jobs", "3", "--shard", "2/4", "--marks", "a.csv", "--marks", "b.json",
      "--lms-points", "all", "--ahead", "1", "--no-resume", "--no-scan", "--lesson", "s3", "--cell-timeout", "5", "--student-from", "filename"]);
    expect(o).toMatchObject({ inputs: [resolve("subs")], out: resolve("g"), jobs: 3, shard: [2, 4], lmsPoints: "all", ahead: 1,
      resume: false, scan: false, lesson: "s3", cellTimeout: 5, notebookTimeout: 600, studentFrom: "filename" });
    expect(o.marks).toEqual([resolve("a.csv"), resolve("b.json")]);
    expect(parseGradeArgs(["x"])).toMatchObject({ jobs: 2, ahead: 0, shard: [1, 1], resume: true, scan: true, lmsPoints: "authoritative" });
    expect(() => parseGradeArgs(["x", "--out"])).toThrow("--out needs a value");
    expect(() => parseGradeArgs(["x", "--jobs", "two"])).toThrow("--jobs takes a number, not two");
    // the LMS options are passed on to tools/gradebook.py (README "Importing into Canvas / Moodle")
    expect(parseGradeArgs(["x", "--canvas-ids", "ids.csv", "--canvas-id-column", "SIS User ID"]))
      .toMatchObject({ canvasIds: resolve("ids.csv"), canvasIdColumn: "SIS User ID" });
    expect(parseGradeArgs(["x"])).toMatchObject({ canvasIds: null, canvasIdColumn: null });
    expect(() => parseGradeArgs(["x", "--canvas-id-column", "Email"])).toThrow('--canvas-id-column is "SIS Login ID" or "SIS User ID"');
  });

  test("bench", () => {
    const o = parseBenchArgs(["--only", "grade", "--skip-pyodide", "--agents", "dqn,ppo", "--budget", "2000", "--jobs", "1", "--network", "3g"]);
    expect(o).toEqual({ out: join(ROOT, "reports", "bench.json"), only: "grade", pyodide: false, repeats: 3, agents: ["dqn", "ppo"],
      budget: 2000, jobs: 1, network: ["3g"] });
    expect(parseBenchArgs([])).toEqual({ out: join(ROOT, "reports", "bench.json"), only: null, pyodide: true, repeats: 3 });
    expect(parseBenchArgs(["--skip-cpython", "--parallel", "--peers"])).toMatchObject({ cpython: false, parallel: true, peers: true });
  });

  test("bench: the result line among what a bench file prints", () => {
    expect(benchResult(0, "progress\n@@RESULT@@[{\"a\": 1}]\n", () => "failed")).toEqual([{ a: 1 }]);
    expect(() => benchResult(0, "no result\n", () => "x.py failed")).toThrow("x.py failed");
    expect(() => benchResult(1, "@@RESULT@@[]\n", () => "x.py failed")).toThrow("x.py failed");
  });

  test("lessons", () => {
    expect(parseLessonsArgs(["a.md", "--out", "r.json", "--cell-timeout", "10", "b.ipynb"]))
      .toEqual({ help: undefined, out: resolve("r.json"), files: [resolve("a.md"), resolve("b.ipynb")], cellTimeout: 10, kernelTimeout: 240 });
  });

  test("bench --readme", () => {
    expect(parseReadmeArgs(["--readme", "--from", "r.json", "--check"])).toEqual({ help: undefined, from: resolve("r.json"), check: true });
    expect(parseReadmeArgs(["--readme"])).toMatchObject({ from: null, check: false });
  });

  test("throttle-proxy", () => {
    expect(parseProxyArgs(["3g", "http://127.0.0.1:9/", "8011"])).toEqual({ help: undefined, network: "3g", upstream: "http://127.0.0.1:9/", port: 8011 });
    expect(parseProxyArgs([])).toMatchObject({ network: "10mbit", port: 8010 });
    expect(() => parseProxyArgs(["5g"])).toThrow("no network 5g");
  });

  test("args.mjs: short messages, a leading -- dropped, numbers checked", () => {
    const options = { out: { type: "string" }, quiet: { type: "boolean" } };
    expect(parseCommandLine(["--", "--out", "x", "f"], { options, positionals: true })).toEqual({ values: { out: "x" }, positionals: ["f"] });
    expect(parseCommandLine(["--out=-x"], { options }).values.out).toBe("-x");
    expect(() => parseCommandLine(["--out", "--quiet"], { options })).toThrow(/^--out needs a value/);
    expect(() => parseCommandLine(["--quiet=1"], { options })).toThrow("--quiet takes no value");
    expect(() => parseCommandLine(["f"], { options })).toThrow("unexpected argument f");
    expect(() => parseCommandLine(["-z"], { options })).toThrow(UsageError);
    expect(numberOption({ n: "3.5" }, "n")).toBe(3.5);
    expect(numberOption({}, "n")).toBe(undefined);
    expect(() => numberOption({ n: "" }, "n")).toThrow("--n takes a number");
  });
});
