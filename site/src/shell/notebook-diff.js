// Compare the student's copy of a lesson with the notebook the course ships. Pure.
//
// A notebook's *content hash* ("rlf.nbhash/1") covers only what a student writes: each cell's
// type and normalised source, in order. Outputs, execution counts and metadata do not count,
// so running a lesson does not make it "modified". Python reference (for the build):
//   cells = [[c["cell_type"], normalise(c["source"])] for c in nb["cells"]]
//   sha256(json.dumps(cells, ensure_ascii=False, separators=(",", ":")).encode()).hexdigest()
// where normalise joins a list source, turns \r\n and \r into \n, strips trailing whitespace
// of each line and trailing blank lines.

export const HASH_SCHEMA = "rlf.nbhash/1";

export function normalizeSource(source) {
  const text = Array.isArray(source) ? source.join("") : String(source ?? "");
  return text.replace(/\r\n?/g, "\n").split("\n").map((l) => l.replace(/\s+$/, "")).join("\n").replace(/\n+$/, "");
}

export function canonicalCells(nb) {
  return JSON.stringify((nb.cells || []).map((c) => [c.cell_type, normalizeSource(c.source)]));
}

export async function hashNotebook(nb) {
  const bytes = new TextEncoder().encode(canonicalCells(nb));
  const digest = await globalThis.crypto.subtle.digest("SHA-256", bytes);
  return [...new Uint8Array(digest)].map((b) => b.toString(16).padStart(2, "0")).join("");
}

// Pair the cells of the original and the student's copy: by cell id where both have one,
// then the rest in order by an LCS on (type, source). Returns rows in the student's order with
// removed original cells placed where they were:
//   {status: "same"|"modified"|"added"|"removed", original, student, originalIndex, studentIndex}
export function compareNotebooks(original, student) {
  const a = original.cells || [];
  const b = student.cells || [];
  const pairOfB = new Map(); // b index -> a index
  const usedA = new Set();
  const idIndex = new Map(a.map((c, i) => [c.id, i]).filter(([id]) => id));
  b.forEach((c, j) => {
    const i = c.id ? idIndex.get(c.id) : undefined;
    if (i !== undefined && !usedA.has(i)) {
      pairOfB.set(j, i);
      usedA.add(i);
    }
  });
  // unmatched cells: LCS on identical (type, source), then same-position same-type pairing
  const restA = a.map((_, i) => i).filter((i) => !usedA.has(i));
  const restB = b.map((_, j) => j).filter((j) => !pairOfB.has(j));
  const same = (i, j) => a[i].cell_type === b[j].cell_type && normalizeSource(a[i].source) === normalizeSource(b[j].source);
  for (const [x, y] of lcsPairs(restA, restB, same)) {
    pairOfB.set(y, x);
    usedA.add(x);
  }
  const rows = [];
  const pushRemovedBefore = (limit) => {
    for (let i = 0; i < a.length && i < limit; i++) {
      if (!usedA.has(i)) {
        usedA.add(i);
        rows.push({ status: "removed", original: a[i], student: null, originalIndex: i, studentIndex: null });
      }
    }
  };
  b.forEach((c, j) => {
    const i = pairOfB.get(j);
    if (i === undefined) {
      rows.push({ status: "added", original: null, student: c, originalIndex: null, studentIndex: j });
      return;
    }
    pushRemovedBefore(i);
    const status = a[i].cell_type === c.cell_type && normalizeSource(a[i].source) === normalizeSource(c.source)
      ? "same" : "modified";
    rows.push({ status, original: a[i], student: c, originalIndex: i, studentIndex: j });
  });
  pushRemovedBefore(a.length);
  return rows;
}

function lcsPairs(xs, ys, eq) {
  const n = xs.length;
  const m = ys.length;
  const t = Array.from({ length: n + 1 }, () => new Int32Array(m + 1));
  for (let i = n - 1; i >= 0; i--) {
    for (let j = m - 1; j >= 0; j--) {
      t[i][j] = eq(xs[i], ys[j]) ? t[i + 1][j + 1] + 1 : Math.max(t[i + 1][j], t[i][j + 1]);
    }
  }
  const pairs = [];
  for (let i = 0, j = 0; i < n && j < m;) {
    if (eq(xs[i], ys[j])) {
      pairs.push([xs[i], ys[j]]);
      i++;
      j++;
    } else if (t[i + 1][j] >= t[i][j + 1]) i++;
    else j++;
  }
  return pairs;
}

// A line diff: [{op: " "|"-"|"+", text}] ("-" only in the original, "+" only in the student's).
export function lineDiff(before, after) {
  const a = normalizeSource(before).split("\n");
  const b = normalizeSource(after).split("\n");
  const n = a.length;
  const m = b.length;
  const t = Array.from({ length: n + 1 }, () => new Int32Array(m + 1));
  for (let i = n - 1; i >= 0; i--) {
    for (let j = m - 1; j >= 0; j--) t[i][j] = a[i] === b[j] ? t[i + 1][j + 1] + 1 : Math.max(t[i + 1][j], t[i][j + 1]);
  }
  const out = [];
  let i = 0;
  let j = 0;
  while (i < n && j < m) {
    if (a[i] === b[j]) {
      out.push({ op: " ", text: a[i++] });
      j++;
    } else if (t[i + 1][j] >= t[i][j + 1]) out.push({ op: "-", text: a[i++] });
    else out.push({ op: "+", text: b[j++] });
  }
  while (i < n) out.push({ op: "-", text: a[i++] });
  while (j < m) out.push({ op: "+", text: b[j++] });
  return out;
}

// What the lesson view tells the student, from three content hashes: the version the course
// ships now, the student's stored copy (null: none, the student never saved it) and the
// shipped version the copy started from (null: unknown).
//   "pristine"          no copy, or the copy equals the shipped version
//   "stale-unedited"    the course changed and the copy was never edited: safe to update
//   "modified"          the student edited the current version
//   "update-available"  the student edited an older version and the course changed since
export function lessonState({ shipped, stored, base }) {
  if (!stored || stored === shipped) return "pristine";
  if (base && stored === base) return "stale-unedited";
  if (base && base !== shipped) return "update-available";
  if (!base) return "update-available"; // unknown origin: offer the comparison
  return "modified";
}

export function summarizeChanges(rows) {
  const count = (s) => rows.filter((r) => r.status === s).length;
  return { modified: count("modified"), added: count("added"), removed: count("removed") };
}
