// Q-table heatmap spec: payload (rlf.viz.q-table/1) -> SVG vnode tree + text alternative.
// Pure and deterministic: no DOM, no randomness; every number comes from the payload.
import { colorScale, ROLE_COLORS, textColorOn, CIVIDIS, PUOR } from "../shared/palette.js";
import { formatNumber, formatSigned, round } from "../shared/format.js";
import { validatePayload } from "../shared/schema.js";
import { h } from "../shared/vnode.js";
import { FONT, srSummary } from "../shared/dom.js";

export const Q_TABLE_DEFAULTS = Object.freeze({ cellSize: 72, view: "values", legend: true });

const TITLE_H = 28;
const LEGEND_W = 64;

function arrowPath(cx, cy, dr, dc, size) {
  // A shaft from near the centre towards the edge plus a triangular head, in the (dc, dr) direction.
  const len = size * 0.24;
  const start = size * 0.07;
  const head = size * 0.08;
  const x0 = cx + dc * start;
  const y0 = cy + dr * start;
  const x1 = cx + dc * len;
  const y1 = cy + dr * len;
  const px = -dr; // perpendicular
  const py = dc;
  const bx = x1 - dc * head;
  const by = y1 - dr * head;
  const r = (v) => round(v, 2);
  return (
    `M${r(x0)},${r(y0)}L${r(bx)},${r(by)}` +
    `M${r(x1)},${r(y1)}L${r(bx + px * head * 0.8)},${r(by + py * head * 0.8)}` +
    `L${r(bx - px * head * 0.8)},${r(by - py * head * 0.8)}Z`
  );
}

function actionText(payload, s, ref = false) {
  const q = ref ? payload.reference.q[s] : payload.q[s];
  return payload.actions.map((a, i) => `${a.name} ${formatNumber(q[i], payload.digits)}`).join(", ");
}

function greedyText(payload, greedy) {
  return greedy.map((a) => `${payload.actions[a].name}${payload.actions[a].arrow ? ` ${payload.actions[a].arrow}` : ""}`).join(" or ");
}

const isWall = (payload, s) => Boolean(payload.terminal[s] && payload.cell_labels && payload.cell_labels[s] === "#");
const cellWord = (wall, terminal) => (wall ? "wall" : terminal ? "terminal" : null);

