// A keyboard-operable grid of native buttons (ARIA grid, roving tabindex), used by the
// GridWorld editor and the backup explorer's state picker. Arrow keys / Home / End move,
// Enter or Space (native button activation) activates the focused cell.
import { moveFocus } from "./grid-edit.js";
import { SR_ONLY_STYLE } from "../viz/shared/dom.js";
import { textColorOn } from "../viz/shared/palette.js";

// The grid's look, added once per document: the playground pages and the notebook widgets
// (rlf.viz.BackupWidget, where no page stylesheet exists) draw it the same.
export const CELL_GRID_CSS = `
.cell-grid { display: inline-grid; gap: 2px; background: #777; padding: 2px; border-radius: 4px; }
.cell-grid button { width: 52px; height: 52px; margin: 0; padding: 0; border-radius: 2px; border: 1px solid #fff; font: inherit; font-weight: 700; font-size: 1rem; line-height: 1.05; cursor: pointer; }
.cell-grid button small { display: block; font-weight: 400; font-size: 0.72rem; }
.cell-grid button[aria-pressed="true"] { outline: 4px solid #1a1a1a; outline-offset: -6px; box-shadow: inset 0 0 0 7px #fff; }
.cell-grid button:focus-visible { outline: 3px solid #e69f00; outline-offset: -3px; }
`;

function addStyle(doc) {
  if (doc.getElementById("rlf-cell-grid-css")) return;
  const style = doc.createElement("style");
  style.id = "rlf-cell-grid-css";
  style.textContent = CELL_GRID_CSS;
  doc.head.appendChild(style);
}

// cell(r, c) -> { text, sub, label | sr, fill, selected, data }
export function createCellGrid(container, { label, testid = "cell", onActivate }) {
  const document = container.ownerDocument;
  addStyle(document);
  const grid = document.createElement("div");
  grid.setAttribute("role", "grid");
  grid.setAttribute("aria-label", label);
  grid.className = "cell-grid";
  container.replaceChildren(grid);
  let rows = 0;
  let cols = 0;
  let focus = [0, 0];
  let buttons = [];

  const btn = (r, c) => buttons[r]?.[c];
  function setFocus(r, c, move = true) {
    btn(focus[0], focus[1])?.setAttribute("tabindex", "-1");
    focus = [r, c];
    const b = btn(r, c);
    if (!b) return;
    b.setAttribute("tabindex", "0");
    if (move) b.focus();
  }
  grid.addEventListener("keydown", (e) => {
    const next = moveFocus(focus[0], focus[1], e.key, rows, cols, e.ctrlKey);
    if (next) {
      e.preventDefault();
      setFocus(next[0], next[1]);
    }
  });

  function render(nRows, nCols, cell) {
    const hadFocus = grid.contains(document.activeElement);
    rows = nRows;
    cols = nCols;
    if (focus[0] >= rows || focus[1] >= cols) focus = [0, 0];
    grid.style.gridTemplateColumns = `repeat(${cols}, auto)`;
    grid.replaceChildren();
    buttons = [];
    for (let r = 0; r < rows; r++) {
      const row = document.createElement("div");
      row.setAttribute("role", "row");
      row.style.display = "contents";
      const line = [];
      for (let c = 0; c < cols; c++) {
        const spec = cell(r, c);
        const gc = document.createElement("div");
        gc.setAttribute("role", "gridcell");
        gc.style.display = "contents";
        const b = document.createElement("button");
        b.type = "button";
        b.setAttribute("tabindex", r === focus[0] && c === focus[1] ? "0" : "-1");
        // in a notebook (rlf.viz.BackupWidget) the grid keeps its arrows and Enter: JupyterLab's
        // command-mode shortcuts skip a focused element with this attribute
        b.setAttribute("data-lm-suppress-shortcuts", "true");
        // Either a full aria-label, or the visible text plus screen-reader-only words (so the
        // accessible name always contains what is visible: WCAG 2.5.3 label in name).
        if (spec.label) b.setAttribute("aria-label", spec.label);
        b.setAttribute("data-testid", `${testid}-${r * cols + c}`);
        b.setAttribute("data-row", String(r));
        b.setAttribute("data-col", String(c));
        if (spec.selected !== undefined) b.setAttribute("aria-pressed", spec.selected ? "true" : "false");
        if (spec.data) for (const [k, v] of Object.entries(spec.data)) b.dataset[k] = v;
        const fill = spec.fill ?? "#FFFFFF";
        b.style.background = fill;
        b.style.color = textColorOn(fill);
        b.textContent = spec.text ?? "";
        if (spec.sub) {
          const small = document.createElement("small");
          small.textContent = ` ${spec.sub}`;
          if (spec.label) small.setAttribute("aria-hidden", "true");
          b.appendChild(small);
        }
        if (spec.sr) {
          const sr = document.createElement("span");
          sr.setAttribute("style", SR_ONLY_STYLE);
          sr.textContent = spec.sr;
          b.appendChild(sr);
        }
        b.addEventListener("click", () => {
          setFocus(r, c, false);
          onActivate(r, c);
        });
        b.addEventListener("focus", () => {
          if (focus[0] !== r || focus[1] !== c) setFocus(r, c, false);
        });
        gc.appendChild(b);
        row.appendChild(gc);
        line.push(b);
      }
      buttons.push(line);
      grid.appendChild(row);
    }
    if (hadFocus) btn(focus[0], focus[1])?.focus();
  }
  return { element: grid, render, setFocus, get focus() { return [...focus]; } };
}
