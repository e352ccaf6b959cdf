// The front end of rlf.viz.BanditWidget: a k-armed bandit pulled by hand (the arm buttons, or a
// click on a bar) or by a strategy (1, 10, or Play), the true means revealed on demand, and
// every strategy compared on a testbed of problems like this one. Every number is the kernel's
// (rlf.viz.bandit/1 and rlf.viz.learning-curve/1 payloads); the charts are the site's own
// renderers. Plotly comes from the course site (see findPlotly); without it the arms are a table.
import { renderBanditArms } from "../viz/bandit-arms/bandit-arms.js";
import { renderLearningCurve } from "../viz/learning-curve/learning-curve.js";
import { emit } from "../viz/shared/dom.js";
import { formatNumber } from "../viz/shared/format.js";
import { validatePayload } from "../viz/shared/schema.js";
import { button, channel, findPlotly, latestDraw, make, parseJSON, showStatus, statusLines, toolbar, viewSpec, widgetRoot, wireView } from "./common.js";

// Without Plotly (a Jupyter front end off the course site): the same numbers, as a table with
// one pull button per arm. Keeps the handle shape of renderBanditArms.
function renderArmsTable(el, payload) {
  const doc = el.ownerDocument;
  const box = make(doc, "div", { "data-testid": "bandit-arms-table" });
  el.appendChild(box);
  function draw(p) {
    const note = make(doc, "p", { style: "margin:2px 0" }, `${p.title} (t = ${p.t}). The charts need the course site; here are the numbers.`);
    const table = make(doc, "table", { style: "border-collapse:collapse" });
    const head = ["arm", "pulls N(a)", "estimate Q(a)"];
    if (p.ucb_bonus) head.push("UCB bonus");
    if (p.true_means) head.push("true mean");
    head.push("");
    const tr = make(doc, "tr");
    for (const h of head) tr.appendChild(make(doc, "th", { scope: "col", style: "text-align:left;padding:2px 8px" }, h));
    table.appendChild(tr);
    p.arm_names.forEach((name, a) => {
      const row = make(doc, "tr");
      const cells = [name, String(p.counts[a]), formatNumber(p.estimates[a], 3)];
      if (p.ucb_bonus) cells.push(formatNumber(p.ucb_bonus[a], 3));
      if (p.true_means) cells.push(formatNumber(p.true_means[a], 3) + (a === p.optimal_arm ? " (best)" : ""));
      for (const c of cells) row.appendChild(make(doc, "td", { style: "padding:2px 8px" }, c));
      const b = button(doc, `Pull ${name}`, `bandit-pull-${a}`);
      b.setAttribute("data-arm", String(a));
      b.addEventListener("click", () => emit(el, "pull", { arm: a }));
      const td = make(doc, "td");
      td.appendChild(b);
      row.appendChild(td);
      table.appendChild(row);
    });
    box.replaceChildren(note, table);
    box.setAttribute("data-t", String(p.t));
  }
  draw(payload);
  return { element: box, update: async (p) => draw(p), destroy: () => box.remove() };
}

