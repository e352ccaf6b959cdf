// Thin streaming renderer for learning curves. update(delta) extends the traces in place
// with Plotly.extendTraces; update(fullPayload) redraws with Plotly.react.
import { applyLearningCurveDelta, buildLearningCurveExtension, buildLearningCurveSpec, buildLearningCurveSummary } from "./learning-curve-spec.js";
import { chartHeading, docOf, fitPlotToBox, FONT, loadPlotly } from "../shared/dom.js";
import { schemaKind } from "../shared/schema.js";
import { toDom } from "../shared/vnode.js";

// -> Promise<{ element, spec, payload, update(deltaOrPayload), destroy() }>
// options: { plotly, maxPoints (keep at most this many points per trace), height }
export async function renderLearningCurve(el, payload, options = {}) {
  const doc = docOf(el);
  const Plotly = await loadPlotly(options);
  let spec = buildLearningCurveSpec(payload, options);
  let current = payload;
  const root = doc.createElement("div");
  root.setAttribute("data-testid", "learning-curve");
  root.setAttribute("class", "rlf-viz rlf-learning-curve");
  root.setAttribute("style", `font-family:${FONT}`);
  const chart = doc.createElement("div");
  chart.setAttribute("role", "img");
  chart.setAttribute("data-testid", "learning-curve-chart");
  chart.setAttribute("style", "width:100%");
  const heading = chartHeading(doc, spec.title, "learning-curve-title");
  const text = doc.createElement("div");
  text.setAttribute("aria-live", "off");
  root.append(heading, chart, text);
  el.appendChild(root);

  const refresh = () => {
    const { summary, text: alt } = buildLearningCurveSummary(current);
    spec = { ...spec, summary };
    chart.setAttribute("aria-label", summary);
    root.setAttribute("data-points", current.streams.map((s) => s.y.length).join(","));
    text.replaceChildren(toDom(alt, doc));
  };
  await Plotly.newPlot(chart, spec.data, spec.layout, spec.config);
  const stopFit = fitPlotToBox(Plotly, chart);
  refresh();

  return {
    element: root,
    get spec() {
      return spec;
    },
    get payload() {
      return current;
    },
    async update(next) {
      if (schemaKind(next) === "learning-curve-delta") {
        const ext = buildLearningCurveExtension(spec, next, options);
        current = applyLearningCurveDelta(current, next);
        if (ext.indices.length) await Plotly.extendTraces(chart, ext.update, ext.indices, ext.maxPoints);
      } else {
        spec = buildLearningCurveSpec(next, options);
        current = next;
        heading.textContent = spec.title;
        await Plotly.react(chart, spec.data, spec.layout, spec.config);
      }
      refresh();
    },
    destroy() {
      stopFit();
      Plotly.purge?.(chart);
      root.remove();
    },
  };
}
