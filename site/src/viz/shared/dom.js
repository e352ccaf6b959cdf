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

// A chart heading in HTML, above the Plotly chart: it wraps at any width and can never sit
// under a Plotly legend (Plotly's own title is fixed-size and was cut or covered).
export function chartHeading(doc, text, testid) {
  const el = doc.createElement("p");
  el.setAttribute("class", "rlf-viz-chart-title");
  if (testid) el.setAttribute("data-testid", testid);
  el.setAttribute("style", "font-weight:600;font-size:14px;margin:4px 0 0;line-height:1.3");
  el.textContent = text;
  return el;
}

// Keep a Plotly chart as wide as its box: Plotly's `responsive` only follows window resizes,
// so a chart drawn before its flex siblings existed kept the old width and was clipped.
// Returns a function that stops watching.
// relayoutFor(width) may return a Plotly relayout update for the new width (or null).
export function fitPlotToBox(Plotly, div, relayoutFor = () => null) {
  const win = div.ownerDocument?.defaultView ?? globalThis;
  const RO = win.ResizeObserver;
  const resize = Plotly?.Plots?.resize;
  if (!RO || !resize) return () => {};
  let last = -1;
  let frame = null;
  const ro = new RO((entries) => {
    const w = Math.round(entries[0]?.contentRect?.width ?? 0);
    if (!w || w === last) return;
    last = w;
    if (frame !== null) win.cancelAnimationFrame?.(frame);
    frame = (win.requestAnimationFrame ?? ((f) => f()))(() => {
      frame = null;
      if (div.isConnected === false) return;
      const update = relayoutFor(w);
      const done = resize(div);
      if (update && Plotly.relayout) Promise.resolve(done).then(() => Plotly.relayout(div, update));
    });
  });
  ro.observe(div);
  return () => ro.disconnect();
}
