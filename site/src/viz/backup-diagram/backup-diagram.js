// Thin DOM renderers for backup diagrams and value-iteration sweeps.
import { buildBackupDiagramSpec, buildValueIterationSweepSpec, MODES } from "./backup-diagram-spec.js";
import { chartHeading, docOf, emit, FONT } from "../shared/dom.js";
import { toDom } from "../shared/vnode.js";

const MODE_LABELS = { expectation: "Expectation (Σ over actions)", optimality: "Optimality (max over actions)" };

function button(doc, text, testid, attrs = {}) {
  const b = doc.createElement("button");
  b.setAttribute("type", "button");
  b.setAttribute("data-testid", testid);
  for (const [k, v] of Object.entries(attrs)) b.setAttribute(k, v);
  b.textContent = text;
  return b;
}

// A pair of toggle buttons for expectation vs optimality; calls onChange(mode).
function modeToggle(doc, onChange) {
  const group = doc.createElement("div");
  group.setAttribute("role", "group");
  group.setAttribute("aria-label", "Backup type");
  group.setAttribute("data-testid", "backup-mode-toggle");
  const buttons = MODES.map((m) => {
    const b = button(doc, MODE_LABELS[m], `backup-mode-${m}`, { "data-mode": m });
    b.addEventListener("click", () => onChange(m));
    group.appendChild(b);
    return b;
  });
  return {
    element: group,
    set(mode) {
      for (const b of buttons) b.setAttribute("aria-pressed", b.getAttribute("data-mode") === mode ? "true" : "false");
    },
  };
}

function hoverTerms(arith, figure) {
  // Hovering or focusing a term highlights its edge (and vice versa via data-edge).
  const find = (id) => figure.querySelector?.(`[data-edge="${id}"]`);
  const on = (e) => {
    const id = e.target?.getAttribute?.("data-edge");
    const g = id && find(id);
    if (g) g.setAttribute("data-hover", "true");
  };
  const off = (e) => {
    const id = e.target?.getAttribute?.("data-edge");
    const g = id && find(id);
    if (g) g.removeAttribute("data-hover");
  };
  arith.addEventListener("mouseover", on);
  arith.addEventListener("mouseout", off);
}

// render(el, payload, options) -> { element, spec, setMode(mode), update(payload), destroy() }
// A box in which a wide diagram scrolls sideways; focusable, so a keyboard can scroll it too
// (axe: scrollable-region-focusable).
function scrollBox(doc) {
  const box = doc.createElement("div");
  box.setAttribute("class", "rlf-viz-scroll");
  box.setAttribute("style", "overflow-x:auto;max-width:100%");
  box.setAttribute("tabindex", "0");
  box.setAttribute("role", "group");
  box.setAttribute("aria-label", "Backup diagram (scrolls sideways when wider than the screen)");
  return box;
}

// Emits "rlf-viz-mode" (detail {mode}) on el when the student flips the toggle.
export function renderBackupDiagram(el, payload, options = {}) {
  const doc = docOf(el);
  let current = payload;
  let mode = options.mode ?? payload.mode;
  let spec;
  const root = doc.createElement("div");
  root.setAttribute("data-testid", "backup-diagram");
  root.setAttribute("class", "rlf-viz rlf-backup-diagram");
  root.setAttribute("style", `font-family:${FONT}`);
  const toggle = modeToggle(doc, (m) => {
    mode = m;
    draw();
    emit(el, "rlf-viz-mode", { mode: m });
  });
  const heading = chartHeading(doc, "", "backup-title");
  heading.setAttribute("aria-hidden", "true"); // the SVG's accessible name carries it
  // A wide tree scrolls sideways inside its own box on a phone (shrunk to fit, its labels
  // would be unreadable); the page itself never scrolls sideways.
  const figure = scrollBox(doc);
  const arith = doc.createElement("div");
  arith.setAttribute("aria-live", "polite");
  const text = doc.createElement("div");
  root.append(toggle.element, heading, figure, arith, text);
  el.appendChild(root);
  hoverTerms(arith, figure);

  function draw() {
    spec = buildBackupDiagramSpec(current, { ...options, mode });
    heading.textContent = spec.title;
    figure.replaceChildren(toDom(spec.svg, doc));
    arith.replaceChildren(toDom(spec.arithmetic, doc));
    text.replaceChildren(toDom(spec.text, doc));
    root.setAttribute("data-mode", spec.mode);
    toggle.set(spec.mode);
  }
  draw();
  return {
    element: root,
    get spec() {
      return spec;
    },
    setMode(m) {
      mode = m;
      draw();
    },
    update(next) {
      buildBackupDiagramSpec(next, { ...options, mode });
      current = next;
      draw();
    },
    destroy() {
      root.remove();
    },
  };
}

