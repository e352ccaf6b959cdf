// Backup-diagram spec: payload (rlf.viz.backup/1) -> SVG tree + term-by-term arithmetic.
// Layout is presentation only (a tidy tree: leaves evenly spaced, parents centred); every
// number — pi(a|s), p(s'|s,a), r, gamma, each term and the result — comes from the payload.
import { colorScale, ROLE_COLORS, textColorOn } from "../shared/palette.js";
import { formatCompact, formatNumber, round } from "../shared/format.js";
import { validatePayload } from "../shared/schema.js";
import { h } from "../shared/vnode.js";
import { FONT, srSummary } from "../shared/dom.js";

// leafGap leaves room for a leaf's transition label ("p=0.333" / "r=-1"): labels sit just above
// their child node, where siblings are almost leafGap apart (at 72 they crowded each other).
export const BACKUP_DEFAULTS = Object.freeze({ leafGap: 84, levelGap: 104, margin: 36 });
// Transition labels: the second line's baseline this far above the child node's centre.
const LABEL_ABOVE = 22;
const LABEL_LINE = 11;
export const MODES = Object.freeze(["expectation", "optimality"]);

// Tidy-tree layout: returns { id: {x, y} } and the diagram size.
export function layoutTree(payload, { leafGap, levelGap, margin } = BACKUP_DEFAULTS) {
  const children = new Map();
  for (const e of payload.edges) {
    if (!children.has(e.source)) children.set(e.source, []);
    children.get(e.source).push(e.target);
  }
  const depth = new Map(payload.nodes.map((n) => [n.id, n.depth]));
  const pos = {};
  let leaf = 0;
  let maxDepth = 0;
  const place = (id) => {
    const kids = children.get(id) ?? [];
    let x;
    if (!kids.length) x = margin + leafGap / 2 + leaf++ * leafGap;
    else {
      const xs = kids.map(place);
      x = (xs[0] + xs[xs.length - 1]) / 2;
    }
    const d = depth.get(id) ?? 0;
    maxDepth = Math.max(maxDepth, d);
    pos[id] = { x: round(x, 2), y: round(margin + 24 + d * levelGap, 2) };
    return x;
  };
  place(payload.root);
  return { pos, width: round(2 * margin + Math.max(1, leaf) * leafGap, 2), height: round(2 * margin + 60 + maxDepth * levelGap, 2) };
}

// Edge label lines: π(a|s) on policy edges (expectation only), p(s'|s,a) and r on transitions.
function edgeLabel(e, mode) {
  if (e.kind === "policy") return mode === "expectation" ? [`π=${formatCompact(e.pi)}`] : [];
  return [`p=${formatCompact(e.p)}`, `r=${formatCompact(e.reward)}`];
}

function nodeValue(node, variant) {
  if (node.id in variant.node_values) return variant.node_values[node.id];
  return node.value;
}

