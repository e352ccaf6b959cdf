// Bandit-arms spec: payload (rlf.viz.bandit/1) -> Plotly figures + pull buttons + text alternative.
import { categoryColor, categoryDash, OKABE_ITO, ROLE_COLORS } from "../shared/palette.js";
import { formatCompact, round } from "../shared/format.js";
import { validatePayload } from "../shared/schema.js";
import { FONT, srSummary } from "../shared/dom.js";

export const PLOTLY_CONFIG = Object.freeze({ displaylogo: false, responsive: true, displayModeBar: false, scrollZoom: false });

// Plotly layout shared by the charts. The chart's title is drawn by the renderer as an HTML
// heading above the chart (it wraps at any width); the legend sits above the plot area, where
// Plotly grows the top margin for it, so it never covers the axes or a title.
export function baseLayout(height = 300) {
  return {
    autosize: true,
    height,
    margin: { l: 56, r: 56, t: 16, b: 48 },
    font: { family: FONT, size: 12, color: ROLE_COLORS.ink },
    colorway: [...OKABE_ITO],
    paper_bgcolor: "#FFFFFF",
    plot_bgcolor: "#FFFFFF",
    legend: { orientation: "h", x: 0, xanchor: "left", y: 1.02, yanchor: "bottom" },
    hoverlabel: { namelength: -1 },
  };
}

// Arms are categories: one tick each (Plotly otherwise thins them when the chart is narrow).
const armAxis = (labels) => ({ type: "category", ...armTicks(Infinity, labels), automargin: true });

// Arm names break at their spaces ("arm<br>2 ★") when they would not fit side by side in a
// chart `width` px wide (about 7 px per character at 12 px plus a gap; the plot area is the
// width less the margins). Turned labels were tried: their boxes ran into the value axis.
export function armTicks(width, labels) {
  const chars = (l) => [...String(l)].length;
  const need = labels.reduce((n, l) => n + chars(l) * 7 + 14, 0);
  const wrap = need > Math.max(0, width - 112);
  return { tickmode: "array", tickvals: [...labels], ticktext: labels.map((l) => (wrap ? String(l).replace(/ /g, "<br>") : String(l))) };
}

