// DOM helpers shared by the thin renderers (no framework, no globals).
import { h } from "./vnode.js";

export const SR_ONLY_STYLE =
  "position:absolute;width:1px;height:1px;padding:0;margin:-1px;overflow:hidden;" +
  "clip:rect(0,0,0,0);white-space:nowrap;border:0";

export const FONT = "system-ui, -apple-system, 'Segoe UI', Roboto, sans-serif";

// A screen-reader-only text alternative: a summary paragraph plus an optional data table.
// rows: [[cell, ...], ...]; each cell is a string or { text, testid, value }.
export function srSummary({ testid, summary, caption, header = [], rows = [] }) {
  const cell = (tag, c) =>
    typeof c === "object" && c !== null
      ? h(tag, { "data-testid": c.testid, "data-value": c.value }, c.text)
      : h(tag, {}, String(c));
  return h(
    "div",
    { "data-testid": testid, style: SR_ONLY_STYLE },
    h("p", {}, summary),
    rows.length
      ? h(
          "table",
          {},
          caption ? h("caption", {}, caption) : null,
          header.length ? h("thead", {}, h("tr", {}, header.map((c) => h("th", { scope: "col" }, c)))) : null,
          h("tbody", {}, rows.map((r) => h("tr", {}, r.map((c, i) => cell(i === 0 ? "th" : "td", c))))),
        )
      : null,
  );
}

// Plotly is injected (options.plotly) by the notebook wrapper or tests, or imported lazily so
// pure spec modules never pull it in.
export async function loadPlotly(options = {}) {
  if (options.plotly) return options.plotly;
  const mod = await import("plotly.js-basic-dist-min");
  return mod.default ?? mod;
}

export function docOf(el) {
  return el.ownerDocument ?? globalThis.document;
}

export function emit(el, type, detail) {
  const Ctor = docOf(el)?.defaultView?.CustomEvent ?? globalThis.CustomEvent;
  el.dispatchEvent(new Ctor(type, { detail, bubbles: true, composed: true }));
}
