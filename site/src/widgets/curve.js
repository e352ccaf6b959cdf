// The front end of rlf.viz.LearningCurveWidget: a learning curve that grows while the kernel
// trains (a run played in the background, or a training loop's episodes), Play / Pause,
// "N more episodes", Reset, and a smoothing control whose running mean the kernel recomputes.
// Every number is the kernel's (rlf.viz.learning-curve/1); the chart is the site's renderer,
// with the site's Plotly (see findPlotly). Without Plotly: the curve's summary, as text.
import { renderLearningCurve } from "../viz/learning-curve/learning-curve.js";
import { buildLearningCurveSummary } from "../viz/learning-curve/learning-curve-spec.js";
import { validatePayload } from "../viz/shared/schema.js";
import { channel, findPlotly, latestDraw, limitOf, make, showStatus, statusLines, toolbar, viewSpec, widgetRoot, wireView } from "./common.js";

// Without Plotly (a Jupyter front end off the course site): the curve's text summary, visible.
function renderCurveText(el, payload) {
  const doc = el.ownerDocument;
  const box = make(doc, "p", { "data-testid": "learning-curve-text", style: "margin:4px 0" });
  el.appendChild(box);
  const draw = (p) => {
    box.textContent = `${buildLearningCurveSummary(p).summary} (The chart needs the course site.)`;
    box.setAttribute("data-points", p.streams.map((s) => s.y.length).join(","));
  };
  draw(payload);
  return { element: box, update: async (p) => draw(p), destroy: () => box.remove() };
}

export function renderCurveWidget({ model, el }) {
  const doc = el.ownerDocument;
  const spec = viewSpec(model, "curve");
  const { root, id } = widgetRoot(doc, { kind: "curve", testid: "curve-widget", label: "Live learning curve" });

  const { status, error } = statusLines(doc, "lc");
  const link = channel(model, error);
  const send = link.send;

  const { bar, buttons } = toolbar(doc, {
    label: "Training", prefix: "lc", send, model,
    items: [["play", "Play", null], ["step", "More episodes", { cmd: "step" }], ["reset", "Start again", { cmd: "reset" }]],
  });
  const smoothWrap = make(doc, "span", { style: "display:flex;align-items:center;gap:6px;margin-left:8px" });
  const windowLimit = limitOf(spec, "window"); // the kernel's range of the smoothing window
  const slider = make(doc, "input", { type: "range", id: `${id}-window`, min: windowLimit.min, max: windowLimit.max, step: windowLimit.step, "data-testid": "lc-window" });
  const out = make(doc, "output", { for: `${id}-window`, "data-testid": "lc-window-value", style: "min-width:2.5em;font-variant-numeric:tabular-nums" });
  slider.addEventListener("input", () => (out.textContent = slider.value));
  // "change": once the student lets go (or per key press), one re-smoothing in the kernel
  slider.addEventListener("change", () => send({ cmd: "configure", window: Number(slider.value) }));
  smoothWrap.append(make(doc, "label", { for: `${id}-window` }, "Smoothing window (episodes)"), slider, out);
  bar.appendChild(smoothWrap);
  const chartBox = make(doc, "div", { "data-testid": "lc-chart", style: "min-width:0;max-width:100%" });
  root.append(bar, status, error, chartBox);
  el.replaceChildren(root);

  let Plotly;
  const plotly = findPlotly(doc.defaultView).then((p) => (Plotly = p));
  let chart = null;

  // Plotly's redraws are async: while one runs, pushes wait as one more redraw of the newest
  const drawChart = latestDraw(async () => {
    const text = model.get("payload");
    if (!text) return;
    await plotly;
    const payload = JSON.parse(text);
    validatePayload(payload);
    if (chart) await chart.update(payload);
    else chart = Plotly ? await renderLearningCurve(chartBox, payload, { plotly: Plotly, height: 360 }) : renderCurveText(chartBox, payload);
    chartBox.setAttribute("data-points", payload.streams.map((s) => s.y.length).join(","));
    chartBox.setAttribute("data-window", String(payload.window));
    const smoothed = payload.streams.find((s) => s.running_mean && s.running_mean.length);
    chartBox.setAttribute("data-running-mean", smoothed ? String(smoothed.running_mean.at(-1)) : "");
  }, (err) => {
    error.textContent = `Cannot draw the curve: ${err.message}`;
    console.error(err);
  });

  function drawControls() {
    const w = model.get("window");
    if (doc.activeElement !== slider) slider.value = String(w);
    out.textContent = String(w);
    const running = model.get("running");
    buttons.play.textContent = running ? "Pause" : "Play";
    buttons.step.textContent = `${model.get("chunk")} more episodes`;
    buttons.reset.disabled = !model.get("can_reset");
    for (const k of ["play", "step"]) buttons[k].disabled = Boolean(model.get("finished")) && !running;
    status.setAttribute("aria-live", running ? "off" : "polite");
    showStatus(model.get("status"), status, error);
    root.setAttribute("data-ack", String(model.get("ack")));
    root.setAttribute("data-episodes", String(model.get("episodes")));
    root.setAttribute("data-last", model.get("last") || "{}");
  }

  return wireView({
    model, root, link,
    parts: spec.parts,
    draw: { chart: drawChart, controls: drawControls },
    settled: drawChart.settled,
    teardown: () => chart?.destroy(),
  });
}
