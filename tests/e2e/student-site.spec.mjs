// The student site holds no solution and no hidden test: every line an instructor wrote between
// BEGIN/END SOLUTION (or HIDDEN TESTS) markers, and every test the grader keeps, is searched for
// in every text file of dist/. The instructor copies and masters live in build/, outside the site.
import { existsSync, readFileSync, readdirSync, statSync } from "node:fs";
import { extname, join, relative } from "node:path";
import { expect, test } from "@playwright/test";

const ROOT = join(import.meta.dirname, "..", "..");
const DIST = join(ROOT, "dist");
const GRADER = join(ROOT, "build", "grader");
const INSTRUCTOR = join(ROOT, "build", "instructor");
const src = (cell) => [].concat(cell.source).join("");

function* files(dir) {
  for (const name of readdirSync(dir)) {
    const p = join(dir, name);
    if (statSync(p).isDirectory()) yield* files(p);
    else yield p;
  }
}

// Markers in any spelling (case, plural, spacing): a misspelt one must not hide a leak from this
// test (the build refuses near misses too: rlf.judge.assign.NEAR_MARKER).
const BEGIN_SOLUTION = /\b(begin|start)[\s_-]*solutions?\b/i;
const END_SOLUTION = /\b(end|stop)[\s_-]*solutions?\b/i;
const BEGIN_HIDDEN = /\b(begin|start)[\s_-]*hidden/i;
const END_HIDDEN = /\b(end|stop)[\s_-]*hidden/i;

function regions(text, begin, end) {
  const out = [];
  let inside = false;
  for (const line of text.split("\n")) {
    if (begin.test(line)) inside = true;
    else if (end.test(line)) inside = false;
    else if (inside) out.push(line.trim());
  }
  return out;
}

// Lines long and specific enough that finding one in the site means it leaked.
const telling = (line) => line.length >= 16 && !/^(#|"""|'''|pass$|return$|\)|\]|\})/.test(line);

function secretLines() {
  const masters = existsSync(GRADER) ? readdirSync(GRADER).filter((f) => f.endsWith(".master.json")) : [];
  const lines = new Map(); // line -> where it comes from
  for (const f of masters) {
    const id = f.replace(".master.json", "");
    const master = JSON.parse(readFileSync(join(GRADER, f), "utf8"));
    const inst = JSON.parse(readFileSync(join(INSTRUCTOR, `${id}.ipynb`), "utf8"));
    const context = new Set(); // lines the lesson shows anyway (outside any secret region)
    for (const cell of inst.cells) {
      const text = src(cell);
      const hidden = new Set([...regions(text, BEGIN_SOLUTION, END_SOLUTION), ...regions(text, BEGIN_HIDDEN, END_HIDDEN)]);
      for (const l of text.split("\n")) if (!hidden.has(l.trim())) context.add(l.trim());
      for (const l of hidden) if (telling(l)) lines.set(l, `${id} cell ${cell.id}`);
    }
    for (const [gid, body] of Object.entries(master.secrets.tests || {})) {
      for (const l of String(body).split("\n").map((x) => x.trim())) if (telling(l)) lines.set(l, `${id} test ${gid}`);
    }
    for (const l of context) lines.delete(l);
  }
  return lines;
}

test("no solution line or hidden test of any lesson appears anywhere in the student site", () => {
  const secrets = secretLines();
  expect(secrets.size, "graded lessons must contribute solution lines to search for").toBeGreaterThan(20);
  const leaks = [];
  for (const file of files(DIST)) {
    if (![".html", ".js", ".mjs", ".json", ".ipynb", ".md", ".txt", ".py", ".css"].includes(extname(file))) continue;
    const text = readFileSync(file, "utf8");
    for (const [line, where] of secrets) {
      if (text.includes(line) || text.includes(JSON.stringify(line).slice(1, -1))) leaks.push(`${relative(DIST, file)}: ${where}: ${line}`);
    }
  }
  expect(leaks).toEqual([]);
});

test("student notebooks carry no answer keys and lock what the instructor locked", () => {
  const masters = readdirSync(GRADER).filter((f) => f.endsWith(".master.json"));
  expect(masters.length).toBeGreaterThan(0);
  for (const f of masters) {
    const id = f.replace(".master.json", "");
    const student = JSON.parse(readFileSync(join(DIST, "lite", "files", "lessons", `${id}.ipynb`), "utf8"));
    for (const cell of student.cells) {
      const meta = cell.metadata || {};
      const rlf = meta.rlf || {};
      expect(rlf.answer, `${id} cell ${cell.id} carries an answer`).toBeUndefined();
      expect(rlf.hidden_cases, `${id} cell ${cell.id} carries hidden cases`).toBeUndefined();
      expect(src(cell)).not.toMatch(BEGIN_SOLUTION);
      expect(src(cell)).not.toMatch(BEGIN_HIDDEN);
      if (meta.nbgrader && meta.nbgrader.locked) {
        expect(meta.editable, `${id} cell ${cell.id}`).toBe(false);
        expect(meta.deletable, `${id} cell ${cell.id}`).toBe(false);
      }
    }
  }
});
