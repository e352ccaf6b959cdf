// The front end of rlf.viz.BackupWidget: one Bellman backup, term by term, on a small MDP.
// The student picks a state on the grid (the playgrounds' keyboard grid), V(s) or Q(s, a), the
// policy of the expectation backup, expectation or optimality, and applies value-iteration
// sweeps to the V the backup reads. Every number is the kernel's (rlf.viz.backup/1 from
// rlf.viz.backup_payload); the view only renders it (the site's own backup diagram).
import { createCellGrid } from "../playgrounds/cell-grid.js";
import { renderBackupDiagram } from "../viz/backup-diagram/backup-diagram.js";
import { formatNumber } from "../viz/shared/format.js";
import { cividis, ROLE_COLORS } from "../viz/shared/palette.js";
import { validatePayload } from "../viz/shared/schema.js";
import { channel, make, parseJSON, showStatus, statusLines, toolbar, viewSpec, widgetRoot, wireView } from "./common.js";

const POLICIES = [["uniform", "uniform random"], ["greedy", "greedy w.r.t. the current V"]];

export function renderBackupWidget({ model, el }) {
  const doc = el.ownerDocument;
  const spec = viewSpec(model, "backup");
  const { root, id } = widgetRoot(doc, { kind: "backup", testid: "backup-widget", label: "Bellman backup explorer" });

  const { status, error } = statusLines(doc, "bw");
  const link = channel(model, error);
  const send = link.send;

  const top = make(doc, "div", { style: "display:flex;flex-wrap:wrap;gap:12px 24px;align-items:flex-start;margin:0 0 6px" });
  const pickerBox = make(doc, "div");
  const help = make(doc, "p", { id: `${id}-help`, style: "margin:0 0 4px;max-width:28em" },
    "The grid shows the current V. Click a state, or Tab into the grid, move with the arrow keys and press Enter.");
  const pickerHost = make(doc, "div", { "data-testid": "bw-picker" });
  pickerBox.append(help, pickerHost);
  const picker = createCellGrid(pickerHost, {
    label: "States: Enter or Space backs up the focused state",
    testid: "bw-state",
    onActivate: (r, c) => send({ cmd: "select", state: r * info().shape[1] + c }),
  });
  picker.element.setAttribute("aria-describedby", `${id}-help`);

  const form = make(doc, "fieldset", { style: "border:1px solid #BBB;border-radius:4px;padding:6px 10px;margin:0;display:flex;flex-direction:column;gap:6px" });
  form.appendChild(make(doc, "legend", {}, "The backup"));
  const kindGroup = make(doc, "div", { role: "radiogroup", "aria-label": "Backed-up value", style: "display:flex;gap:12px" });
  const kinds = {};
  for (const [value, text] of [["v", "V(s)"], ["q", "Q(s, a)"]]) {
    const r = make(doc, "input", { type: "radio", name: `${id}-kind`, id: `${id}-kind-${value}`, value, "data-testid": `bw-kind-${value}` });
    r.addEventListener("change", () => r.checked && send({ cmd: "configure", kind: value }));
    const w = make(doc, "span");
    w.append(r, make(doc, "label", { for: `${id}-kind-${value}` }, text));
    kindGroup.appendChild(w);
    kinds[value] = r;
  }
  const actionSel = make(doc, "select", { id: `${id}-action`, "data-testid": "bw-action" });
  actionSel.addEventListener("change", () => send({ cmd: "configure", action: Number(actionSel.value) }));
  const policySel = make(doc, "select", { id: `${id}-policy`, "data-testid": "bw-policy" });
  for (const [value, text] of POLICIES) policySel.appendChild(make(doc, "option", { value }, text));
  policySel.addEventListener("change", () => send({ cmd: "configure", policy: policySel.value }));
  const row = (label, input) => {
    const w = make(doc, "div", { style: "display:flex;align-items:center;gap:6px;flex-wrap:wrap" });
    w.append(make(doc, "label", { for: input.id }, label), input);
    return w;
  };
  form.append(kindGroup, row("Action a (for Q)", actionSel), row("Policy π of the expectation backup", policySel));

  const vBox = make(doc, "fieldset", { style: "border:1px solid #BBB;border-radius:4px;padding:6px 10px;margin:0;display:flex;flex-direction:column;gap:6px" });
  vBox.appendChild(make(doc, "legend", {}, "The V it reads"));
  const { bar } = toolbar(doc, {
    label: "Value iteration", prefix: "bw", send, model,
    items: [["sweep", "1 value-iteration sweep", { cmd: "sweep", n: 1 }], ["sweep10", "10 sweeps", { cmd: "sweep", n: 10 }], ["reset", "Reset V to 0", { cmd: "reset" }]],
  });
  vBox.append(bar, status);
  const side = make(doc, "div", { style: "display:flex;flex-direction:column;gap:8px;flex:1 1 260px;min-width:0;max-width:30em" });
  side.append(form, vBox);
  top.append(pickerBox, side);

  const diagramBox = make(doc, "div", { "data-testid": "bw-diagram", style: "min-width:0;max-width:100%;width:100%" });
  diagramBox.addEventListener("rlf-viz-mode", (e) => {
    if (e.detail?.mode && e.detail.mode !== model.get("mode")) send({ cmd: "configure", mode: e.detail.mode });
  });
  root.append(top, error, diagramBox);
  el.replaceChildren(root);

  let diagram = null;
  const info = () => parseJSON(model.get("info"), { shape: [1, 1], labels: [], actions: [], terminal: [] });

  function drawPicker() {
    const inf = info();
    const v = model.get("v") || [];
    const [rows, cols] = inf.shape;
    const lo = Math.min(...v);
    const hi = Math.max(...v);
    const selected = model.get("state");
    picker.render(rows, cols, (r, c) => {
      const s = r * cols + c;
      const terminal = inf.terminal[s];
      const letter = inf.labels[s] && inf.labels[s] !== "." ? inf.labels[s] : "";
      const fill = terminal ? ROLE_COLORS.terminal : cividis(hi > lo ? (v[s] - lo) / (hi - lo) : 0.5);
      return {
        text: `s${s}`,
        sub: terminal ? letter || "end" : `${letter ? `${letter} ` : ""}${formatNumber(v[s] ?? 0, 2)}`,
        sr: `, state s${s}${letter ? ` (${letter})` : ""}, row ${r + 1}, column ${c + 1}${terminal ? ", terminal" : ""}: V = ${formatNumber(v[s] ?? 0, 4)}`,
        fill,
        selected: s === selected,
        data: { value: String(v[s]) },
      };
    });
  }

  function drawControls() {
    const inf = info();
    const kind = model.get("kind");
    for (const [value, r] of Object.entries(kinds)) r.checked = value === kind;
    if (actionSel.childNodes.length !== inf.actions.length) {
      actionSel.replaceChildren(...inf.actions.map((a, i) => make(doc, "option", { value: String(i) }, a)));
    }
    actionSel.value = String(model.get("action"));
    actionSel.disabled = kind !== "q";
    policySel.value = model.get("policy");
    showStatus(model.get("status"), status, error);
    root.setAttribute("data-ack", String(model.get("ack")));
    root.setAttribute("data-sweeps", String(model.get("sweeps")));
  }

  function drawDiagram() {
    const text = model.get("payload");
    if (!text) return;
    try {
      const payload = JSON.parse(text);
      validatePayload(payload);
      const mode = model.get("mode");
      if (diagram) {
        diagram.update(payload);
        diagram.setMode(mode);
      } else {
        diagram = renderBackupDiagram(diagramBox, payload, { mode });
      }
      diagramBox.setAttribute("data-state", String(payload.state ?? model.get("state")));
      diagramBox.setAttribute("data-expectation", String(payload.variants.expectation.result));
      diagramBox.setAttribute("data-optimality", String(payload.variants.optimality.result));
    } catch (err) {
      error.textContent = `Cannot draw the backup: ${err.message}`;
      console.error(err);
    }
  }

  return wireView({
    model, root, link,
    parts: spec.parts,
    draw: { picker: drawPicker, diagram: drawDiagram, controls: drawControls },
    teardown: () => diagram?.destroy(),
  });
}