export function renderBanditWidget({ model, el }) {
  const doc = el.ownerDocument;
  const spec = viewSpec(model, "bandit");
  const { root, id } = widgetRoot(doc, { kind: "bandit", testid: "bandit-widget", label: "A multi-armed bandit to pull by hand or by a strategy" });

  const { status, error } = statusLines(doc, "bd");
  const link = channel(model, error);
  const send = link.send;

  const { bar, buttons } = toolbar(doc, {
    label: "Let the strategy pull", prefix: "bd", send, model,
    items: [["agent", "Strategy pulls once", { cmd: "agent", n: 1 }], ["agent10", "Strategy pulls 10 times", { cmd: "agent", n: 10 }], ["play", "Play", null], ["reset", "Start again", { cmd: "reset" }]],
  });
  const settings = make(doc, "div", { style: "display:flex;flex-wrap:wrap;gap:6px 16px;align-items:center;margin:0 0 6px" });
  const strategySel = make(doc, "select", { id: `${id}-strategy`, "data-testid": "bd-strategy" });
  const param = make(doc, "input", { type: "number", id: `${id}-param`, style: "width:5em", "data-testid": "bd-param" });
  const paramLabel = make(doc, "label", { for: `${id}-param` }, "parameter");
  // a strategy's parameter: its name and range come with the kernel's strategy list
  const showParam = (s) => {
    param.disabled = !s?.param;
    param.hidden = !s?.param;
    paramLabel.textContent = s?.param ?? "no parameter";
    for (const k of ["min", "max", "step"]) {
      if (s?.[k] === undefined) param.removeAttribute(k);
      else param.setAttribute(k, String(s[k]));
    }
  };
  const apply = button(doc, "Use this strategy", "bd-apply");
  apply.addEventListener("click", () => {
    const p = param.disabled || param.value === "" ? null : Number(param.value);
    send({ cmd: "configure", strategy: strategySel.value, param: p });
  });
  strategySel.addEventListener("change", () => {
    const s = strategies().find((x) => x.id === strategySel.value);
    showParam(s);
    param.value = s?.default == null ? "" : String(Number(s.default.toFixed(3)));
  });
  const reveal = make(doc, "input", { type: "checkbox", id: `${id}-reveal`, "data-testid": "bd-reveal" });
  reveal.addEventListener("change", () => send({ cmd: "reveal", on: reveal.checked }));
  const wrap = (...nodes) => {
    const w = make(doc, "span", { style: "display:flex;align-items:center;gap:6px" });
    w.append(...nodes);
    return w;
  };
  settings.append(
    wrap(make(doc, "label", { for: `${id}-strategy` }, "Strategy"), strategySel),
    wrap(paramLabel, param),
    apply,
    wrap(reveal, make(doc, "label", { for: `${id}-reveal` }, "Show the true means")),
  );
  const armsBox = make(doc, "div", { "data-testid": "bd-arms", style: "min-width:0;max-width:100%" });
  armsBox.addEventListener("pull", (e) => {
    e.stopPropagation?.();
    send({ cmd: "pull", arm: e.detail.arm });
  });
  const cmpBar = make(doc, "div", { style: "display:flex;flex-wrap:wrap;gap:6px;align-items:center;margin:10px 0 4px" });
  const cmpButton = button(doc, "Compare every strategy", "bd-compare");
  cmpButton.addEventListener("click", () => send({ cmd: "compare" }));
  const cmpNote = make(doc, "span", { "data-testid": "bd-compare-note" });
  cmpBar.append(cmpButton, cmpNote);
  const cmpTable = make(doc, "div", { "data-testid": "bd-summary" });
  const cmpBox = make(doc, "div", { "data-testid": "bd-curves", style: "min-width:0;max-width:100%" });
  root.append(bar, settings, status, error, armsBox, cmpBar, cmpTable, cmpBox);
  el.replaceChildren(root);

  const strategies = () => parseJSON(model.get("strategies"), []);
  let Plotly;
  const plotly = findPlotly(doc.defaultView).then((p) => (Plotly = p));
  let arms = null;
  let curves = null;
  const failed = (err) => {
    error.textContent = `Cannot draw: ${err.message}`;
    console.error(err);
  };

  // Plotly's redraws are async: each chart redraws one at a time, pushes that arrive meanwhile
  // become one more redraw of the newest state
  const drawArms = latestDraw(async () => {
    const text = model.get("payload");
    if (!text) return;
    await plotly;
    const payload = JSON.parse(text);
    validatePayload(payload);
    const focused = doc.activeElement?.getAttribute?.("data-testid");
    if (arms) await arms.update(payload);
    else arms = Plotly ? await renderBanditArms(armsBox, payload, { plotly: Plotly }) : renderArmsTable(armsBox, payload);
    if (focused && root.contains(doc.activeElement) === false) armsBox.querySelector(`[data-testid="${focused}"]`)?.focus();
    armsBox.setAttribute("data-t", String(payload.t));
    armsBox.setAttribute("data-counts", payload.counts.join(","));
    armsBox.setAttribute("data-estimates", payload.estimates.join(","));
  }, failed);

  function drawCurves() {
    const summary = parseJSON(model.get("summary"), []);
    if (!summary.length) {
      cmpNote.textContent = "Runs each strategy on many problems like this one (the same problems for each).";
      cmpTable.replaceChildren();
      return;
    }
    const table = make(doc, "table", { style: "border-collapse:collapse;margin:4px 0" });
    const caption = make(doc, "caption", { style: "text-align:left;font-weight:600" }, "Every strategy on the same problems");
    const head = make(doc, "tr");
    for (const h of ["strategy", "final regret", "% optimal, last tenth"]) head.appendChild(make(doc, "th", { scope: "col", style: "text-align:left;padding:2px 8px" }, h));
    table.append(caption, head);
    for (const s of summary) {
      const tr = make(doc, "tr", { "data-testid": `bd-summary-${s.id}`, "data-regret": String(s.final_regret) });
      tr.appendChild(make(doc, "th", { scope: "row", style: "text-align:left;padding:2px 8px" }, s.name));
      tr.appendChild(make(doc, "td", { style: "padding:2px 8px" }, formatNumber(s.final_regret, 1)));
      tr.appendChild(make(doc, "td", { style: "padding:2px 8px" }, `${formatNumber(s.pct_optimal_last, 1)}%`));
      table.appendChild(tr);
    }
    cmpTable.replaceChildren(table);
    cmpNote.textContent = "";
    if (model.get("curves")) drawCurveChart();
  }

  const drawCurveChart = latestDraw(async () => {
    await plotly;
    const text = model.get("curves");
    if (!Plotly || !text) return; // without Plotly the table carries the comparison
    const payload = JSON.parse(text);
    validatePayload(payload);
    curves?.destroy();
    cmpBox.replaceChildren();
    curves = await renderLearningCurve(cmpBox, payload, { plotly: Plotly, height: 520 });
  }, failed);

  function drawControls() {
    const list = strategies();
    if (strategySel.childNodes.length !== list.length) {
      strategySel.replaceChildren(...list.map((s) => make(doc, "option", { value: s.id }, s.title)));
    }
    const current = list.find((s) => s.id === model.get("strategy"));
    if (doc.activeElement !== strategySel) strategySel.value = model.get("strategy");
    if (doc.activeElement !== param) {
      const p = model.get("param");
      showParam(current);
      param.value = current?.param ? String(Number((p >= 0 ? p : current.default).toFixed(3))) : "";
    }
    reveal.checked = Boolean(model.get("revealed"));
    const running = model.get("running");
    buttons.play.textContent = running ? "Pause" : "Play";
    status.setAttribute("aria-live", running ? "off" : "polite");
    showStatus(model.get("status"), status, error);
    root.setAttribute("data-ack", String(model.get("ack")));
    root.setAttribute("data-t", String(model.get("t")));
  }

  return wireView({
    model, root, link,
    parts: spec.parts,
    draw: { arms: drawArms, curves: drawCurves, controls: drawControls },
    settled: () => Promise.all([drawArms.settled(), drawCurveChart.settled()]),
    teardown: () => {
      arms?.destroy();
      curves?.destroy();
    },
  });
}
