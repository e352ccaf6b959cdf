// The front end of rlf.viz.GridWorldWidget (an anywidget): the site's own Q-table heatmap and
// backup diagram, plus the controls that drive the learner in the kernel. Nothing is computed
// here: every number comes from the model's state (payloads of the rlf.viz schemas) and every
// control sends a command ({cmd: ...}) that the kernel answers by updating that state.
// Built into one ES module (rlf/viz/static/widget.js in the wheel) by vite.widget.config.js.
import { renderBackupDiagram } from "../viz/backup-diagram/backup-diagram.js";
import { renderQTable } from "../viz/q-table/q-table.js";
import { formatNumber } from "../viz/shared/format.js";
import { validatePayload } from "../viz/shared/schema.js";
import { channel, limitOf, make, showStatus, statusLines, toolbar, viewSpec, widgetRoot, wireView } from "./common.js";

const ACTIONS = ["left", "down", "right", "up"];
const ALGORITHMS = [["q_learning", "Q-learning"], ["sarsa", "SARSA"], ["expected_sarsa", "Expected SARSA"]];
const TOOLS = [
  { value: "inspect", label: "Inspect the state" },
  { value: "H", label: "Paint a hole" },
  { value: "F", label: "Paint ice" },
  { value: "G", label: "Paint a goal" },
];
// the sliders' ranges are the kernel's (the widget spec), like every other number here
const SLIDERS = [
  { name: "alpha", label: "α (step size)" },
  { name: "epsilon", label: "ε (exploration)" },
  { name: "gamma", label: "γ (discount)" },
];
const fmt = (x) => formatNumber(x, 3); // never "-0.000"

