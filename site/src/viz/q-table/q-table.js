// Thin DOM renderer for the Q-table heatmap. All numbers/layout come from buildQTableSpec.
import { buildQTableSpec, nextCell } from "./q-table-spec.js";
import { docOf, FONT } from "../shared/dom.js";
import { toDom } from "../shared/vnode.js";

function cellOf(target, root) {
  for (let n = target; n && n !== root; n = n.parentNode) {
    if (n.getAttribute && n.getAttribute("data-state") !== null && n.getAttribute("role") === "gridcell") return n;
  }
  return null;
}

// render(el, payload, options) -> { element, update(payload), setView(view), destroy() }
// options: { view: "values" | "diff", cellSize, legend, selected, onSelect(state) }
// With onSelect, a click on a cell, or Enter / Space on the focused one, selects it; the
// selected cell (options.selected) is marked with aria-selected and a thick outline.
export function renderQTable(el, payload, options = {}) {
  const doc = docOf(el);
  let opts = { ...options };
  let spec;
  let svgEl;
  let current = payload;
  let active = 0;

  const root = doc.createElement("div");
  root.setAttribute("data-testid", "q-table");
  root.setAttribute("class", "rlf-viz rlf-q-table");
  root.setAttribute("style", `position:relative;display:inline-block;max-width:100%;font-family:${FONT}`);
  const toolbar = doc.createElement("div");
  const toggle = doc.createElement("button");
  toggle.setAttribute("type", "button");
  toggle.setAttribute("data-testid", "q-table-view-toggle");
  toolbar.appendChild(toggle);
  const figure = doc.createElement("div");
  const tooltip = doc.createElement("div");
  tooltip.setAttribute("role", "tooltip");
  tooltip.setAttribute("data-testid", "q-table-tooltip");
  tooltip.setAttribute("id", `rlf-q-tip-${Math.random().toString(36).slice(2, 9)}`);
  tooltip.setAttribute("hidden", "");
  const tipStyle =
    "position:absolute;z-index:10;pointer-events:none;background:#fff;color:#111;border:1px solid #333;" +
    "border-radius:4px;padding:4px 6px;font-size:12px;line-height:1.35;white-space:pre;box-shadow:0 1px 4px rgba(0,0,0,.3)";
  tooltip.setAttribute("style", tipStyle);
  const text = doc.createElement("div");
  root.append(toolbar, figure, tooltip, text);
  el.appendChild(root);

  function showTip(cellEl) {
    const s = Number(cellEl.getAttribute("data-state"));
    const cell = spec.cells[s];
    tooltip.textContent = cell.tooltip.join("\n");
    // the SVG may be drawn smaller than its viewBox (narrow screens): scale the position too
    const drawn = svgEl?.getBoundingClientRect?.().width;
    const k = drawn && spec.width ? drawn / spec.width : 1;
    const size = (opts.cellSize ?? 72) * k;
    const top = (toolbar.offsetHeight || 0) + 28 * k + cell.row * size + size / 2;
    tooltip.setAttribute("style", `${tipStyle};left:${(cell.col + 1) * size - 8}px;top:${top}px`);
    tooltip.removeAttribute("hidden");
    // right of the cell if it fits in the box, else left of it: never past the box's right edge
    // (on a 390 px phone the tip of a right-hand cell ran off the screen)
    const tipWidth = tooltip.offsetWidth || 0;
    const boxWidth = root.clientWidth || 0;
    if (tipWidth && boxWidth && (cell.col + 1) * size - 8 + tipWidth > boxWidth) {
      const left = Math.max(0, Math.min(boxWidth - tipWidth, cell.col * size + 8 - tipWidth));
      tooltip.setAttribute("style", `${tipStyle};left:${left}px;top:${top}px`);
    }
    cellEl.setAttribute("aria-describedby", tooltip.getAttribute("id"));
  }
  function hideTip() {
    tooltip.setAttribute("hidden", "");
  }
  function focusCell(s) {
    const cellsEls = svgEl.querySelectorAll ? svgEl.querySelectorAll("[role=gridcell]") : [];
    for (const c of cellsEls) c.setAttribute("tabindex", Number(c.getAttribute("data-state")) === s ? "0" : "-1");
    active = s;
    const target = [...cellsEls].find((c) => Number(c.getAttribute("data-state")) === s);
    // a redraw gives the focus back without scrolling the page to the grid
    if (target && target.focus) target.focus({ preventScroll: true });
  }

  const onFocus = (e) => {
    const c = cellOf(e.target, svgEl);
    if (c) {
      active = Number(c.getAttribute("data-state"));
      showTip(c);
    }
  };
  const onOver = (e) => {
    const c = cellOf(e.target, svgEl);
    if (c) showTip(c);
  };
  const onClick = (e) => {
    const c = cellOf(e.target, svgEl);
    if (c && opts.onSelect) opts.onSelect(Number(c.getAttribute("data-state")));
  };
  const onKey = (e) => {
    if (e.key === "Escape") return hideTip();
    if ((e.key === "Enter" || e.key === " ") && opts.onSelect) {
      e.preventDefault?.();
      return opts.onSelect(active);
    }
    const next = nextCell(active, e.key, current.shape);
    if (next !== null) {
      e.preventDefault?.();
      focusCell(next);
    }
  };

  function draw() {
    // a redraw replaces the SVG: a keyboard user keeps their place (the active cell keeps focus)
    const hadFocus = Boolean(svgEl?.contains?.(doc.activeElement));
    spec = buildQTableSpec(current, opts);
    svgEl = toDom(spec.svg, doc);
    // Scales down with its box (the viewBox keeps the aspect); never wider than it.
    svgEl.setAttribute("style", "overflow:visible;display:block;max-width:100%;height:auto");
    svgEl.addEventListener("focusin", onFocus);
    svgEl.addEventListener("mouseover", onOver);
    svgEl.addEventListener("focusout", hideTip);
    svgEl.addEventListener("mouseleave", hideTip);
    svgEl.addEventListener("keydown", onKey);
    svgEl.addEventListener("click", onClick);
    figure.replaceChildren(svgEl);
    text.replaceChildren(toDom(spec.text, doc));
    root.setAttribute("data-view", spec.view);
    if (current.reference) {
      toggle.removeAttribute("hidden");
      toggle.setAttribute("aria-pressed", spec.view === "diff" ? "true" : "false");
      toggle.textContent = "Show difference to reference Q";
    } else {
      toggle.setAttribute("hidden", "");
    }
    for (const c of svgEl.querySelectorAll?.("[role=gridcell]") ?? []) {
      // In a notebook, JupyterLab's command-mode shortcuts (ArrowRight, Enter, ...) match any
      // focused element; this attribute on the focused cell itself lets the grid keep its keys.
      c.setAttribute("data-lm-suppress-shortcuts", "true");
      const on = Number(c.getAttribute("data-state")) === opts.selected;
      if (opts.onSelect) c.setAttribute("aria-selected", on ? "true" : "false");
      if (on) {
        // a two-tone ring (black outside, white inside): visible on every colour of the scale
        const rect = c.querySelector?.("rect");
        rect?.setAttribute("stroke", "#000000");
        rect?.setAttribute("stroke-width", "5");
        rect?.removeAttribute("stroke-dasharray");
        if (rect) {
          const x = Number(rect.getAttribute("x")), y = Number(rect.getAttribute("y"));
          const w = Number(rect.getAttribute("width")), h = Number(rect.getAttribute("height"));
          const ring = doc.createElementNS("http://www.w3.org/2000/svg", "rect");
          for (const [k, v] of Object.entries({ x: x + 4, y: y + 4, width: w - 8, height: h - 8, fill: "none", stroke: "#FFFFFF", "stroke-width": 2, "data-testid": `q-cell-ring-${c.getAttribute("data-state")}` })) ring.setAttribute(k, String(v));
          rect.after ? rect.after(ring) : c.appendChild(ring);
        }
      }
    }
    if (active !== 0 && active < spec.cells.length) {
      for (const c of svgEl.querySelectorAll?.("[role=gridcell]") ?? []) {
        c.setAttribute("tabindex", Number(c.getAttribute("data-state")) === active ? "0" : "-1");
      }
    }
    hideTip();
    if (hadFocus && active < spec.cells.length) focusCell(active);
  }
  toggle.addEventListener("click", () => {
    opts = { ...opts, view: spec.view === "diff" ? "values" : "diff" };
    draw();
  });
  draw();

  return {
    element: root,
    get spec() {
      return spec;
    },
    update(next, nextOptions = {}) {
      buildQTableSpec(next, { ...opts, ...nextOptions }); // validate before replacing anything
      current = next;
      opts = { ...opts, ...nextOptions };
      draw();
    },
    setView(view) {
      opts = { ...opts, view };
      draw();
    },
    destroy() {
      root.remove();
    },
  };
}
