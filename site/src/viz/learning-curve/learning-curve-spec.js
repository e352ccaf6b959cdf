// Learning-curve spec: payload (rlf.viz.learning-curve/1) -> one Plotly figure with a stacked
// panel per quantity (return + running mean, epsilon/temperature schedule, loss, ...), and the
// streaming form: a delta (rlf.viz.learning-curve-delta/1) -> Plotly.extendTraces arguments.
import { categoryColor, ROLE_COLORS } from "../shared/palette.js";
import { formatCompact } from "../shared/format.js";
import { SchemaError, validatePayload } from "../shared/schema.js";
import { srSummary } from "../shared/dom.js";
import { baseLayout, PLOTLY_CONFIG } from "../bandit-arms/bandit-arms-spec.js";

const PANEL_H = 170;
const GAP = 0.06;

export function buildLearningCurveSpec(payload, options = {}) {
  validatePayload(payload, "learning-curve");
  const panels = payload.panels;
  const k = panels.length;
  const axisOf = (i) => (i === 0 ? "" : String(i + 1));
  const band = (1 - GAP * (k - 1)) / k;
  const layout = { ...baseLayout(options.height ?? PANEL_H * k + 90), showlegend: true };
  layout.margin = { l: 64, r: 24, t: 16, b: 48 };
  panels.forEach((pn, i) => {
    const top = 1 - i * (band + GAP);
    layout[`yaxis${axisOf(i)}`] = { title: { text: pn.title }, domain: [Math.max(0, +(top - band).toFixed(4)), +top.toFixed(4)], anchor: "x", automargin: true };
  });
  layout.xaxis = { title: { text: payload.x_label }, anchor: `y${axisOf(k - 1)}` };
  const data = [];
  const traceIndex = {};
  payload.streams.forEach((s, i) => {
    const p = panels.findIndex((pn) => pn.id === s.panel);
    const yaxis = `y${axisOf(p)}`;
    const color = s.name === "return" ? ROLE_COLORS.primary : categoryColor(i);
    traceIndex[s.name] = { y: data.length, mean: null };
    data.push({
      type: "scatter", mode: "lines", name: s.label, x: s.x, y: s.y, yaxis, xaxis: "x",
      line: { color, width: s.running_mean ? 1 : 2 }, opacity: s.running_mean ? 0.45 : 1,
      hovertemplate: `${s.label}<br>${payload.x_label} %{x}: %{y:.3f}<extra></extra>`,
    });
    if (s.running_mean) {
      traceIndex[s.name].mean = data.length;
      data.push({
        type: "scatter", mode: "lines", name: `${s.label}, running mean (${payload.window})`, x: s.x, y: s.running_mean, yaxis, xaxis: "x",
        line: { color: s.name === "return" ? ROLE_COLORS.accent : color, width: 3, dash: "solid" },
        hovertemplate: `running mean<br>${payload.x_label} %{x}: %{y:.3f}<extra></extra>`,
      });
    }
  });
  return {
    title: payload.title,
    data,
    layout,
    config: { ...PLOTLY_CONFIG },
    traceIndex,
    ...buildLearningCurveSummary(payload),
  };
}

// The text alternative alone (cheap to rebuild after every streamed delta).
export function buildLearningCurveSummary(payload) {
  return { summary: summarise(payload), text: summaryNode(payload) };
}

const minOf = (ys) => ys.reduce((m, v) => (v < m ? v : m), Infinity);
const maxOf = (ys) => ys.reduce((m, v) => (v > m ? v : m), -Infinity);

function summarise(payload) {
  const parts = payload.streams.map((s) => {
    if (!s.y.length) return `${s.label}: no data yet`;
    const last = s.y[s.y.length - 1];
    let t = `${s.label}: ${s.y.length} points, last ${formatCompact(last)} at ${payload.x_label} ${s.x[s.x.length - 1]}, min ${formatCompact(minOf(s.y))}, max ${formatCompact(maxOf(s.y))}`;
    if (s.running_mean && s.running_mean.length) t += `, running mean ${formatCompact(s.running_mean[s.running_mean.length - 1])}`;
    return t;
  });
  return `${payload.title}. ${parts.join(". ")}.`;
}

function summaryNode(payload) {
  return srSummary({
    testid: "learning-curve-summary",
    summary: summarise(payload),
    header: ["stream", "points", "last value", "running mean"],
    rows: payload.streams.map((s) => [
      s.label,
      { text: String(s.y.length), testid: `lc-count-${s.name}`, value: s.y.length },
      s.y.length ? { text: formatCompact(s.y[s.y.length - 1]), testid: `lc-last-${s.name}`, value: s.y[s.y.length - 1] } : "none",
      s.running_mean && s.running_mean.length ? { text: formatCompact(s.running_mean[s.running_mean.length - 1]), testid: `lc-mean-${s.name}`, value: s.running_mean[s.running_mean.length - 1] } : "none",
    ]),
  });
}

// The arguments for Plotly.extendTraces(gd, update, indices, maxPoints) for one delta.
export function buildLearningCurveExtension(spec, delta, options = {}) {
  validatePayload(delta, "learning-curve-delta");
  const x = [];
  const y = [];
  const indices = [];
  for (const [name, d] of Object.entries(delta.streams)) {
    const idx = spec.traceIndex[name];
    if (!idx) {
      throw new SchemaError(`${delta.schema}: stream "${name}" is not in the rendered chart; send a full rlf.viz.learning-curve/1 payload first`, { schema: delta.schema, path: `payload.streams.${name}` });
    }
    if (!d.y.length) continue;
    x.push(d.x);
    y.push(d.y);
    indices.push(idx.y);
    if (idx.mean !== null) {
      if (!d.running_mean) throw new SchemaError(`${delta.schema}: stream "${name}" needs running_mean values`, { schema: delta.schema, path: `payload.streams.${name}.running_mean` });
      x.push(d.x);
      y.push(d.running_mean);
      indices.push(idx.mean);
    }
  }
  return { update: { x, y }, indices, maxPoints: options.maxPoints ?? undefined };
}

// Concatenate a delta onto a payload (no arithmetic: the running mean comes from Python).
export function applyLearningCurveDelta(payload, delta) {
  validatePayload(delta, "learning-curve-delta");
  return {
    ...payload,
    streams: payload.streams.map((s) => {
      const d = delta.streams[s.name];
      if (!d) return s;
      return {
        ...s,
        x: [...s.x, ...d.x],
        y: [...s.y, ...d.y],
        running_mean: s.running_mean ? [...s.running_mean, ...(d.running_mean ?? [])] : null,
      };
    }),
  };
}