export function buildBanditSpec(payload) {
  validatePayload(payload, "bandit");
  const n = payload.n_arms;
  const arms = payload.arm_names;
  const x = arms.map((name, a) => (a === payload.optimal_arm ? `${name} ★` : name));
  const panels = [];

  // 1. estimates with UCB bonus (or posterior std) bars, true means as diamonds
  const bonus = payload.ucb_bonus;
  const post = payload.posterior;
  const estimate = {
    type: "bar",
    name: "estimate Q(a)",
    x,
    y: payload.estimates,
    marker: {
      color: arms.map((_, a) => (a === payload.last_arm ? ROLE_COLORS.accent : ROLE_COLORS.primary)),
      line: { color: ROLE_COLORS.ink, width: arms.map((_, a) => (a === payload.last_arm ? 3 : 0)) },
      pattern: { shape: arms.map((_, a) => (a === payload.last_arm ? "/" : "")) },
    },
    text: payload.counts.map((c) => `N=${c}`),
    textposition: "none", // counts have their own panel; kept for the hover text
    customdata: arms.map((_, a) => a),
    hovertemplate: "%{x}<br>Q = %{y:.3f}<br>%{text}<extra></extra>",
  };
  if (bonus) {
    estimate.error_y = { type: "data", symmetric: false, array: bonus, arrayminus: Array(n).fill(0), color: ROLE_COLORS.ink, thickness: 2, width: 10 };
    estimate.hovertemplate = "%{x}<br>Q = %{y:.3f}<br>UCB bonus = %{error_y.array:.3f}<br>%{text}<extra></extra>";
  } else if (post) {
    estimate.error_y = { type: "data", array: post.std, color: ROLE_COLORS.ink, thickness: 1.5, width: 8 };
  }
  const armData = [estimate];
  if (post) {
    armData.push({
      type: "scatter", mode: "markers", name: "posterior mean", x, y: post.mean,
      marker: { symbol: "circle-open", size: 11, color: ROLE_COLORS.ink, line: { width: 2 } },
      hovertemplate: "%{x}<br>posterior mean = %{y:.3f}<extra></extra>",
    });
  }
  if (payload.true_means) {
    armData.push({
      type: "scatter", mode: "markers", name: "true value q*(a)", x, y: payload.true_means,
      marker: { symbol: "diamond", size: 11, color: ROLE_COLORS.highlight, line: { color: ROLE_COLORS.ink, width: 1 } },
      hovertemplate: "%{x}<br>q* = %{y:.3f}<extra></extra>",
    });
  }
  const armsTitle = bonus
    ? `Estimates + UCB bonus${payload.ucb_c !== null ? ` (c = ${formatCompact(payload.ucb_c)})` : ""}`
    : post ? "Estimates ± posterior std" : "Estimates";
  panels.push({
    id: "arms",
    title: armsTitle,
    data: armData,
    layout: { ...baseLayout(), xaxis: armAxis(x), yaxis: { title: { text: "value" }, zeroline: true, automargin: true }, bargap: 0.35 },
    config: { ...PLOTLY_CONFIG },
  });

  // 2. pull counts
  panels.push({
    id: "counts",
    title: `Pull counts (t = ${payload.t})`,
    data: [{ type: "bar", name: "N(a)", x, y: payload.counts, marker: { color: ROLE_COLORS.secondary, line: { color: ROLE_COLORS.ink, width: 1 } }, customdata: arms.map((_, a) => a), hovertemplate: "%{x}<br>N = %{y}<extra></extra>" }],
    layout: { ...baseLayout(300), xaxis: armAxis(x), yaxis: { title: { text: "pulls" }, rangemode: "tozero", automargin: true } },
    config: { ...PLOTLY_CONFIG },
  });

  // 3. posterior densities (Thompson sampling)
  if (post) {
    panels.push({
      id: "posterior",
      title: `Posterior (${post.family})`,
      data: post.density.map((d, a) => ({
        type: "scatter", mode: "lines", name: arms[a], x: post.x, y: d,
        line: { color: categoryColor(a), dash: categoryDash(a), width: 2.5 },
        hovertemplate: `${arms[a]}<br>x = %{x:.3f}<br>density = %{y:.3f}<extra></extra>`,
      })),
      layout: { ...baseLayout(300), xaxis: { title: { text: "mean reward" } }, yaxis: { title: { text: "density" }, rangemode: "tozero" } },
      config: { ...PLOTLY_CONFIG },
    });
  }

  // 4. regret and % optimal curves
  const c = payload.curves;
  if (c.x.length && (c.regret || c.pct_optimal)) {
    const data = [];
    if (c.regret) data.push({ type: "scatter", mode: "lines", name: "cumulative regret", x: c.x, y: c.regret, line: { color: ROLE_COLORS.highlight, width: 2 }, yaxis: "y" });
    if (c.pct_optimal) data.push({ type: "scatter", mode: "lines", name: "% optimal action", x: c.x, y: c.pct_optimal, line: { color: ROLE_COLORS.primary, width: 2, dash: "dash" }, yaxis: c.regret ? "y2" : "y" });
    const layout = { ...baseLayout(300), xaxis: { title: { text: "step" } } };
    if (c.regret) layout.yaxis = { title: { text: "cumulative regret" }, rangemode: "tozero" };
    if (c.pct_optimal) {
      const ax = { title: { text: "% optimal" }, range: [0, 100], tickmode: "linear", tick0: 0, dtick: 25 };
      // on the right axis no "0": it sat on the step axis's last tick label
      if (c.regret) layout.yaxis2 = { ...ax, tickmode: "array", tickvals: [25, 50, 75, 100], overlaying: "y", side: "right" };
      else layout.yaxis = ax;
    }
    panels.push({ id: "curves", title: "Regret and % optimal action", data, layout, config: { ...PLOTLY_CONFIG } });
  }

  const buttons = payload.interactive
    ? arms.map((name, a) => ({ arm: a, label: `Pull ${name}`, testid: `bandit-pull-${a}`, ariaLabel: `Pull ${name} (pulled ${payload.counts[a]} times, estimate ${formatCompact(payload.estimates[a])})` }))
    : [];

  const header = ["arm", "pulls N", "estimate Q"];
  if (bonus) header.push("UCB bonus");
  if (post) header.push("posterior mean", "posterior std");
  if (payload.true_means) header.push("true q*");
  const rows = arms.map((name, a) => {
    const r = [name + (a === payload.optimal_arm ? " (optimal)" : ""), { text: String(payload.counts[a]), testid: `bandit-count-${a}`, value: payload.counts[a] }, { text: formatCompact(payload.estimates[a]), testid: `bandit-estimate-${a}`, value: payload.estimates[a] }];
    if (bonus) r.push({ text: formatCompact(bonus[a]), testid: `bandit-bonus-${a}`, value: bonus[a] });
    if (post) r.push({ text: formatCompact(post.mean[a]), testid: `bandit-post-mean-${a}`, value: post.mean[a] }, formatCompact(post.std[a]));
    if (payload.true_means) r.push(formatCompact(payload.true_means[a]));
    return r;
  });
  const best = payload.greedy_arm;
  let summary = `${payload.title}. ${n} arms after ${payload.t} pulls. Greedy arm: ${arms[best]} (estimate ${formatCompact(payload.estimates[best])}).`;
  if (payload.optimal_arm !== null) summary += ` Optimal arm: ${arms[payload.optimal_arm]}.`;
  if (payload.last_arm !== null) summary += ` Last pulled: ${arms[payload.last_arm]}.`;
  if (c.regret) summary += ` Cumulative regret at step ${c.x[c.x.length - 1]}: ${formatCompact(c.regret[c.regret.length - 1])}.`;
  if (c.pct_optimal) summary += ` Optimal action chosen ${formatCompact(c.pct_optimal[c.pct_optimal.length - 1], 1)}% of the time at the end.`;
  return {
    panels,
    buttons,
    summary,
    values: { counts: payload.counts, estimates: payload.estimates.map((v) => round(v)) },
    text: srSummary({ testid: "bandit-summary", summary, caption: payload.title, header, rows }),
  };
}
