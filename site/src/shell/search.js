// Search over lessons: title, section and (when the build provides search-index.json,
// {"schema":"rlf.search/1"}) each lesson's text. Pure; every query term must match the
// start of a word somewhere in the lesson, and title/section matches rank first.

export const SEARCH_SCHEMA = "rlf.search/1";

export function tokens(text) {
  return String(text || "")
    .normalize("NFKD")
    .replace(/[\u0300-\u036f]/g, "")
    .toLowerCase()
    .split(/[^a-z0-9.]+/)
    .map((t) => t.replace(/^\.+|\.+$/g, ""))
    .filter(Boolean);
}

// `texts` maps lesson id -> {headings: [...], text: "..."} (the build's search index).
export function buildIndex(lessons, texts = {}) {
  return lessons.map((l, order) => {
    const extra = texts[l.id] || {};
    return {
      id: l.id,
      order,
      title: new Set([...tokens(l.title), ...tokens((extra.headings || []).join(" "))]),
      section: String(l.section || "").toLowerCase(),
      text: new Set(tokens(extra.text)),
    };
  });
}

export function parseSearchIndex(data) {
  if (!data || data.schema !== SEARCH_SCHEMA || typeof data.lessons !== "object") return {};
  return data.lessons;
}

const prefixHit = (set, term) => {
  if (set.has(term)) return 2;
  for (const t of set) if (t.startsWith(term)) return 1;
  return 0;
};

// Returns the ids of matching lessons, best first (course order breaks ties).
// An empty query matches everything in course order.
export function searchLessons(index, query) {
  const terms = tokens(query);
  if (!terms.length) return index.map((e) => e.id);
  const hits = [];
  for (const e of index) {
    let score = 0;
    let all = true;
    for (const term of terms) {
      const s = (e.section === term || (e.section.startsWith(term) && /^\d/.test(term)) ? 6 : 0)
        + 3 * prefixHit(e.title, term) + prefixHit(e.text, term);
      if (!s) {
        all = false;
        break;
      }
      score += s;
    }
    if (all) hits.push({ id: e.id, score, order: e.order });
  }
  return hits.sort((a, b) => b.score - a.score || a.order - b.order).map((h) => h.id);
}