export function buildBackupDiagramSpec(payload, options = {}) {
  validatePayload(payload, "backup");
  const opt = { ...BACKUP_DEFAULTS, ...options };
  const mode = MODES.includes(opt.mode) ? opt.mode : payload.mode;
  const variant = payload.variants[mode];
  const { pos, width, height } = layoutTree(payload, opt);
  const highlight = new Set(variant.highlight_edges);
  const symbol = payload.kind === "v" ? "v" : "q";
  const nodesById = new Map(payload.nodes.map((n) => [n.id, n]));
  const leafValues = payload.nodes.map((n) => nodeValue(n, variant)).filter((v) => v !== null);
  const color = colorScale({ domain: [Math.min(0, ...leafValues), Math.max(1e-9, ...leafValues)] });

  const edgeEls = payload.edges.map((e) => {
    const a = pos[e.source];
    const b = pos[e.target];
    const on = highlight.has(e.id);
    const label = edgeLabel(e, mode);
    const lines = label.length;
    const t = e.kind === "policy" || b.y - a.y <= 0
      ? 0.5
      : Math.max(0.5, 1 - (LABEL_ABOVE + LABEL_LINE * (lines - 1) + 4) / (b.y - a.y));
    const mx = round(a.x + (b.x - a.x) * t, 2);
    const my = e.kind === "policy" ? round(a.y + (b.y - a.y) * t, 2) : round(b.y - LABEL_ABOVE - LABEL_LINE * (lines - 1), 2);
    return h(
      "g",
      {
        "data-testid": `backup-edge-${e.id}`,
        "data-edge": e.id,
        "data-kind": e.kind,
        "data-pi": e.pi,
        "data-p": e.p,
        "data-reward": e.reward,
        "data-highlight": on ? "true" : "false",
        class: "rlf-backup-edge",
      },
      h("line", {
        x1: a.x, y1: a.y, x2: b.x, y2: b.y,
        stroke: on ? ROLE_COLORS.primary : ROLE_COLORS.muted,
        "stroke-width": on ? 3 : 1.25,
        "stroke-dasharray": on ? null : e.kind === "policy" && mode === "optimality" ? "4 3" : null,
      }),
      label.length
        ? h(
            "text",
            { x: mx, y: my, "text-anchor": "middle", "font-size": 10, fill: ROLE_COLORS.ink, "paint-order": "stroke", stroke: "#FFFFFF", "stroke-width": 3, "data-testid": `backup-edge-label-${e.id}` },
            label.map((part, i) => h("tspan", { x: mx, dy: i ? "1.1em" : null }, part)),
          )
        : null,
    );
  });

  // Optimality: the textbook's arc across the branches that are maxed over.
  const arcs = [];
  if (mode === "optimality") {
    const groups = new Map();
    for (const e of payload.edges) {
      if (e.kind !== "policy") continue;
      if (!groups.has(e.source)) groups.set(e.source, []);
      groups.get(e.source).push(e);
    }
    for (const [src, es] of groups) {
      if (es.length < 2) continue;
      const a = pos[src];
      const first = pos[es[0].target];
      const last = pos[es[es.length - 1].target];
      const t = 0.6;
      const x0 = round(a.x + (first.x - a.x) * t, 2);
      const y0 = round(a.y + (first.y - a.y) * t, 2);
      const x1 = round(a.x + (last.x - a.x) * t, 2);
      const y1 = round(a.y + (last.y - a.y) * t, 2);
      arcs.push(
        h("path", { d: `M${x0},${y0}Q${a.x},${round(y0 + (y0 - a.y) * 0.45, 2)} ${x1},${y1}`, fill: "none", stroke: ROLE_COLORS.ink, "stroke-width": 1.5, "data-testid": `backup-max-arc-${src}` }),
        h("text", { x: round(x1 + 6, 2), y: round(y1 + 4, 2), "font-size": 10, "font-style": "italic" }, "max"),
      );
    }
  }

  const nodeEls = payload.nodes.map((n) => {
    const { x, y } = pos[n.id];
    const value = nodeValue(n, variant);
    const isRoot = n.id === payload.root;
    const fill = value === null ? "#FFFFFF" : color(value);
    const valueText = value === null ? (n.terminal ? "terminal" : "") : formatCompact(value);
    const prefix = n.label;
    const aria =
      n.kind === "state"
        ? `state ${n.label}${n.terminal ? ", terminal" : ""}${value === null ? "" : `, value ${formatCompact(value)}`}`
        : `action ${n.label}${value === null ? "" : `, value ${formatCompact(value)}`}`;
    const shape =
      n.kind === "state"
        ? n.terminal
          ? h("rect", { x: x - 14, y: y - 14, width: 28, height: 28, fill: ROLE_COLORS.terminal, stroke: ROLE_COLORS.ink, "stroke-width": isRoot ? 3 : 1.5 })
          : h("circle", { cx: x, cy: y, r: isRoot ? 18 : 14, fill, stroke: ROLE_COLORS.ink, "stroke-width": isRoot ? 3 : 1.5 })
        : h("circle", { cx: x, cy: y, r: isRoot ? 9 : 6, fill: ROLE_COLORS.ink });
    return h(
      "g",
      {
        "data-testid": `backup-node-${n.id}`,
        "data-node": n.id,
        "data-kind": n.kind,
        "data-value": value === null ? null : round(value),
        role: "img",
        "aria-label": aria,
        class: "rlf-backup-node",
      },
      h("title", {}, aria),
      shape,
      h(
        "text",
        { x, y: n.kind === "state" ? y + (isRoot ? 34 : 28) : y + 18, "text-anchor": "middle", "font-size": 11, fill: ROLE_COLORS.ink, "font-weight": isRoot ? "bold" : null, "aria-hidden": "true" },
        prefix,
      ),
      valueText
        ? h(
            "text",
            {
              x, y: n.kind === "state" ? y + (isRoot ? 48 : 41) : y + 31, "text-anchor": "middle", "font-size": 10,
              fill: ROLE_COLORS.ink, "aria-hidden": "true", "data-testid": `backup-node-value-${n.id}`, "data-value": value === null ? null : round(value),
            },
            valueText,
          )
        : null,
    );
  });

  const title = `${payload.title} — ${mode === "expectation" ? "expectation (Σ)" : "optimality (max)"}`;
  const result = variant.result;
  const svg = h(
    "svg",
    {
      xmlns: "http://www.w3.org/2000/svg",
      viewBox: `0 0 ${width} ${height}`,
      width,
      height,
      role: "img",
      "aria-label": `${title}. Result ${symbol} = ${formatCompact(result, 4)} (was ${formatCompact(payload.old_value, 4)}), gamma ${formatCompact(payload.gamma)}.`,
      "data-testid": "backup-svg",
      "data-mode": mode,
      "font-family": FONT,
    },
    // top left: a diagram wider than a phone scrolls sideways, and its start is what shows
    h("text", { x: 8, y: 18, "font-size": 12, "text-anchor": "start", "aria-hidden": "true", "data-testid": "backup-gamma", "data-value": payload.gamma }, `γ = ${formatCompact(payload.gamma)}`),
    h("g", { "aria-hidden": "true" }, edgeEls, arcs),
    h("g", {}, nodeEls),
  );

  const lines = variant.lines.map((ln, i) => {
    const last = i === variant.lines.length - 1;
    const sep = ln.op === "max" ? ", " : " + ";
    const terms = ln.terms.flatMap((t, k) => [
      k ? sep : null,
      h(
        "span",
        { "data-testid": `backup-term-${i}-${k}`, "data-value": t.value, "data-edge": t.edge, class: "rlf-backup-term", title: `= ${formatCompact(t.value, 4)}${t.terminal ? " (terminal: no bootstrap)" : ""}` },
        t.expr,
      ),
    ]);
    return h(
      "li",
      { "data-testid": `backup-line-${i}`, "data-value": ln.value, "data-node": ln.node, style: last ? "font-weight:bold" : null },
      h("span", { class: "rlf-backup-lhs" }, `${ln.lhs} = `),
      ln.op === "max" ? "max(" : null,
      terms.length ? terms : "0",
      ln.op === "max" ? ")" : null,
      " = ",
      h("span", last ? { "data-testid": "backup-result", "data-value": result } : { "data-testid": `backup-line-value-${i}`, "data-value": ln.value }, formatCompact(ln.value, 4)),
    );
  });
  const arithmetic = h(
    "div",
    { "data-testid": "backup-arithmetic", "data-mode": mode, style: `font-family:ui-monospace,Menlo,Consolas,monospace;font-size:13px;overflow-wrap:anywhere` },
    h("p", { "data-testid": "backup-formula", style: "margin:4px 0" }, variant.formula),
    h("ol", { style: "margin:4px 0;padding-left:2.6em" }, lines),
    h(
      "p",
      { style: "margin:4px 0" },
      `Result: ${symbol} = `,
      h("strong", { "data-testid": "backup-result-summary", "data-value": result }, formatCompact(result, 4)),
      ` (was ${formatCompact(payload.old_value, 4)}; γ = ${formatCompact(payload.gamma)}; policy: ${payload.policy})`,
    ),
  );
  const other = MODES.find((m) => m !== mode);
  const summary =
    `${title}. ${variant.lines.map((l) => l.text).join(". ")}. ` +
    `Result ${formatCompact(result, 4)}; the ${other} backup gives ${formatCompact(payload.variants[other].result, 4)}.`;
  return {
    mode,
    title, // drawn by the renderer as an HTML heading (it wraps; in the SVG it ran under γ)
    width,
    height,
    svg,
    arithmetic,
    result,
    summary,
    text: srSummary({ testid: "backup-summary", summary }),
  };
}

