// Notebook glue: the HTML output that rlf.viz publishes loads this module (from the site's own
// /viz/rlf-viz.js) and calls mount(). Outputs updated in place (display_id + update) replace the
// output's DOM; mount() moves the live chart into the new output and streams the update into it,
// so a learning curve grows without a redraw.
import { render, renderError } from "./index.js";
import { loadPlotly } from "./shared/dom.js";
import { validatePayload } from "./shared/schema.js";

const live = new Map(); // display_id -> { node, handle }

export async function mount(el, payload, { displayId = null } = {}) {
  // A small timeline of mounts (time, kind): lets tests see updates arrive while a cell runs.
  const log = (globalThis.__rlfVizLog ??= []);
  log.push({ t: Date.now(), schema: payload && payload.schema, displayId });
  let kind;
  try {
    kind = validatePayload(payload);
  } catch (err) {
    renderError(el, err);
    return null;
  }
  const prev = displayId ? live.get(displayId) : null;
  if (prev && kind === "learning-curve-delta" && prev.handle && prev.handle.update) {
    el.replaceChildren(prev.node);
    prev.handle.update(payload);
    return prev.handle;
  }
  if (kind === "learning-curve-delta") {
    el.textContent = "(a streamed update: rerun the cell to see the whole curve)";
    return null;
  }
  const node = el.ownerDocument.createElement("div");
  el.replaceChildren(node);
  const handle = await render(node, payload, { quiet: true });
  if (displayId) live.set(displayId, { node, handle });
  el.dataset.rendered = kind;
  return handle;
}

export { render };

// The site's own Plotly, for the notebook widgets (rlf.viz.BanditWidget) whose module does not
// carry it: site/src/widgets/common.js findPlotly.
export function plotly() {
  return loadPlotly();
}
