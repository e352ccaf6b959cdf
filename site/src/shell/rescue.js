// The "rescue copy" of a lesson: what the student typed, kept synchronously in localStorage
// when the page is hidden or closed, for the case where JupyterLite's asynchronous save to
// IndexedDB did not finish before the page went away. Pure: the page keeps it under
// localStorage["rlf.rescue/1"] = {lessonId: rescue} (see storage.js).
//
// Only the cells' ids, types and sources are kept (outputs can be megabytes of images, and
// the next run makes them again). On the next open, applyRescue() lays the rescued sources
// over the stored copy, keeping the outputs of cells that are unchanged.
import { normalizeSource } from "./notebook-diff.js";

export const RESCUE_SCHEMA = "rlf.rescue/1";

const sourceOf = (c) => (Array.isArray(c.source) ? c.source.join("") : String(c.source ?? ""));

export function rescueOf(nb, now = Date.now()) {
  return {
    schema: RESCUE_SCHEMA,
    time: now,
    cells: (nb.cells || []).map((c) => ({ id: c.id || null, cell_type: c.cell_type, source: sourceOf(c) })),
  };
}

export function validRescue(r) {
  return Boolean(r && r.schema === RESCUE_SCHEMA && Array.isArray(r.cells)
    && r.cells.every((c) => c && typeof c.source === "string" && ["code", "markdown", "raw"].includes(c.cell_type)));
}

// The same text in the same kinds of cells (outputs, counts and metadata aside)?
export function sameSources(nb, rescue) {
  const cells = nb.cells || [];
  return cells.length === rescue.cells.length
    && cells.every((c, i) => c.cell_type === rescue.cells[i].cell_type && normalizeSource(c.source) === normalizeSource(rescue.cells[i].source));
}

// The notebook to store: `base` (the stored copy, or the shipped one) with the rescued cells,
// or null when the base already holds the rescued text (nothing was lost).
export function applyRescue(base, rescue) {
  if (!validRescue(rescue) || sameSources(base, rescue)) return null;
  const byId = new Map((base.cells || []).filter((c) => c.id).map((c) => [c.id, c]));
  const cells = rescue.cells.map((r) => {
    const old = r.id ? byId.get(r.id) : null;
    const cell = { ...(old && old.cell_type === r.cell_type ? old : {}), cell_type: r.cell_type, source: r.source };
    if (r.id) cell.id = r.id;
    if (!cell.metadata) cell.metadata = {};
    if (r.cell_type === "code") {
      const unchanged = old && normalizeSource(old.source) === normalizeSource(r.source);
      cell.outputs = unchanged ? old.outputs || [] : [];
      cell.execution_count = unchanged ? old.execution_count ?? null : null;
    } else {
      delete cell.outputs;
      delete cell.execution_count;
    }
    return cell;
  });
  return { ...base, cells };
}
