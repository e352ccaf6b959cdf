// Thin renderer for bandit arms: Plotly charts + keyboard-operable pull buttons.
// Emits a bubbling CustomEvent "pull" with detail { arm } on el when a student pulls an arm
// (button click, Enter or Space on the focused button, or a click on a bar).
import { armTicks, buildBanditSpec } from "./bandit-arms-spec.js";
import { chartHeading, docOf, emit, fitPlotToBox, FONT, loadPlotly } from "../shared/dom.js";
import { toDom } from "../shared/vnode.js";

const isArmPanel = (panel) => panel.id === "arms" || panel.id === "counts";

// The panel's layout with the arm labels broken into lines when its box is too narrow for them.
function withArmAngle(panel, div) {
  if (!isArmPanel(panel)) return panel.layout;
  const w = div.getBoundingClientRect?.().width ?? 0;
  if (!w) return panel.layout;
  return { ...panel.layout, xaxis: { ...panel.layout.xaxis, ...armTicks(w, panel.data[0].x ?? []) } };
}

// -> Promise<{ element, spec, update(payload), destroy() }>
export async function renderBanditArms(el, payload, options = {}) {
  const doc = docOf(el);
  const Plotly = await loadPlotly(options);
  let spec = buildBanditSpec(payload);
  const root = doc.createElement("div");
  root.setAttribute("data-testid", "bandit-arms");
  root.setAttribute("class", "rlf-viz rlf-bandit-arms");
  root.setAttribute("style", `font-family:${FONT}`);
  const heading = doc.createElement("p");
  heading.setAttribute("data-testid", "bandit-title");
  heading.setAttribute("style", "font-weight:bold;margin:4px 0");
  const buttons = doc.createElement("div");
  buttons.setAttribute("role", "group");
  buttons.setAttribute("aria-label", "Pull an arm");
  buttons.setAttribute("data-testid", "bandit-pull-buttons");
  const charts = doc.createElement("div");
  charts.setAttribute("style", "display:flex;flex-wrap:wrap;gap:8px 16px");
  const text = doc.createElement("div");
  root.append(heading, buttons, charts, text);
  el.appendChild(root);

  const pull = (arm) => emit(el, "pull", { arm });
  const divs = new Map(); // panel id -> { box, div, heading, stop }

  async function draw() {
    heading.textContent = `${payload.title} (t = ${payload.t})`;
    buttons.replaceChildren();
    for (const b of spec.buttons) {
      const btn = doc.createElement("button");
      btn.setAttribute("type", "button");
      btn.setAttribute("data-testid", b.testid);
      btn.setAttribute("data-arm", String(b.arm));
      btn.setAttribute("aria-label", b.ariaLabel);
      btn.textContent = b.label;
      // <button> turns Enter/Space into click natively; keydown covers non-button hosts.
      btn.addEventListener("click", () => pull(b.arm));
      buttons.appendChild(btn);
    }
    if (!spec.buttons.length) buttons.setAttribute("hidden", "");
    else buttons.removeAttribute("hidden");
    const seen = new Set();
    // Lay every panel's box out first, then draw: a chart drawn before its siblings existed
    // took the whole row's width and was clipped when the row filled up.
    const fresh = [];
    for (const panel of spec.panels) {
      seen.add(panel.id);
      let entry = divs.get(panel.id);
      if (!entry) {
        const box = doc.createElement("figure");
        box.setAttribute("class", "rlf-viz-panel");
        box.setAttribute("style", "flex:1 1 340px;min-width:0;max-width:100%;margin:0");
        const heading = chartHeading(doc, panel.title, `bandit-panel-title-${panel.id}`);
        const div = doc.createElement("div");
        div.setAttribute("data-testid", `bandit-panel-${panel.id}`);
        div.setAttribute("role", "img");
        div.setAttribute("style", "width:100%");
        box.append(heading, div);
        charts.appendChild(box);
        entry = { box, div, heading, stop: null };
        divs.set(panel.id, entry);
        fresh.push(panel.id);
      }
      entry.heading.textContent = panel.title;
      entry.div.setAttribute("aria-label", panel.title);
    }
    for (const [id, entry] of divs) {
      if (!seen.has(id)) {
        entry.stop?.();
        Plotly.purge?.(entry.div);
        entry.box.remove();
        divs.delete(id);
      }
    }
    for (const panel of spec.panels) {
      const entry = divs.get(panel.id);
      const div = entry.div;
      const layout = withArmAngle(panel, div);
      if (fresh.includes(panel.id)) {
        await Plotly.newPlot(div, panel.data, layout, panel.config);
        entry.stop = fitPlotToBox(Plotly, div, (w) => {
          if (!isArmPanel(panel)) return null;
          const t = armTicks(w, panel.data[0].x ?? []);
          if (JSON.stringify(div.layout?.xaxis?.ticktext) === JSON.stringify(t.ticktext)) return null;
          return { "xaxis.ticktext": t.ticktext };
        });
        if ((panel.id === "arms" || panel.id === "counts") && div.on) {
          div.on("plotly_click", (ev) => {
            const pt = ev?.points?.[0];
            if (spec.buttons.length && pt && Number.isInteger(pt.customdata)) pull(pt.customdata);
          });
        }
      } else {
        await Plotly.react(div, panel.data, layout, panel.config);
      }
    }
    text.replaceChildren(toDom(spec.text, doc));
    root.setAttribute("data-t", String(payload.t));
  }
  await draw();
  return {
    element: root,
    get spec() {
      return spec;
    },
    async update(next) {
      spec = buildBanditSpec(next);
      payload = next;
      await draw();
    },
    destroy() {
      for (const { div, stop } of divs.values()) {
        stop?.();
        Plotly.purge?.(div);
      }
      root.remove();
    },
  };
}