export function renderGridWorldWidget({ model, el }) {
  const doc = el.ownerDocument;
  const spec = viewSpec(model, "gridworld");
  const { root, id } = widgetRoot(doc, { kind: "gridworld", testid: "gridworld-widget", label: "Tabular learning on a FrozenLake map" });

  // controls
  const { status, error } = statusLines(doc, "gw");
  const link = channel(model, error);
  const send = link.send;
  const { bar, buttons } = toolbar(doc, {
    label: "Training", prefix: "gw", send, model,
    items: [["step", "Step 1 episode", { cmd: "step" }], ["train", "Train", { cmd: "train" }], ["play", "Play", null], ["reset", "Reset", { cmd: "reset" }]],
  });
  const sliders = make(doc, "div", { style: "display:flex;flex-wrap:wrap;gap:4px 16px;margin:0 0 6px" });
  const inputs = {};
  for (const s of SLIDERS) {
    const wrap = make(doc, "div", { style: "display:flex;align-items:center;gap:6px" });
    const { min, max, step } = limitOf(spec, s.name);
    const input = make(doc, "input", { type: "range", id: `${id}-${s.name}`, min, max, step, "data-testid": `gw-${s.name}` });
    const label = make(doc, "label", { for: `${id}-${s.name}` }, s.label);
    const out = make(doc, "output", { for: `${id}-${s.name}`, "data-testid": `gw-${s.name}-value`, style: "min-width:3em;font-variant-numeric:tabular-nums" });
    input.addEventListener("input", () => (out.textContent = formatNumber(Number(input.value), 2)));
    // "change" fires once the student lets go (or per key press): one retrain per setting
    input.addEventListener("change", () => send({ cmd: "configure", [s.name]: Number(input.value) }));
    inputs[s.name] = { input, out };
    wrap.append(label, input, out);
    sliders.appendChild(wrap);
  }
  const algoWrap = make(doc, "div", { style: "display:flex;align-items:center;gap:6px" });
  const algo = make(doc, "select", { id: `${id}-algorithm`, "data-testid": "gw-algorithm" });
  for (const [value, text] of ALGORITHMS) algo.appendChild(make(doc, "option", { value }, text));
  algo.addEventListener("change", () => send({ cmd: "configure", algorithm: algo.value }));
  algoWrap.append(make(doc, "label", { for: `${id}-algorithm` }, "Algorithm"), algo);
  sliders.appendChild(algoWrap);
  const toolWrap = make(doc, "fieldset", { style: "border:0;padding:0;margin:0 0 6px;display:flex;flex-wrap:wrap;gap:4px 12px" });
  toolWrap.appendChild(make(doc, "legend", { style: "padding:0;margin:0 8px 0 0;float:left" }, "A click on a cell:"));
  let tool = "inspect";
  for (const t of TOOLS) {
    const r = make(doc, "input", { type: "radio", name: `${id}-tool`, id: `${id}-tool-${t.value}`, value: t.value, "data-testid": `gw-tool-${t.value}` });
    if (t.value === tool) r.checked = true;
    r.addEventListener("change", () => (tool = r.value));
    const l = make(doc, "label", { for: `${id}-tool-${t.value}` }, t.label);
    const w = make(doc, "span");
    w.append(r, l);
    toolWrap.appendChild(w);
  }

  const tableError = make(doc, "div", { "data-testid": "gw-table-error", role: "alert", style: "color:#A0410D;margin:2px 0" });
  // the table, then the selected state under it: a backup diagram needs the full width (about
  // 830 px for FrozenLake's three outcomes); narrower, it scrolls sideways inside its own box
  const layout = make(doc, "div", { style: "display:flex;flex-direction:column;gap:8px;align-items:flex-start" });
  const tableBox = make(doc, "div", { style: "min-width:0;max-width:100%" });
  const detailBox = make(doc, "div", { "data-testid": "gw-detail", style: "min-width:0;max-width:100%;width:100%" });
  layout.append(tableBox, detailBox);
  root.append(bar, sliders, toolWrap, status, error, tableError, layout);
  el.replaceChildren(root);

  let table = null;
  let backup = null;
  function onSelect(state) {
    if (tool === "inspect") send({ cmd: "select", state });
    else send({ cmd: "paint", state, letter: tool });
  }

  function drawTable() {
    const text = model.get("payload");
    if (!text) return; // the kernel has not sent its first state yet
    try {
      const payload = JSON.parse(text);
      validatePayload(payload);
      const opts = { onSelect, selected: model.get("selected") };
      if (table) table.update(payload, opts);
      else table = renderQTable(tableBox, payload, opts);
      tableError.textContent = "";
    } catch (err) {
      tableError.textContent = `Cannot draw the Q-table: ${err.message}`;
      console.error(err);
    }
  }

  function drawDetail() {
    const d = JSON.parse(model.get("detail") || "{}");
    if (!Number.isInteger(d.state)) {
      detailBox.replaceChildren(make(doc, "p", { "data-testid": "gw-detail-empty" }, "Click a state (or focus it and press Enter) to see its Q-values and its backup."));
      backup = null;
      return;
    }
    const head = make(doc, "p", { "data-testid": "gw-detail-text", style: "margin:0 0 4px" });
    const qs = d.q.map((v, a) => `${ACTIONS[a] ?? a} ${fmt(v)}`).join(", ");
    head.textContent = d.terminal
      ? `State ${d.state} ends the episode: its Q-values stay 0.`
      : `State ${d.state}: Q = ${qs}. Greedy: ${ACTIONS[d.action]}. Optimality backup of Q(s${d.state}, ${ACTIONS[d.action]}) under the true model = ${fmt(d.target)}; Bellman optimality error ${fmt(d.error)}.`;
    head.setAttribute("data-state", String(d.state));
    head.setAttribute("data-target", String(d.target));
    head.setAttribute("data-q", d.q.join(","));
    const box = make(doc, "div");
    detailBox.replaceChildren(head, box);
    backup = d.backup ? renderBackupDiagram(box, d.backup) : null;
  }

  function drawControls() {
    for (const s of SLIDERS) {
      const v = model.get(s.name);
      if (doc.activeElement !== inputs[s.name].input) inputs[s.name].input.value = String(v);
      inputs[s.name].out.textContent = formatNumber(Number(v), 2);
    }
    if (doc.activeElement !== algo && model.get("algorithm")) algo.value = model.get("algorithm");
    const running = model.get("running");
    buttons.play.textContent = running ? "Pause" : "Play";
    buttons.train.textContent = `Train ${model.get("chunk")} episodes`;
    // 12 updates a second would flood a screen reader: the status is announced when Play stops
    status.setAttribute("aria-live", running ? "off" : "polite");
    showStatus(model.get("status"), status, error);
    root.setAttribute("data-episodes", String(model.get("episodes")));
    root.setAttribute("data-ack", String(model.get("ack")));
  }

  // for tests and the benchmark: data-updates and the interaction-to-redraw times in ms
  return wireView({
    model, root, link,
    parts: spec.parts,
    draw: { table: drawTable, detail: drawDetail, controls: drawControls },
    teardown: () => {
      table?.destroy();
      backup?.destroy();
    },
  });
}
