// The notebook widgets' front end: one ES module for every rlf.viz widget (an anywidget loads
// it from the widget's _esm trait; the widget's _rlf_view trait names its view). Built by
// vite.widget.config.js into rlf/viz/static/widget.js in the wheel: no CDN and no site needed.
import { renderBackupWidget } from "./backup.js";
import { renderBanditWidget } from "./bandit.js";
import { renderCurveWidget } from "./curve.js";
import { renderGridWorldWidget } from "./gridworld.js";

export const VIEWS = { gridworld: renderGridWorldWidget, backup: renderBackupWidget, bandit: renderBanditWidget, curve: renderCurveWidget };

// Not a named export: anywidget reads the default export (a named `render` is its deprecated
// form and prints a warning in every student's console).
function render({ model, el }) {
  const name = model.get("_rlf_view") || "gridworld";
  const view = VIEWS[name];
  if (!view) {
    el.textContent = `This widget needs a newer course package: no view named ${JSON.stringify(name)}.`;
    return undefined;
  }
  try {
    return view({ model, el });
  } catch (err) {
    // e.g. a spec (rlf.viz.widget/1) from another build of the course package: say so
    el.textContent = `This widget cannot be drawn: ${err.message}`;
    console.error(err);
    return undefined;
  }
}

export { renderBackupWidget, renderBanditWidget, renderCurveWidget, renderGridWorldWidget };
export default { render };