export function buildQTableSpec(payload, options = {}) {
  validatePayload(payload, "q-table");
  const opt = { ...Q_TABLE_DEFAULTS, ...options };
  const view = opt.view === "diff" && payload.reference ? "diff" : "values";
  const [rows, cols] = payload.shape;
  const size = opt.cellSize;
  const d = payload.digits;
  const ref = payload.reference;
  const shown = view === "diff" ? ref.value_diff : payload.value;
  const scheme = view === "diff" ? "diverging" : "sequential";
  const domain = view === "diff" ? [-Math.max(...ref.value_diff.map(Math.abs)) || -1, Math.max(...ref.value_diff.map(Math.abs)) || 1] : payload.domain;
  const color = colorScale({ domain, scheme });
  const width = cols * size + (opt.legend ? LEGEND_W : 0);
  const height = rows * size + TITLE_H;

  const cells = [];
  const rowNodes = [];
  const labelNodes = [];
  for (let r = 0; r < rows; r++) {
    const rowCells = [];
    for (let c = 0; c < cols; c++) {
      const s = r * cols + c;
      const x = c * size;
      const y = TITLE_H + r * size;
      const terminal = payload.terminal[s];
      const label = payload.cell_labels ? payload.cell_labels[s] : "";
      // A wall ("#" in a GridWorld layout) is no state the agent can be in: the model keeps it
      // as an absorbing, unreachable index, so it arrives flagged terminal. Say "wall".
      const wall = isWall(payload, s);
      const value = shown[s];
      const fill = wall ? ROLE_COLORS.wall : terminal ? ROLE_COLORS.terminal : color(value);
      const ink = textColorOn(fill);
      const greedy = payload.greedy[s];
      const agrees = ref ? ref.policy_agrees[s] : true;
      const where = `Row ${r + 1}, column ${c + 1}, state ${s}${label ? ` (${label})` : ""}`;
      let aria;
      const tooltip = [`State ${s}${label ? ` (${label})` : ""}, row ${r + 1}, column ${c + 1}`];
      if (wall) {
        aria = `${where}: wall, not a state`;
        tooltip.push("wall: not a state, the agent cannot enter it");
      } else if (terminal) {
        aria = `${where}: terminal`;
        tooltip.push("terminal: no action is taken here");
      } else if (view === "diff") {
        aria =
          `${where}: max Q minus reference ${formatSigned(value, d)}; ` +
          `greedy ${greedyText(payload, greedy)}, reference greedy ${greedyText(payload, ref.greedy[s])}` +
          `${agrees ? "" : " (policies differ)"}. Q: ${actionText(payload, s)}. Reference: ${actionText(payload, s, true)}`;
        tooltip.push(`max Q − max Q_ref: ${formatSigned(value, d)}${agrees ? "" : " (greedy policies differ)"}`);
        payload.actions.forEach((a, i) =>
          tooltip.push(`${a.name}${a.arrow ? ` ${a.arrow}` : ""}: ${formatNumber(payload.q[s][i], d)} vs ${formatNumber(ref.q[s][i], d)} (${formatSigned(ref.diff[s][i], d)})`),
        );
      } else {
        aria = `${where}: max Q ${formatNumber(value, d)}, greedy ${greedyText(payload, greedy)}. Q: ${actionText(payload, s)}`;
        tooltip.push(`max Q: ${formatNumber(value, d)}`);
        payload.actions.forEach((a, i) =>
          tooltip.push(`${a.name}${a.arrow ? ` ${a.arrow}` : ""}: ${formatNumber(payload.q[s][i], d)}${greedy.includes(i) ? " (greedy)" : ""}`),
        );
      }
      cells.push({ state: s, row: r, col: c, terminal, wall, value: round(value), ariaLabel: aria, tooltip });

      const arrows = [];
      if (!terminal) {
        for (const a of greedy) {
          const act = payload.actions[a];
          if (act.dr || act.dc) {
            arrows.push(
              h("path", {
                d: arrowPath(x + size / 2, y + size * 0.42, act.dr, act.dc, size),
                stroke: ink,
                fill: ink,
                "stroke-width": 2,
                "data-testid": `q-arrow-${s}-${a}`,
                "data-action": a,
              }),
            );
          }
        }
      }
      const nonGridNames = !terminal && greedy.some((a) => !(payload.actions[a].dr || payload.actions[a].dc));
      rowCells.push(
        h(
          "g",
          {
            role: "gridcell",
            tabindex: s === 0 ? 0 : -1,
            "aria-label": aria,
            "data-testid": `q-cell-${s}`,
            "data-state": s,
            "data-row": r,
            "data-col": c,
            "data-value": round(value),
            "data-terminal": terminal ? "true" : "false",
            "data-wall": wall ? "true" : null,
            "data-greedy": greedy.join(","),
            "data-q": payload.q[s].join(","),
            class: "rlf-q-cell",
          },
          h("rect", {
            x,
            y,
            width: size,
            height: size,
            fill,
            stroke: agrees ? "#FFFFFF" : ROLE_COLORS.ink,
            "stroke-width": agrees ? 1 : 3,
            "stroke-dasharray": agrees ? null : "6 3",
            "data-testid": `q-cell-rect-${s}`,
          }),
          terminal && !wall
            ? h("path", {
                d: `M${x},${y + size}L${x + size},${y}M${x},${y + size / 2}L${x + size / 2},${y}M${x + size / 2},${y + size}L${x + size},${y + size / 2}`,
                stroke: "#999999",
                "stroke-width": 1,
              })
            : null,
          ...arrows,
        ),
      );
      // Visible numbers live in a separate aria-hidden layer: the cell's accessible name
      // (aria-label) already carries them, and keeping text out of the focusable group keeps
      // axe's label-content-name-mismatch rule satisfied.
      labelNodes.push(
        label && !wall ? h("text", { x: x + 5, y: y + 14, "font-size": 11, fill: ink, "font-weight": "bold" }, label) : null,
        h(
          "text",
          {
            x: x + size / 2,
            y: terminal ? y + size / 2 + 4 : y + size - 8,
            "text-anchor": "middle",
            "font-size": 12,
            fill: ink,
            "data-testid": `q-cell-text-${s}`,
            "data-value": round(value),
          },
          cellWord(wall, terminal) ?? (view === "diff" ? formatSigned(value, d) : formatNumber(value, d)),
        ),
        nonGridNames
          ? h("text", { x: x + size / 2, y: y + size / 2, "text-anchor": "middle", "font-size": 10, fill: ink }, greedy.map((a) => payload.actions[a].name).join("/"))
          : null,
        !agrees && !terminal
          ? h("text", { x: x + size - 6, y: y + 14, "text-anchor": "end", "font-size": 13, "font-weight": "bold", fill: ink, "data-testid": `q-disagree-${s}` }, "≠")
          : null,
      );
    }
    rowNodes.push(h("g", { role: "row", "aria-rowindex": r + 1 }, rowCells));
  }

  const legend = [];
  if (opt.legend) {
    const stops = scheme === "diverging" ? PUOR : CIVIDIS;
    const lx = cols * size + 14;
    const lh = rows * size;
    const n = stops.length;
    for (let i = 0; i < n; i++) {
      legend.push(h("rect", { x: lx, y: round(TITLE_H + lh - ((i + 1) * lh) / n, 2), width: 14, height: round(lh / n + 0.5, 2), fill: stops[i] }));
    }
    const fmt = view === "diff" ? (v) => formatSigned(v, d) : (v) => formatNumber(v, d);
    legend.push(h("text", { x: lx + 18, y: TITLE_H + 10, "font-size": 10, "data-testid": "q-legend-max" }, fmt(domain[1])));
    legend.push(h("text", { x: lx + 18, y: TITLE_H + lh, "font-size": 10, "data-testid": "q-legend-min" }, fmt(domain[0])));
  }

  const title = view === "diff" ? `${payload.title} — difference to reference` : payload.title;
  const greedyRows = [];
  for (let r = 0; r < rows; r++) {
    greedyRows.push(
      Array.from({ length: cols }, (_, c) => {
        const s = r * cols + c;
        return payload.terminal[s] ? cellWord(isWall(payload, s), true) : payload.greedy[s].map((a) => payload.actions[a].arrow ?? payload.actions[a].name).join("/");
      }).join(" "),
    );
  }
  let summary = `${title}: ${rows} by ${cols} grid, ${payload.actions.length} actions. Greedy policy by row: ${greedyRows.map((g, i) => `row ${i + 1}: ${g}`).join("; ")}.`;
  if (view === "diff") {
    summary += ` Largest |Q − Q_ref| is ${formatNumber(ref.max_abs_diff, d)}; the greedy policy differs in ${ref.n_policy_disagreements} state(s).`;
  }
  const header = ["state", "label", view === "diff" ? "max Q − max Q_ref" : "max Q", "greedy", ...payload.actions.map((a) => `Q(${a.name})`)];
  const tableRows = cells.map((cell) => [
    String(cell.state),
    payload.cell_labels ? payload.cell_labels[cell.state] : "",
    { text: cellWord(cell.wall, cell.terminal) ?? (view === "diff" ? formatSigned(cell.value, d) : formatNumber(cell.value, d)), testid: `q-sr-value-${cell.state}`, value: cell.value },
    cell.terminal ? "none" : greedyText(payload, payload.greedy[cell.state]),
    ...payload.q[cell.state].map((v) => formatNumber(v, d)),
  ]);

  const svg = h(
    "svg",
    {
      xmlns: "http://www.w3.org/2000/svg",
      viewBox: `0 0 ${width} ${height}`,
      width,
      height,
      role: "grid",
      "aria-label": `${title}. Use the arrow keys to move between cells.`,
      "aria-rowcount": rows,
      "aria-colcount": cols,
      "data-testid": "q-table-svg",
      "data-view": view,
      "font-family": FONT,
    },
    h("text", { x: 0, y: 18, "font-size": 14, "font-weight": "bold", "aria-hidden": "true", "data-testid": "q-table-title" }, title),
    rowNodes,
    h("g", { "aria-hidden": "true", "pointer-events": "none", "data-testid": "q-labels" }, labelNodes),
    legend.length ? h("g", { "aria-hidden": "true", "data-testid": "q-legend" }, legend) : null,
  );
  return {
    view,
    width,
    height,
    svg,
    cells,
    summary,
    text: srSummary({ testid: "q-table-summary", summary, caption: title, header, rows: tableRows }),
  };
}

// Keyboard navigation inside the grid (roving tabindex): which cell an arrow key moves to.
export function nextCell(state, key, [rows, cols]) {
  const r = Math.floor(state / cols);
  const c = state % cols;
  switch (key) {
    case "ArrowLeft": return r * cols + Math.max(0, c - 1);
    case "ArrowRight": return r * cols + Math.min(cols - 1, c + 1);
    case "ArrowUp": return Math.max(0, r - 1) * cols + c;
    case "ArrowDown": return Math.min(rows - 1, r + 1) * cols + c;
    case "Home": return r * cols;
    case "End": return r * cols + cols - 1;
    default: return null;
  }
}
