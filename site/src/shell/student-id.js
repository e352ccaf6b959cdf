// One rule for student ids, the twin of py/rlf/grading/ids.py (student_key and friends): the
// lesson page and tools/grade.mjs use it here, the gradebook there, and both are tested against
// tests/fixtures/student-ids.json. Pure; runs in the browser and in Node.
//
// Two ids are the same student exactly when their keys are equal: NFKC, casefold, NFKC again,
// white space stripped from both ends, control and format characters written as visible
// escapes (\x1b, \u202e). An empty key, or one holding such characters, is a problem to flag.
// JavaScript has no casefold: foldChar is toUpperCase().toLowerCase() one code point at a time
// (so no final-sigma context) with the few characters where that differs from Python's
// str.casefold(); tests/py/test_student_ids.py compares the two on every code point Python's
// tables assign.

// An id that is its own file name; the lesson page accepts only these.
export const PLAIN_ID = /^[A-Za-z0-9][A-Za-z0-9._@-]{0,63}$/;

// Stripped from both ends (after NFKC). The same list as ids.py's _ID_SPACE.
const SPACE = "\t\n\v\f\r \x85\xa0\u1680\u2000\u2001\u2002\u2003\u2004\u2005\u2006\u2007\u2008\u2009\u200a\u2028\u2029\u202f\u205f\u3000\ufeff";

// Control, format, separator and surrogate code points (Cc, Cf of Unicode 15, Zl, Zp, Cs) as
// fixed ranges, the same as ids.py's _HIDDEN, so neither side depends on its Unicode version.
const HIDDEN = [[0x00, 0x1f], [0x7f, 0x9f], [0xad, 0xad], [0x600, 0x605], [0x61c, 0x61c], [0x6dd, 0x6dd],
  [0x70f, 0x70f], [0x890, 0x891], [0x8e2, 0x8e2], [0x180e, 0x180e], [0x200b, 0x200f], [0x2028, 0x202e],
  [0x2060, 0x2064], [0x2066, 0x206f], [0xd800, 0xdfff], [0xfeff, 0xfeff], [0xfff9, 0xfffb], [0x110bd, 0x110bd],
  [0x110cd, 0x110cd], [0x13430, 0x1343f], [0x1bca0, 0x1bca3], [0x1d173, 0x1d17a], [0xe0001, 0xe0001],
  [0xe0020, 0xe007f]];
const HIDDEN_RE = new RegExp(`[${HIDDEN.map(([a, b]) => `\\u{${a.toString(16)}}-\\u{${b.toString(16)}}`).join("")}]`, "u");
const hidden = (c) => HIDDEN.some(([a, b]) => c >= a && c <= b);

const hex = (c, n) => c.toString(16).padStart(n, "0");
const escape = (c) => (c < 0x100 ? `\\x${hex(c, 2)}` : c < 0x10000 ? `\\u${hex(c, 4)}` : `\\u{${c.toString(16)}}`);

// JSON.stringify(data, null, indent) with every control, format and separator character (not
// only the C0 ones JSON escapes) as a \u escape: the same data, but a file no student text can
// colour, reorder or break into lines when it is shown (results.py's json_text). JSON escapes C0
// and lone surrogates itself; the raw C0 left are its indentation.
const JSON_HIDDEN_RE = new RegExp(`[${HIDDEN.filter(([a]) => a > 0x1f).map(([a, b]) => `\\u{${a.toString(16)}}-\\u{${b.toString(16)}}`).join("")}]`, "gu");

export function jsonText(data, indent) {
  const text = JSON.stringify(data, null, indent);
  return text === undefined ? text : text.replace(JSON_HIDDEN_RE, (ch) => Array.from({ length: ch.length },
    (_, i) => `\\u${hex(ch.charCodeAt(i), 4)}`).join(""));
}

// `text` with every control, format and separator character as a visible escape, but those in
// `keep` (ids.py's printable).
export function printable(text, keep = "") {
  let out = "";
  for (const ch of String(text)) {
    const c = ch.codePointAt(0);
    out += hidden(c) && !keep.includes(ch) ? escape(c) : ch;
  }
  return out;
}

function foldChar(ch) {
  const c = ch.codePointAt(0);
  if (c === 0x131) return ch; // dotless i: casefold keeps it
  if (c === 0x1e9e) return "ss"; // capital sharp s
  if (c >= 0x13a0 && c <= 0x13f5) return ch; // Cherokee folds to its capitals
  if (c >= 0x13f8 && c <= 0x13fd) return String.fromCodePoint(c - 8);
  if (c >= 0xab70 && c <= 0xabbf) return String.fromCodePoint(c - 0xab70 + 0x13a0);
  return ch.toUpperCase().toLowerCase();
}

function stripSpace(s) {
  const chars = [...s];
  let i = 0;
  let j = chars.length;
  while (i < j && SPACE.includes(chars[i])) i++;
  while (j > i && SPACE.includes(chars[j - 1])) j--;
  return chars.slice(i, j).join("");
}

function folded(id) {
  // lone surrogates (no NFKC for them) as U+FFFD, as Python's clean_data leaves them
  const nfkc = String(id).replace(/[\ud800-\udbff](?![\udc00-\udfff])|(?<![\ud800-\udbff])[\udc00-\udfff]/g, "\ufffd").normalize("NFKC");
  return stripSpace([...nfkc].map(foldChar).join("").normalize("NFKC"));
}

