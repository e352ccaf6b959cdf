// Public entry point of the visualisers. A notebook MIME renderer (application/vnd.rlf.viz+json)
// or a page only needs:  await render(el, payload, options)  -> a handle with update()/destroy().
// Handles: update(payload) redraws; learning curves also take a delta (streaming).
import { renderBackupDiagram, renderValueIterationSweep } from "./backup-diagram/backup-diagram.js";
import { renderBanditArms } from "./bandit-arms/bandit-arms.js";
import { renderLearningCurve } from "./learning-curve/learning-curve.js";
import { renderQTable } from "./q-table/q-table.js";
import { SchemaError, validatePayload } from "./shared/schema.js";
import { SR_ONLY_STYLE } from "./shared/dom.js";

export { buildBackupDiagramSpec, buildValueIterationSweepSpec, layoutTree } from "./backup-diagram/backup-diagram-spec.js";
export { buildBanditSpec } from "./bandit-arms/bandit-arms-spec.js";
export { applyLearningCurveDelta, buildLearningCurveExtension, buildLearningCurveSpec, buildLearningCurveSummary } from "./learning-curve/learning-curve-spec.js";
export { buildQTableSpec, nextCell } from "./q-table/q-table-spec.js";
export { MIME_TYPE, SCHEMAS, SchemaError, schemaKind, validatePayload } from "./shared/schema.js";
export { renderBackupDiagram, renderValueIterationSweep, renderBanditArms, renderLearningCurve, renderQTable };

const RENDERERS = {
  "q-table": renderQTable,
  backup: renderBackupDiagram,
  "value-iteration-sweep": renderValueIterationSweep,
  bandit: renderBanditArms,
  "learning-curve": renderLearningCurve,
};

// Validate and draw any rlf.viz payload into el. Always async (Plotly loads lazily).
// A payload that fails validation is shown as a visible, announced error (and re-thrown
// unless options.quiet), never as a half-drawn chart.
export async function render(el, payload, options = {}) {
  let kind;
  try {
    kind = validatePayload(payload);
    if (kind === "learning-curve-delta") {
      throw new SchemaError(`${payload.schema} is an update: pass it to the handle returned by render() for its learning curve`, { schema: payload.schema });
    }
  } catch (err) {
    renderError(el, err);
    if (options.quiet) return null;
    throw err;
  }
  return RENDERERS[kind](el, payload, options);
}

export function renderError(el, err) {
  const doc = el.ownerDocument ?? globalThis.document;
  const box = doc.createElement("div");
  box.setAttribute("role", "alert");
  box.setAttribute("data-testid", "viz-error");
  box.setAttribute("style", "border:2px solid #D55E00;padding:6px 8px;font:13px system-ui,sans-serif;color:#1A1A1A;background:#FFF7F0");
  box.textContent = `Cannot draw this visual: ${err?.message ?? err}`;
  el.appendChild(box);
  return box;
}

export { SR_ONLY_STYLE };
