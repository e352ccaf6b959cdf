// Thin renderer for bandit arms: Plotly charts + keyboard-operable pull buttons.
// Emits a bubbling CustomEvent "pull" with detail { arm } on el when a student pulls an arm
// (button click, Enter or Space on the focused button, or a click on a bar).
import { buildBanditSpec } from "./bandit-arms-spec.js";
import { docOf, emit, FONT, loadPlotly } from "../shared/dom.js";
import { toDom } from "../shared/vnode.js";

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
  charts.setAttribute("style", "display:flex;flex-wrap:wrap;gap:8px");
  const text = doc.createElement("div");
  root.append(heading, buttons, charts, text);
  el.appendChild(root);

  const pull = (arm) => emit(el, "pull", { arm });
  const divs = new Map();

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
    for (const panel of spec.panels) {
      seen.add(panel.id);
      let div = divs.get(panel.id);
      if (!div) {
        div = doc.createElement("div");
        div.setAttribute("data-testid", `bandit-panel-${panel.id}`);
        div.setAttribute("role", "img");
        div.setAttribute("style", "flex:1 1 360px;min-width:300px");
        charts.appendChild(div);
        divs.set(panel.id, div);
        await Plotly.newPlot(div, panel.data, panel.layout, panel.config);
        if ((panel.id === "arms" || panel.id === "counts") && div.on) {
          div.on("plotly_click", (ev) => {
            const pt = ev?.points?.[0];
            if (spec.buttons.length && pt && Number.isInteger(pt.customdata)) pull(pt.customdata);
          });
        }
      } else {
        await Plotly.react(div, panel.data, panel.layout, panel.config);
      }
      div.setAttribute("aria-label", panel.title);
    }
    for (const [id, div] of divs) {
      if (!seen.has(id)) {
        Plotly.purge?.(div);
        div.remove();
        divs.delete(id);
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
      for (const div of divs.values()) Plotly.purge?.(div);
      root.remove();
    },
  };
}
