// A tiny virtual-node format so SVG/HTML spec builders stay pure and snapshot-testable:
// { tag, attrs, children } where children are vnodes or strings. toDom() turns a spec into
// real DOM nodes; toMarkup() into deterministic markup text (sorted attributes).

export const SVG_NS = "http://www.w3.org/2000/svg";

export function h(tag, attrs = {}, ...children) {
  const flat = children.flat(Infinity).filter((c) => c !== null && c !== undefined && c !== false);
  const clean = {};
  for (const [k, v] of Object.entries(attrs ?? {})) {
    if (v !== null && v !== undefined && v !== false) clean[k] = v === true ? "" : String(v);
  }
  return { tag, attrs: clean, children: flat.map((c) => (typeof c === "object" ? c : String(c))) };
}

const SVG_TAGS = new Set([
  "svg", "g", "rect", "circle", "line", "path", "polygon", "polyline", "text", "tspan", "title",
  "desc", "defs", "marker", "use", "ellipse", "pattern",
]);

export function toDom(node, doc, inSvg = false) {
  if (typeof node === "string") return doc.createTextNode(node);
  const svg = inSvg || node.tag === "svg";
  const el = svg && SVG_TAGS.has(node.tag) ? doc.createElementNS(SVG_NS, node.tag) : doc.createElement(node.tag);
  for (const [k, v] of Object.entries(node.attrs)) el.setAttribute(k, v);
  for (const c of node.children) el.appendChild(toDom(c, doc, svg && node.tag !== "foreignObject"));
  return el;
}

function esc(s) {
  return s.replace(/&/g, "&amp;").replace(/</g, "&lt;").replace(/>/g, "&gt;").replace(/"/g, "&quot;");
}

export function toMarkup(node, indent = "") {
  if (typeof node === "string") return indent + esc(node);
  const attrs = Object.keys(node.attrs)
    .sort()
    .map((k) => ` ${k}="${esc(node.attrs[k])}"`)
    .join("");
  if (!node.children.length) return `${indent}<${node.tag}${attrs}/>`;
  if (node.children.every((c) => typeof c === "string")) {
    return `${indent}<${node.tag}${attrs}>${node.children.map(esc).join("")}</${node.tag}>`;
  }
  const inner = node.children.map((c) => toMarkup(c, `${indent}  `)).join("\n");
  return `${indent}<${node.tag}${attrs}>\n${inner}\n${indent}</${node.tag}>`;
}

// Depth-first search helpers for tests and renderers.
export function findAll(node, pred, out = []) {
  if (typeof node === "string") return out;
  if (pred(node)) out.push(node);
  for (const c of node.children) findAll(c, pred, out);
  return out;
}

export function byTestId(node, id) {
  return findAll(node, (n) => n.attrs["data-testid"] === id)[0] ?? null;
}

export function textOf(node) {
  if (typeof node === "string") return node;
  return node.children.map(textOf).join("");
}
