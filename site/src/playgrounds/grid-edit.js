// Pure GridWorld layout editing for the gridworld playground (no DOM). A layout is an array
// of equal-length strings using rlf.envs.GridWorld's characters: S start, . free, # wall,
// H hole (ends the episode), X penalty cell, G goal (ends the episode).
export const CELL_KINDS = Object.freeze({
  ".": { name: "free", label: "free cell" },
  "#": { name: "wall", label: "wall" },
  H: { name: "hole", label: "hole (ends the episode)" },
  X: { name: "penalty", label: "penalty cell" },
  G: { name: "goal", label: "goal (ends the episode)" },
  S: { name: "start", label: "start" },
});
export const TOOLS = Object.freeze({ free: ".", wall: "#", hole: "H", penalty: "X", goal: "G", start: "S" });
export const MAX_SIDE = 10;

export function validateLayout(layout) {
  const errors = [];
  if (!Array.isArray(layout) || !layout.length) return ["the grid needs at least one row"];
  const cols = layout[0].length;
  if (!cols) errors.push("the grid needs at least one column");
  if (layout.some((r) => typeof r !== "string" || r.length !== cols)) errors.push("rows must have equal length");
  const flat = layout.join("");
  const bad = [...new Set(flat)].filter((ch) => !(ch in CELL_KINDS));
  if (bad.length) errors.push(`unknown cells ${bad.join(" ")}`);
  const starts = [...flat].filter((ch) => ch === "S").length;
  if (starts !== 1) errors.push(`exactly one start cell is needed (found ${starts})`);
  return errors;
}

const setCell = (layout, r, c, ch) => layout.map((row, i) => (i === r ? row.slice(0, c) + ch + row.slice(c + 1) : row));

// Apply a paint tool to cell (r, c). Painting a cell with its own kind toggles it back to
// free; the start can only be moved (painted elsewhere), never removed.
// -> { layout, changed, message }
export function applyTool(layout, r, c, tool) {
  const ch = TOOLS[tool];
  if (ch === undefined) throw new Error(`unknown tool ${tool}`);
  if (r < 0 || r >= layout.length || c < 0 || c >= layout[0].length) throw new Error(`cell ${r},${c} is outside the grid`);
  const cur = layout[r][c];
  const where = `row ${r + 1}, column ${c + 1}`;
  if (ch === "S") {
    if (cur === "S") return { layout, changed: false, message: `${where} already is the start` };
    const cleared = layout.map((row) => row.replace("S", "."));
    return { layout: setCell(cleared, r, c, "S"), changed: true, message: `start moved to ${where}` };
  }
  if (cur === "S") return { layout, changed: false, message: `${where} is the start: move the start elsewhere first` };
  const next = cur === ch ? "." : ch;
  return { layout: setCell(layout, r, c, next), changed: next !== cur, message: `${where}: ${CELL_KINDS[next].label}` };
}

// Resize, keeping the top-left part; new cells are free. The start stays if it fits,
// otherwise it moves to the first free cell.
export function resizeLayout(layout, rows, cols) {
  const R = Math.max(1, Math.min(MAX_SIDE, Math.floor(rows)));
  const C = Math.max(1, Math.min(MAX_SIDE, Math.floor(cols)));
  let out = Array.from({ length: R }, (_, r) => Array.from({ length: C }, (_, c) => layout[r]?.[c] ?? ".").join(""));
  if (!out.join("").includes("S")) {
    const flat = out.join("");
    const i = flat.indexOf(".") >= 0 ? flat.indexOf(".") : 0;
    out = setCell(out, Math.floor(i / C), i % C, "S");
  }
  return out;
}

// Roving focus in a rows x cols grid: arrow keys, Home/End (row), Ctrl+Home/End (grid).
// -> [r, c] or null when the key does not move.
export function moveFocus(r, c, key, rows, cols, ctrl = false) {
  switch (key) {
    case "ArrowLeft":
      return c > 0 ? [r, c - 1] : null;
    case "ArrowRight":
      return c < cols - 1 ? [r, c + 1] : null;
    case "ArrowUp":
      return r > 0 ? [r - 1, c] : null;
    case "ArrowDown":
      return r < rows - 1 ? [r + 1, c] : null;
    case "Home":
      return ctrl ? [0, 0] : [r, 0];
    case "End":
      return ctrl ? [rows - 1, cols - 1] : [r, cols - 1];
    default:
      return null;
  }
}

export function cellLabel(layout, r, c) {
  return `Row ${r + 1}, column ${c + 1}: ${CELL_KINDS[layout[r][c]].label}`;
}

// The spec rlf.playground.grid_new takes, from the layout and the form's numbers.
export function gridSpec(layout, params) {
  const num = (v, d) => (Number.isFinite(Number(v)) && v !== "" && v !== null ? Number(v) : d);
  return {
    layout: [...layout],
    step_cost: num(params.step_cost, 0),
    goal_reward: num(params.goal_reward, 1),
    hole_reward: num(params.hole_reward, -1),
    penalty_reward: num(params.penalty_reward, -1),
    slip: Math.min(1, Math.max(0, num(params.slip, 0))),
    gamma: Math.min(1, Math.max(0, num(params.gamma, 0.9))),
    max_episode_steps: Math.max(1, Math.round(num(params.max_episode_steps, 200))),
  };
}
