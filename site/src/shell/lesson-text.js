// Text first: the lesson's text and code, drawn by the lesson page from the notebook it has
// already fetched, while the notebook app and Python load behind it. On a slow link the app's
// scripts and Python's packages take many seconds; the text needs only the lesson's .ipynb.
// It is a reading copy (not editable, not runnable); it goes away once the notebook app has
// drawn the real notebook. The markdown subset is what the lessons use: headings, paragraphs,
// lists, block quotes, fenced code, tables, **bold**, *emphasis*, `code`, links and $math$
// (shown as its TeX source until the notebook renders it). Nothing is parsed as HTML.
//
// lessonTextSpec(notebook) is the pure part (tested in tests/js/shell-lesson-text.test.js);
// showLessonText(container, notebook) draws it.

// ── blocks ──────────────────────────────────────────────────────────────────
const FENCE = /^\s{0,3}(```+|~~~+)/;
const HEADING = /^\s{0,3}(#{1,6})\s+(.*?)\s*#*\s*$/;
const ITEM = /^(\s*)([-*+]|\d{1,9}[.)])\s+(.*)$/;
const QUOTE = /^\s{0,3}>\s?(.*)$/;
const RULE = /^\s{0,3}([-*_])(\s*\1){2,}\s*$/;
const TABLE_ROW = /^\s*\|.*\|\s*$/;
const TABLE_RULE = /^\s*\|?\s*:?-{2,}:?\s*(\|\s*:?-{2,}:?\s*)*\|?\s*$/;

const cellsOf = (line) => line.trim().replace(/^\||\|$/g, "").split("|").map((c) => c.trim());

export function markdownBlocks(source) {
  const lines = String(source).replace(/\r\n?/g, "\n").split("\n");
  const blocks = [];
  let para = [];
  const flush = () => {
    if (para.length) blocks.push({ type: "p", text: para.join(" ") });
    para = [];
  };
  for (let i = 0; i < lines.length; i++) {
    const line = lines[i];
    let m;
    if ((m = FENCE.exec(line))) {
      flush();
      const code = [];
      for (i++; i < lines.length && !lines[i].trim().startsWith(m[1]); i++) code.push(lines[i]);
      blocks.push({ type: "code", text: code.join("\n") });
    } else if (!line.trim()) {
      flush();
    } else if ((m = HEADING.exec(line))) {
      flush();
      blocks.push({ type: "heading", level: m[1].length, text: m[2] });
    } else if (RULE.test(line) && !para.length) {
      blocks.push({ type: "rule" });
    } else if (TABLE_ROW.test(line) && i + 1 < lines.length && TABLE_RULE.test(lines[i + 1])) {
      flush();
      const head = cellsOf(line);
      const rows = [];
      for (i += 2; i < lines.length && TABLE_ROW.test(lines[i]); i++) rows.push(cellsOf(lines[i]));
      i--;
      blocks.push({ type: "table", head, rows });
    } else if ((m = ITEM.exec(line)) && (!para.length || m[1].length === 0)) {
      flush();
      const ordered = /\d/.test(m[2]);
      const items = [m[3]];
      for (i++; i < lines.length; i++) {
        const next = ITEM.exec(lines[i]);
        if (next && /\d/.test(next[2]) === ordered && next[1].length <= m[1].length + 1) items.push(next[3]);
        else if (lines[i].trim() && /^\s+/.test(lines[i])) items[items.length - 1] += ` ${lines[i].trim()}`;
        else if (next) items[items.length - 1] += ` ${lines[i].trim()}`; // a nested item: kept in its parent
        else break;
      }
      i--;
      blocks.push({ type: "list", ordered, items });
    } else if ((m = QUOTE.exec(line))) {
      flush();
      const quoted = [m[1]];
      for (i++; i < lines.length && (m = QUOTE.exec(lines[i])); i++) quoted.push(m[1]);
      i--;
      blocks.push({ type: "quote", blocks: markdownBlocks(quoted.join("\n")) });
    } else {
      para.push(line.trim());
    }
  }
  flush();
  return blocks;
}

// ── inline ──────────────────────────────────────────────────────────────────
// [kind, text] spans: text, code, math, strong, em, link (with href), br
const INLINE = /(`+)([\s\S]*?[^`])\1(?!`)|\$\$([\s\S]+?)\$\$|\$([^\s$](?:[^$]*[^\s$])?)\$|\*\*([\s\S]+?)\*\*|__([\s\S]+?)__|\*([^\s*](?:[\s\S]*?[^\s*])?)\*|\b_([^\s_](?:[\s\S]*?[^\s_])?)_\b|!?\[([^\]]*)\]\(((?:[^()\s]|\([^()\s]*\))*)(?:\s+"[^"]*")?\)|<\/?[A-Za-z][^>]*>/g;

export function inlineSpans(text) {
  const spans = [];
  let last = 0;
  const plain = (s) => {
    if (s) spans.push({ kind: "text", text: s.replace(/\\([\\`*_{}[\]()#+\-.!$|])/g, "$1") });
  };
  for (const m of String(text).matchAll(INLINE)) {
    plain(text.slice(last, m.index));
    last = m.index + m[0].length;
    if (m[2] !== undefined) spans.push({ kind: "code", text: m[2].trim() || m[2] });
    else if (m[3] !== undefined || m[4] !== undefined) spans.push({ kind: "math", text: m[3] ?? m[4] });
    else if (m[5] !== undefined || m[6] !== undefined) spans.push({ kind: "strong", spans: inlineSpans(m[5] ?? m[6]) });
    else if (m[7] !== undefined || m[8] !== undefined) spans.push({ kind: "em", spans: inlineSpans(m[7] ?? m[8]) });
    else if (m[9] !== undefined) {
      const safe = /^(https?:|mailto:|#|\.{0,2}\/|[\w.-]+(\.html|\.ipynb)?(#[\w-]*)?$)/i.test(m[10]) && !/^javascript:/i.test(m[10]);
      if (m[0].startsWith("!")) spans.push({ kind: "text", text: m[9] ? `[image: ${m[9]}]` : "[image]" });
      else spans.push({ kind: "link", href: safe ? m[10] : null, spans: inlineSpans(m[9]) });
    } // an HTML tag: dropped (a reading copy; the notebook renders it)
  }
  plain(text.slice(last));
  return spans;
}

// TeX, as plain text a reader can follow until the notebook typesets it: Greek letters and the
// common operators as their characters, sizing and spacing commands dropped, one-character
// braces unwrapped (`_{t}` -> `_t`). What it does not know stays as written.
const TEX = {
  alpha: "α", beta: "β", gamma: "γ", delta: "δ", Delta: "Δ", epsilon: "ε", varepsilon: "ε", eta: "η", theta: "θ",
  lambda: "λ", mu: "μ", pi: "π", Pi: "Π", rho: "ρ", sigma: "σ", Sigma: "Σ", tau: "τ", phi: "φ", varphi: "φ", nabla: "∇",
  sum: "Σ", prod: "∏", infty: "∞", in: "∈", notin: "∉", le: "≤", leq: "≤", ge: "≥", geq: "≥", ne: "≠", neq: "≠",
  approx: "≈", sim: "~", cdot: "·", times: "×", pm: "±", to: "→", rightarrow: "→", leftarrow: "←", gets: "←",
  mid: "|", vert: "|", lvert: "|", rvert: "|", lVert: "‖", rVert: "‖", Vert: "‖", ldots: "…", dots: "…", cdots: "⋯",
  max: "max", min: "min", arg: "arg", log: "log", exp: "exp", sqrt: "√", partial: "∂", forall: "∀", exists: "∃",
  quad: " ", qquad: "  ", langle: "⟨", rangle: "⟩", lfloor: "⌊", rfloor: "⌋", mathbb: "", mathcal: "", mathbf: "",
  mathrm: "", text: "", operatorname: "", left: "", right: "", big: "", Big: "", bigg: "", Bigg: "", bigl: "", bigr: "",
  Bigl: "", Bigr: "", displaystyle: "",
};

export function plainTex(src) {
  let out = String(src)
    .replace(/\\mathbb\s*\{?E\}?/g, "𝔼")
    .replace(/\\([,;:! ])/g, " ")
    .replace(/\\([A-Za-z]+)/g, (m, name) => (name in TEX ? TEX[name] : m))
    .replace(/\\([{}|_%#$&])/g, "$1");
  for (let k = 0; k < 3; k++) out = out.replace(/\{([^{}]*)\}/g, (m, inner, at, all) => (/[_^]$/.test(all.slice(0, at)) && inner.length > 1 ? `(${inner})` : inner));
  return out.replace(/\s{2,}/g, " ").trim();
}

// ── the notebook ────────────────────────────────────────────────────────────
const sourceOf = (cell) => [].concat(cell.source ?? "").join("");

// [{ kind: "markdown", blocks } | { kind: "code", text }] for the notebook's cells, empty ones left out.
export function lessonTextSpec(notebook) {
  const cells = (notebook && Array.isArray(notebook.cells)) ? notebook.cells : [];
  const out = [];
  for (const cell of cells) {
    const text = sourceOf(cell);
    if (!text.trim()) continue;
    if (cell.cell_type === "markdown") out.push({ kind: "markdown", blocks: markdownBlocks(text) });
    else if (cell.cell_type === "code") out.push({ kind: "code", text: text.replace(/\s+$/, "") });
  }
  return out;
}

// ── drawing ─────────────────────────────────────────────────────────────────
function appendSpans(el, spans) {
  for (const s of spans) {
    if (s.kind === "text") el.append(s.text);
    else if (s.kind === "code") el.append(Object.assign(document.createElement("code"), { textContent: s.text }));
    else if (s.kind === "math") {
      // the TeX source stays available (title) for a reader who wants it
      el.append(Object.assign(document.createElement("span"), { className: "math", textContent: plainTex(s.text), title: s.text }));
    } else if (s.kind === "strong" || s.kind === "em") {
      const child = document.createElement(s.kind);
      appendSpans(child, s.spans);
      el.append(child);
    } else if (s.kind === "link") {
      const a = document.createElement(s.href ? "a" : "span");
      if (s.href) a.href = s.href;
      appendSpans(a, s.spans);
      el.append(a);
    }
  }
  return el;
}

// The notebook's headings sit under the page's own h1 (the lesson's title): # becomes h2.
function drawBlocks(parent, blocks) {
  for (const b of blocks) {
    let el;
    if (b.type === "heading") el = appendSpans(document.createElement(`h${Math.min(6, b.level + 1)}`), inlineSpans(b.text));
    else if (b.type === "p") el = appendSpans(document.createElement("p"), inlineSpans(b.text));
    else if (b.type === "code") {
      el = document.createElement("pre");
      el.append(Object.assign(document.createElement("code"), { textContent: b.text }));
    } else if (b.type === "rule") el = document.createElement("hr");
    else if (b.type === "quote") drawBlocks((el = document.createElement("blockquote")), b.blocks);
    else if (b.type === "list") {
      el = document.createElement(b.ordered ? "ol" : "ul");
      for (const item of b.items) el.append(appendSpans(document.createElement("li"), inlineSpans(item)));
    } else if (b.type === "table") {
      el = document.createElement("table");
      const head = el.createTHead().insertRow();
      for (const c of b.head) head.append(appendSpans(document.createElement("th"), inlineSpans(c)));
      const body = el.createTBody();
      for (const r of b.rows) {
        const row = body.insertRow();
        for (const c of r) appendSpans(row.insertCell(), inlineSpans(c));
      }
    }
    if (el) parent.append(el);
  }
}

// Draw the reading copy of `notebook` into `container` (replacing what was there).
export function showLessonText(container, notebook) {
  const frag = document.createDocumentFragment();
  for (const part of lessonTextSpec(notebook)) {
    if (part.kind === "markdown") {
      const div = document.createElement("div");
      div.className = "lesson-text-md";
      drawBlocks(div, part.blocks);
      frag.append(div);
    } else {
      const pre = document.createElement("pre");
      pre.className = "lesson-text-code";
      pre.setAttribute("aria-label", "Code cell (it runs once Python is ready)");
      pre.append(Object.assign(document.createElement("code"), { textContent: part.text }));
      frag.append(pre);
    }
  }
  container.replaceChildren(frag);
}
