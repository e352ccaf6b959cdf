// Property-based fuzzing (fast-check, fixed seeds, bounded runs) of what the grader reads from
// the student: identify() over notebooks of any shape, the submission id and file-name parsing,
// the values read back from the kernel, the console escaping, and the static server's request
// handling. None may throw (beyond its documented error), hang, or let student text end a line.
// Seeded, so a failure replays; the whole file runs in a few seconds.
import { rawRequest } from "./raw-request.js";
import { join } from "node:path";
import fc from "fast-check";
import { afterAll, beforeAll, describe, expect, test } from "vitest";
import { identify, nestedTooDeep, parsePyStr, PyStrError, pyString } from "../../tools/grade.mjs";
import { printable } from "../../tools/run-lessons.mjs";
import { badRequest, etagMatches, ownPath, resolvePath, serve } from "../../tools/serve.mjs";
import { whoSubmitted } from "../../tools/submission-id.mjs";
import { idInSource, parseSubmissionFileName } from "../../site/src/shell/submission.js";

const ROOT = join(import.meta.dirname, "..", "..");
const SITE = join(ROOT, "tests", "fixtures", "site");
const MASTERS = new Map([["09-gate-corner", { lesson: "s9" }], ["04c-q-learning", { lesson: "s43" }], ["s3", { lesson: "s3" }]]);
const RUNS = { seed: 30, numRuns: 300 };
const CONTROL = /[\u0000-\u001f\u007f-\u009f\u2028\u2029]/;

// Text with the characters that break parsers and consoles, in runs long enough to expose
// backtracking: newlines, spaces, quotes, brackets, escapes, the id syntax.
const nasty = fc.constantFrom("\n", " ", "\t", "\r", '"', "'", "\\", "[", "]", "{", "}", "(", ")", ",", "__", ".ipynb",
  "set_student(", "set_student(\"", "\u001b[", "\u001b]0;", "\u0007", "\u2028", "\ud800", "😀", "(1)", "%", "/", "W/", "\0");
const nastyText = fc.array(fc.oneof(nasty, fc.string({ maxLength: 5 }), fc.tuple(nasty, fc.nat(3000)).map(([s, n]) => s.repeat(n))),
  { maxLength: 30 }).map((parts) => parts.join(""));
const anyText = fc.oneof(fc.string(), fc.string({ unit: "grapheme" }), fc.string({ unit: "binary" }), nastyText);

// Notebook-shaped JSON whose every field may be of the wrong type.
const value = fc.oneof(anyText, fc.integer(), fc.constant(null), fc.boolean(), fc.array(anyText, { maxLength: 3 }),
  fc.dictionary(fc.string({ maxLength: 8 }), fc.string(), { maxKeys: 3 }));
const cell = fc.record({
  cell_type: fc.oneof(fc.constant("code"), value),
  metadata: fc.oneof(fc.record({ rlf: fc.oneof(fc.record({ kind: fc.oneof(fc.constant("identity"), value) }), value) }), value),
  source: fc.oneof(nastyText, fc.array(fc.oneof(nastyText, value), { maxLength: 4 }), value),
}, { requiredKeys: [] });
const notebookText = fc.oneof(
  fc.record({
    metadata: fc.oneof(fc.record({ rlf: fc.oneof(fc.record({ id: fc.oneof(fc.constantFrom(...MASTERS.keys()), value),
      student_id: value, lesson: value }, { requiredKeys: [] }), value) }, { requiredKeys: [] }), value),
    cells: fc.oneof(fc.array(cell, { maxLength: 5 }), value),
  }, { requiredKeys: [] }).map((nb) => JSON.stringify(nb)),
  fc.json(),
  anyText,
  fc.nat(30_000).map((d) => `{"cells": [{"cell_type": "code", "source": ${"[".repeat(d)}"x"${"]".repeat(d)}}]}`),
);
const fileName = fc.tuple(fc.constantFrom("", "subs/", "a/b\\c/"), anyText, fc.constantFrom("", "__09-gate-corner", "__s3 (1)"),
  fc.constantFrom(".ipynb", "")).map((parts) => parts.join(""));