// The comparison form of a student id (ids.py's student_key).
export function studentKey(id) {
  return printable(folded(id));
}

// "empty", "control" (it holds control or format characters) or null.
export function studentIdProblem(id) {
  if (typeof id !== "string") return "empty";
  const key = folded(id);
  if (!key) return "empty";
  return HIDDEN_RE.test(key) ? "control" : null;
}

const UTF8 = new TextEncoder();

// A bounded file-name stem: a plain id is its own stem, any other is <slug>~<10 hex of its
// sha256> (ids.py's id_file_stem). "~" is never in a plain id, so stems of different ids differ.
export function idFileStem(text) {
  const s = String(text).replace(/[\ud800-\udbff](?![\udc00-\udfff])|(?<![\ud800-\udbff])[\udc00-\udfff]/g, "\ufffd");
  if (PLAIN_ID.test(s)) return s;
  const slug = [...s.replace(/[^A-Za-z0-9._@-]+/gu, "_")].slice(0, 40).join("");
  return `${slug}~${sha256Hex(UTF8.encode(s)).slice(0, 10)}`;
}

// SHA-256 (FIPS 180-4) of bytes, as hex: small and synchronous, for file names (the page has
// only the asynchronous crypto.subtle).
const K = new Int32Array([
  0x428a2f98, 0x71374491, 0xb5c0fbcf, 0xe9b5dba5, 0x3956c25b, 0x59f111f1, 0x923f82a4, 0xab1c5ed5, 0xd807aa98,
  0x12835b01, 0x243185be, 0x550c7dc3, 0x72be5d74, 0x80deb1fe, 0x9bdc06a7, 0xc19bf174, 0xe49b69c1, 0xefbe4786,
  0x0fc19dc6, 0x240ca1cc, 0x2de92c6f, 0x4a7484aa, 0x5cb0a9dc, 0x76f988da, 0x983e5152, 0xa831c66d, 0xb00327c8,
  0xbf597fc7, 0xc6e00bf3, 0xd5a79147, 0x06ca6351, 0x14292967, 0x27b70a85, 0x2e1b2138, 0x4d2c6dfc, 0x53380d13,
  0x650a7354, 0x766a0abb, 0x81c2c92e, 0x92722c85, 0xa2bfe8a1, 0xa81a664b, 0xc24b8b70, 0xc76c51a3, 0xd192e819,
  0xd6990624, 0xf40e3585, 0x106aa070, 0x19a4c116, 0x1e376c08, 0x2748774c, 0x34b0bcb5, 0x391c0cb3, 0x4ed8aa4a,
  0x5b9cca4f, 0x682e6ff3, 0x748f82ee, 0x78a5636f, 0x84c87814, 0x8cc70208, 0x90befffa, 0xa4506ceb, 0xbef9a3f7,
  0xc67178f2]);

export function sha256Hex(bytes) {
  const n = bytes.length;
  const padded = new Uint8Array(Math.ceil((n + 9) / 64) * 64);
  padded.set(bytes);
  padded[n] = 0x80;
  const view = new DataView(padded.buffer);
  view.setUint32(padded.length - 8, Math.floor(n / 0x20000000));
  view.setUint32(padded.length - 4, (n * 8) >>> 0);
  const h = new Int32Array([0x6a09e667, 0xbb67ae85, 0x3c6ef372, 0xa54ff53a, 0x510e527f, 0x9b05688c, 0x1f83d9ab, 0x5be0cd19]);
  const w = new Int32Array(64);
  for (let off = 0; off < padded.length; off += 64) {
    for (let i = 0; i < 16; i++) w[i] = view.getInt32(off + 4 * i);
    for (let i = 16; i < 64; i++) {
      const x = w[i - 15];
      const y = w[i - 2];
      const s0 = ((x >>> 7) | (x << 25)) ^ ((x >>> 18) | (x << 14)) ^ (x >>> 3);
      const s1 = ((y >>> 17) | (y << 15)) ^ ((y >>> 19) | (y << 13)) ^ (y >>> 10);
      w[i] = (w[i - 16] + s0 + w[i - 7] + s1) | 0;
    }
    let a = h[0], b = h[1], c = h[2], d = h[3], e = h[4], f = h[5], g = h[6], k = h[7];
    for (let i = 0; i < 64; i++) {
      const S1 = ((e >>> 6) | (e << 26)) ^ ((e >>> 11) | (e << 21)) ^ ((e >>> 25) | (e << 7));
      const t1 = (k + S1 + ((e & f) ^ (~e & g)) + K[i] + w[i]) | 0;
      const S0 = ((a >>> 2) | (a << 30)) ^ ((a >>> 13) | (a << 19)) ^ ((a >>> 22) | (a << 10));
      const t2 = (S0 + ((a & b) ^ (a & c) ^ (b & c))) | 0;
      k = g; g = f; f = e; e = (d + t1) | 0; d = c; c = b; b = a; a = (t1 + t2) | 0;
    }
    h[0] += a; h[1] += b; h[2] += c; h[3] += d; h[4] += e; h[5] += f; h[6] += g; h[7] += k;
  }
  let out = "";
  for (let i = 0; i < 8; i++) out += hex(h[i] >>> 0, 8);
  return out;
}