// --------------------------------------------------------------- value-iteration sweep

export function buildValueIterationSweepSpec(payload, options = {}) {
  validatePayload(payload, "value-iteration-sweep");
  const n = payload.steps.length;
  const step = Math.min(Math.max(0, options.step ?? 0), Math.max(0, n - 1));
  const st = payload.steps[step] ?? null;
  const nStates = payload.v_before.length;
  const [rows, cols] = payload.shape ?? [1, nStates];
  const size = options.cellSize ?? 48;
  const values = st ? st.values_after : payload.v_after;
  const lo = Math.min(...payload.v_before, ...payload.v_after);
  const hi = Math.max(...payload.v_before, ...payload.v_after);
  const color = colorScale({ domain: [lo, hi > lo ? hi : lo + 1] });
  const cells = [];
  for (let s = 0; s < nStates; s++) {
    const r = Math.floor(s / cols);
    const c = s % cols;
    const current = st && st.state === s;
    const fill = payload.terminal[s] ? ROLE_COLORS.terminal : color(values[s]);
    cells.push(
      h(
        "g",
        { "data-testid": `sweep-cell-${s}`, "data-state": s, "data-value": values[s], "data-current": current ? "true" : "false" },
        h("rect", { x: c * size, y: 22 + r * size, width: size, height: size, fill, stroke: current ? ROLE_COLORS.highlight : "#FFFFFF", "stroke-width": current ? 4 : 1 }),
        h("text", { x: c * size + size / 2, y: 22 + r * size + size / 2 + 4, "text-anchor": "middle", "font-size": 11, fill: textColorOn(fill) }, payload.terminal[s] ? "T" : formatNumber(values[s], 2)),
        current ? h("text", { x: c * size + 4, y: 22 + r * size + 12, "font-size": 10, fill: textColorOn(fill), "font-weight": "bold" }, "▶") : null,
      ),
    );
  }
  const label = st
    ? `Backup ${step + 1} of ${n}: state ${st.state}, ${formatCompact(st.old, 4)} → ${formatCompact(st.new, 4)}`
    : "No backups in this sweep";
  const grid = h(
    "svg",
    {
      xmlns: "http://www.w3.org/2000/svg",
      viewBox: `0 0 ${cols * size} ${rows * size + 22}`,
      width: cols * size,
      height: rows * size + 22,
      role: "img",
      "aria-label": `${payload.title}. ${label}. Values after this backup: ${values.map((v, s) => `s${s} ${formatNumber(v, 3)}`).join(", ")}.`,
      "data-testid": "sweep-grid",
      "data-step": step,
      "font-family": FONT,
    },
    h("text", { x: 0, y: 15, "font-size": 12, "font-weight": "bold", "aria-hidden": "true" }, `${payload.in_place ? "in place" : "synchronous"} · γ = ${formatCompact(payload.gamma)} · Δ = ${formatCompact(payload.delta, 4)}`),
    h("g", { "aria-hidden": "true" }, cells),
  );
  const backup = st ? buildBackupDiagramSpec(st.backup, { ...options, mode: options.mode ?? "optimality" }) : null;
  return {
    step,
    nSteps: n,
    state: st ? st.state : null,
    label,
    grid,
    backup,
    summary: `${payload.title}. ${label}.`,
    text: srSummary({
      testid: "sweep-summary",
      summary: `${payload.title}: ${n} backups, largest change ${formatCompact(payload.delta, 4)}. ${label}.`,
      header: ["backup", "state", "old", "new"],
      rows: payload.steps.map((s, i) => [String(i + 1), String(s.state), formatCompact(s.old, 4), { text: formatCompact(s.new, 4), testid: `sweep-sr-new-${i}`, value: s.new }]),
    }),
  };
}