describe("fuzz: identify and the submission id", () => {
  test("identify() never throws, whatever the file holds and whatever its name", () => {
    fc.assert(fc.property(fileName, notebookText, fc.constantFrom("metadata", "filename"), (file, text, from) => {
      const who = identify(file, text, MASTERS, from);
      expect(who.lesson === null || MASTERS.has(who.lesson)).toBe(true);
      expect(typeof who.student).toBe("string");
      expect(Array.isArray(who.identity)).toBe(true);
    }), RUNS);
  });

  test("file names, set_student cells and whoSubmitted never throw; a parsed name gives back its parts", () => {
    fc.assert(fc.property(anyText, (s) => {
      const parsed = parseSubmissionFileName(s);
      if (parsed) {
        expect(parsed.lesson.length).toBeGreaterThan(0);
        expect(s.split(/[\\/]/).pop()).toContain(`${parsed.student}__${parsed.lesson}`);
      }
      const id = idInSource(s);
      expect(id === null || (typeof id === "string" && !id.includes("\n"))).toBe(true);
      expect(typeof whoSubmitted(s, { metadata: { rlf: { student_id: s } }, cells: [{ cell_type: "code", source: s }] }).student)
        .toBe("string");
    }), RUNS);
  });

  test("nestedTooDeep agrees with JSON.parse on what is JSON, and is one pass", () => {
    fc.assert(fc.property(fc.json({ depthSize: "large" }), fc.nat(12), (text, limit) => {
      const depth = (v) => (v !== null && typeof v === "object" ? 1 + Math.max(0, ...Object.values(v).map(depth)) : 0);
      expect(nestedTooDeep(text, limit) >= 0).toBe(depth(JSON.parse(text)) > limit);
    }), RUNS);
  });
});

describe("fuzz: values and console text", () => {
  test("pyString and parsePyStr round-trip any text; anything else is a PyStrError", () => {
    fc.assert(fc.property(anyText, (s) => {
      expect(parsePyStr(pyString(s))).toBe(s);
      try {
        parsePyStr(s);
      } catch (err) {
        expect(err).toBeInstanceOf(PyStrError);
      }
    }), RUNS);
  });

  test("printable() leaves no control character, line break or bidi override, and keeps plain text as it is", () => {
    fc.assert(fc.property(anyText, fc.nat(3000), (s, max) => {
      const out = printable(s, max + 1);
      expect(out).not.toMatch(CONTROL);
      expect(out).not.toMatch(/[\u202a-\u202e\u2066-\u2069]/);
      if (/^[ -[\]-~]*$/.test(s) && s.length <= max + 1) expect(out).toBe(s);
    }), RUNS);
  });
});

describe("fuzz: the static server", () => {
  let server;
  let port;
  beforeAll(async () => {
    ({ server, port } = await serve({ root: SITE, port: 0 }));
  });
  afterAll(() => server.close());

  const target = fc.oneof(fc.constant("/"), nastyText.map((s) => `/${s}`), anyText,
    fc.webUrl({ withQueryParameters: true, withFragments: true }));

  test("badRequest, ownPath, resolvePath and etagMatches never throw; nothing outside the root", () => {
    fc.assert(fc.property(target, fc.constantFrom("GET", "HEAD", "POST", "", "get"), anyText, (url, method, header) => {
      badRequest({ method, url });
      const own = ownPath(url, "http://127.0.0.1:8000");
      expect(own === null || typeof own === "string").toBe(true);
      const file = resolvePath(SITE, own ?? url);
      expect(file === null || file.startsWith(`${SITE}/`)).toBe(true);
      expect(typeof etagMatches(header, '"x"')).toBe("boolean");
    }), RUNS);
  });

  const raw = (bytes) => rawRequest(port, bytes);
  const headerValue = fc.oneof(fc.string({ maxLength: 40 }), fc.tuple(nasty, fc.nat(8000)).map(([s, n]) => s.repeat(n)));

  test("raw requests with any target and headers get an answer, and the server keeps serving", async () => {
    await fc.assert(fc.asyncProperty(target, fc.constantFrom("GET", "HEAD", "POST", "CONNECT", "BREW"),
      fc.constantFrom("If-None-Match", "Accept-Encoding", "Host", "X"), headerValue, async (url, method, name, val) => {
        const status = await raw(Buffer.from(`${method} ${url} HTTP/1.1\r\nHost: 127.0.0.1\r\n${name}: ${val}\r\n\r\n`, "utf8"));
        expect(status === 0 || status === 200 || status === 304 || (status >= 400 && status < 500), `${status}`).toBe(true);
      }), { seed: 30, numRuns: 80 });
    expect(await raw(`GET /index.html HTTP/1.1\r\nHost: 127.0.0.1:${port}\r\n\r\n`)).toBe(200);
  }, 20_000);
});
