// A child process spoken to in JSON lines: one request object a line on its stdin, one answer a
// line on its stdout, matched by `id` (numbered here, echoed by the child). The grader's judge
// (python -m rlf.judge.judge --serve, tools/grade.mjs) and the dev server's worker
// (tools/dev_worker.py, tools/dev.mjs) are such children.
import { spawn } from "node:child_process";

/**
 * Call `onLine` with every line `stream` carries (without its "\n"). Linear in the text however
 * it is cut into chunks; a line longer than `maxLine` characters is cut to its first `maxLine`.
 * What follows the last newline when the stream ends is a line too.
 */
export function eachLine(stream, onLine, { maxLine = Infinity } = {}) {
  stream.setEncoding("utf8");
  let parts = []; // the current line's chunks, joined once it ends
  let length = 0;
  const keep = (piece) => {
    if (length >= maxLine) return;
    parts.push(piece.slice(0, maxLine - length));
    length += piece.length;
  };
  stream.on("data", (chunk) => {
    let nl;
    while ((nl = chunk.indexOf("\n")) >= 0) {
      keep(chunk.slice(0, nl));
      chunk = chunk.slice(nl + 1);
      const line = parts.join("");
      parts = [];
      length = 0;
      onLine(line);
    }
    if (chunk) keep(chunk);
  });
  stream.on("end", () => {
    if (parts.length) onLine(parts.join(""));
  });
}

/**
 * Start `command` with `args` and talk to it in JSON lines.
 *
 * - `ask(req)` sends `{...req, id}` and resolves with the child's answer of that id. It rejects
 *   when the child exits (or cannot start) first: `${name} exited (1)`.
 * - `ready` resolves true at the child's `{"ready": true}` line (a child that needs time to
 *   start says so), false when it exits without one.
 * - `close()` ends the child's stdin (a JSON-lines server stops there); `kill()` sends SIGTERM.
 *
 * Options: `cwd` and `env` for spawn; `name`, what the errors call the child; `onStderr(line)`
 * takes its stderr line by line (default: passed through to ours); `onOther(line)` gets every
 * stdout line that answers no waiting request (not JSON, or an unknown id; default: dropped).
 */
export function jsonLinesChild(command, args, { cwd, env, name = command, onStderr, onOther = () => {} } = {}) {
  const child = spawn(command, args, { cwd, env, stdio: ["pipe", "pipe", onStderr ? "pipe" : "inherit"] });
  const waiting = new Map();
  let nextId = 1;
  let dead = null;
  let markReady;
  const ready = new Promise((resolve) => { markReady = resolve; });
  const die = (err) => {
    if (dead) return;
    dead = err;
    markReady(false);
    for (const w of waiting.values()) w.reject(err);
    waiting.clear();
  };
  child.on("error", (err) => die(new Error(`${name} could not be started: ${err.message}`)));
  // "close", not "exit": by then every answer the child wrote before it ended has been read
  child.on("close", (code, signal) => die(new Error(`${name} exited (${code ?? signal})`)));
  child.stdin.on("error", () => {}); // a write after the child died: its exit says why
  if (onStderr) eachLine(child.stderr, onStderr, { maxLine: 100_000 });
  eachLine(child.stdout, (line) => {
    let msg;
    try {
      msg = JSON.parse(line);
    } catch {
      return onOther(line);
    }
    if (msg && msg.ready === true && msg.id === undefined) return markReady(true);
    const w = msg && waiting.get(msg.id);
    if (!w) return onOther(line);
    waiting.delete(msg.id);
    w.resolve(msg);
  });
  const ask = (req) => new Promise((resolve, reject) => {
    if (dead) return reject(dead);
    const id = nextId++;
    waiting.set(id, { resolve, reject });
    child.stdin.write(`${JSON.stringify({ ...req, id })}\n`);
  });
  return { ask, ready, close: () => child.stdin.end(), kill: () => child.kill(), child };
}