// Step through a value-iteration sweep: Prev/Next buttons, a slider, and the per-state backup.
// -> { element, spec, goTo(step), setMode(mode), update(payload), destroy() }
// Emits "rlf-viz-step" (detail {step, state}) on el.
export function renderValueIterationSweep(el, payload, options = {}) {
  const doc = docOf(el);
  let current = payload;
  let step = options.step ?? 0;
  let mode = options.mode ?? "optimality";
  let spec;
  const root = doc.createElement("div");
  root.setAttribute("data-testid", "value-iteration-sweep");
  root.setAttribute("class", "rlf-viz rlf-sweep");
  root.setAttribute("style", `font-family:${FONT}`);
  const title = doc.createElement("h3");
  title.setAttribute("style", "margin:4px 0;font-size:15px");
  const controls = doc.createElement("div");
  controls.setAttribute("role", "group");
  controls.setAttribute("aria-label", "Sweep steps");
  const prev = button(doc, "◀ Previous backup", "sweep-prev");
  const next = button(doc, "Next backup ▶", "sweep-next");
  const slider = doc.createElement("input");
  slider.setAttribute("type", "range");
  slider.setAttribute("min", "0");
  slider.setAttribute("data-testid", "sweep-slider");
  slider.setAttribute("aria-label", "Backup number");
  const status = doc.createElement("span");
  status.setAttribute("aria-live", "polite");
  status.setAttribute("data-testid", "sweep-status");
  controls.append(prev, slider, next, status);
  const toggle = modeToggle(doc, (m) => {
    mode = m;
    draw();
  });
  const body = doc.createElement("div");
  body.setAttribute("style", "display:flex;flex-wrap:wrap;gap:16px;align-items:flex-start");
  const gridBox = doc.createElement("div");
  gridBox.setAttribute("style", "max-width:100%");
  const backupBox = doc.createElement("div");
  backupBox.setAttribute("style", "flex:1 1 320px;min-width:0;max-width:100%");
  body.append(gridBox, backupBox);
  const text = doc.createElement("div");
  root.append(title, controls, toggle.element, body, text);
  el.appendChild(root);

  function draw() {
    spec = buildValueIterationSweepSpec(current, { ...options, step, mode });
    step = spec.step;
    title.textContent = current.title;
    slider.setAttribute("max", String(Math.max(0, spec.nSteps - 1)));
    slider.value = String(step);
    slider.setAttribute("value", String(step));
    slider.setAttribute("aria-valuetext", spec.label);
    status.textContent = spec.label;
    status.setAttribute("data-step", String(step));
    if (step <= 0) prev.setAttribute("disabled", "");
    else prev.removeAttribute("disabled");
    if (step >= spec.nSteps - 1) next.setAttribute("disabled", "");
    else next.removeAttribute("disabled");
    gridBox.replaceChildren(toDom(spec.grid, doc));
    if (spec.backup) {
      const fig = doc.createElement("div");
      fig.setAttribute("data-testid", "backup-diagram");
      fig.setAttribute("data-mode", spec.backup.mode);
      const scroller = scrollBox(doc);
      scroller.append(toDom(spec.backup.svg, doc));
      const heading = chartHeading(doc, spec.backup.title, "backup-title");
      heading.setAttribute("aria-hidden", "true");
      fig.append(heading, scroller, toDom(spec.backup.arithmetic, doc));
      backupBox.replaceChildren(fig);
      toggle.set(spec.backup.mode);
    } else backupBox.replaceChildren();
    text.replaceChildren(toDom(spec.text, doc));
  }
  const goTo = (s) => {
    step = s;
    draw();
    emit(el, "rlf-viz-step", { step: spec.step, state: spec.state });
  };
  prev.addEventListener("click", () => goTo(step - 1));
  next.addEventListener("click", () => goTo(step + 1));
  slider.addEventListener("input", () => goTo(Number(slider.value)));
  draw();
  return {
    element: root,
    get spec() {
      return spec;
    },
    goTo,
    setMode(m) {
      mode = m;
      draw();
    },
    update(nextPayload) {
      buildValueIterationSweepSpec(nextPayload, { ...options, step, mode });
      current = nextPayload;
      draw();
    },
    destroy() {
      root.remove();
    },
  };
}
