// tools/json-lines.mjs, the client of the judge and of the dev worker, against a tiny child:
// answers matched by id whatever their order, a crash or a failed start a clear rejection.
import { PassThrough } from "node:stream";
import { describe, expect, test } from "vitest";
import { eachLine, jsonLinesChild } from "../../tools/json-lines.mjs";

// Says it is ready, then answers each request with its `x` doubled; a request {slow: true} is
// answered after the next one; {die: n} exits with n; {noise: true} prints a line first.
const CHILD = `
const rl = require("node:readline").createInterface({ input: process.stdin });
console.log(JSON.stringify({ ready: true }));
let held = null;
rl.on("line", (line) => {
  const req = JSON.parse(line);
  if (req.die !== undefined) process.exit(req.die);
  if (req.noise) console.log("not json at all");
  if (req.err) console.error("oops " + req.err);
  const answer = JSON.stringify({ id: req.id, y: req.x * 2 });
  if (req.slow) { held = answer; return; }
  console.log(answer);
  if (held) { console.log(held); held = null; }
});`;

const start = (opts) => jsonLinesChild(process.execPath, ["-e", CHILD], { name: "the test child", ...opts });

describe("jsonLinesChild", () => {
  test("answers are matched to their requests by id, in whatever order they come", async () => {
    const other = [];
    const errs = [];
    const c = start({ onOther: (l) => other.push(l), onStderr: (l) => errs.push(l) });
    expect(await c.ready).toBe(true);
    const slow = c.ask({ x: 1, slow: true });
    const quick = c.ask({ x: 2, noise: true, err: "two" });
    expect(await quick).toEqual({ id: 2, y: 4 });
    expect(await slow).toEqual({ id: 1, y: 2 });
    expect(other).toEqual(["not json at all"]);
    c.close();
    await new Promise((r) => c.child.on("close", r));
    expect(errs).toEqual(["oops two"]);
  });

  test("a child that dies rejects what waits and what is asked after, saying it exited", async () => {
    const c = start({ onStderr: () => {} });
    await c.ready;
    const waiting = c.ask({ x: 1, slow: true });
    const killer = c.ask({ die: 3 });
    await expect(waiting).rejects.toThrow("the test child exited (3)");
    await expect(killer).rejects.toThrow("the test child exited (3)");
    await expect(c.ask({ x: 1 })).rejects.toThrow("the test child exited (3)");
  });

  test("a command that cannot start is an error naming it; ready is false", async () => {
    const c = jsonLinesChild("/nonexistent/python", [], { name: "the judge process" });
    await expect(c.ask({ op: "plan" })).rejects.toThrow(/the judge process could not be started: .*ENOENT/);
    expect(await c.ready).toBe(false);
  });
});

describe("eachLine", () => {
  test("lines however the chunks fall, the last one without a newline, long ones cut", async () => {
    const s = new PassThrough();
    const lines = [];
    eachLine(s, (l) => lines.push(l), { maxLine: 5 });
    for (const chunk of ["ab", "c\nde", "f\n\nlonger than five", "\ntail"]) s.write(chunk);
    s.end();
    await new Promise((r) => s.on("end", r));
    expect(lines).toEqual(["abc", "def", "", "longe", "tail"]);
  });
});
