// Backup-diagram explorer: pick a state of a small MDP, see its V or Q backup term by term
// (expectation or optimality), apply value-iteration sweeps, step through the next sweep.
// Every number comes from rlf.playground (rlf.viz.backup_payload, rlf.tabular) in the worker.
import { renderBackupDiagram, renderValueIterationSweep } from "../viz/index.js";
import { cividis, ROLE_COLORS } from "../viz/shared/palette.js";
import { createCellGrid } from "./cell-grid.js";
import { announcer, fmt, numberFrom, reporter, serialiser, startPython } from "./common.js";

const py = startPython();
const say = announcer();
const $ = (id) => document.getElementById(id);
let info = null;
let v = [];
let sweeps = 0;
let state = 0;
let mode = "expectation";
let diagram = null;
let sweepHandle = null;

const exclusive = serialiser();
const report = reporter(say);

const picker = createCellGrid($("picker"), {
  label: "States. Arrow keys move, Enter or Space shows the backup of that state.",
  testid: "state",
  onActivate: (r, c) => {
    state = r * info.shape[1] + c;
    drawPicker();
    show().then(() => say(`Backup of state s${state} shown.`));
  },
});

function drawPicker() {
  const [rows, cols] = info.shape;
  const lo = Math.min(...v);
  const hi = Math.max(...v);
  picker.render(rows, cols, (r, c) => {
    const s = r * cols + c;
    const terminal = info.terminal[s];
    const fill = terminal ? ROLE_COLORS.terminal : cividis(hi > lo ? (v[s] - lo) / (hi - lo) : 0.5);
    const label = info.labels[s] && info.labels[s] !== "." ? ` (${info.labels[s]})` : "";
    return {
      text: `s${s}`,
      sub: terminal ? `${info.labels[s] || "end"}` : `${info.labels[s] && info.labels[s] !== "." ? `${info.labels[s]} ` : ""}${fmt(v[s], 2)}`,
      sr: `, state s${s}${label}, row ${r + 1}, column ${c + 1}${terminal ? ", terminal" : ""}: V = ${fmt(v[s], 4)}`,
      fill,
      selected: s === state,
      data: { value: String(v[s]) },
    };
  });
}

function kind() {
  return document.querySelector("input[name=kind]:checked").value;
}

async function show() {
  const out = await exclusive(() => py.call("backup_view", {
    state, kind: kind(), action: Number($("action").value) || 0, mode, policy: $("policy").value,
  }));
  $("backup-viz").dataset.state = String(state);
  $("backup-viz").dataset.expectation = String(out.payload.variants.expectation.result);
  $("backup-viz").dataset.optimality = String(out.payload.variants.optimality.result);
  if (diagram) diagram.destroy();
  $("backup-viz").replaceChildren();
  diagram = renderBackupDiagram($("backup-viz"), out.payload, { mode });
}

function showV(out, message) {
  v = out.v;
  sweeps = out.sweeps;
  $("v-info").dataset.sweeps = String(sweeps);
  $("v-info").dataset.v = JSON.stringify(v);
  $("v-info").textContent = sweeps
    ? `V after ${sweeps} value-iteration sweep${sweeps === 1 ? "" : "s"}${out.converged ? " (converged)" : ""}${out.delta !== undefined ? `; last max |ΔV| = ${out.delta.toExponential(2)}` : ""}.`
    : "V = 0 (no sweeps).";
  drawPicker();
  if (message) say(message);
}

async function load() {
  try {
    const model = $("mdp").value;
    const g = $("gamma").value === "" ? null : numberFrom("gamma", null);
    info = await exclusive(() => py.call("backup_new", { model, gamma: g }));
    $("gamma").value = String(info.gamma);
    state = Math.min(state, info.n_states - 1);
    $("action").replaceChildren(...info.actions.map((a, i) => {
      const o = document.createElement("option");
      o.value = String(i);
      o.textContent = a;
      return o;
    }));
    showV({ v: Array(info.n_states).fill(0), sweeps: 0 });
    sweepHandle?.destroy();
    sweepHandle = null;
    $("sweep-viz").replaceChildren();
    await show();
    say(`Loaded ${info.title}, γ = ${info.gamma}. V = 0.`);
  } catch (err) {
    report(err);
  }
}

async function sweep(n) {
  try {
    const out = await exclusive(() => py.call("backup_sweep", { sweeps: n }));
    showV(out, `Applied ${n} sweep${n === 1 ? "" : "s"}: V after ${out.sweeps} sweeps${out.converged ? ", converged" : ""}.`);
    await show();
    if (sweepHandle) await showSweep();
  } catch (err) {
    report(err);
  }
}

async function showSweep() {
  const out = await exclusive(() => py.call("backup_sweep_payload", { in_place: $("in-place").checked }));
  sweepHandle?.destroy();
  $("sweep-viz").replaceChildren();
  sweepHandle = renderValueIterationSweep($("sweep-viz"), out.payload, { mode: "optimality" });
  $("sweep-viz").dataset.delta = String(out.payload.delta);
}

async function main() {
  const controls = ["load", "sweep", "sweep10", "reset", "show-sweep"];
  for (const id of controls) $(id).disabled = true;
  try {
    await py.ready;
  } catch (err) {
    return say(`Python could not start: ${err.message}`);
  }
  const models = await py.call("backup_models");
  for (const m of models) {
    const o = document.createElement("option");
    o.value = m.id;
    o.textContent = m.title;
    $("mdp").appendChild(o);
  }
  $("mdp").addEventListener("change", () => {
    $("gamma").value = String(models.find((m) => m.id === $("mdp").value).gamma);
  });
  $("gamma").value = String(models[0].gamma);
  $("load").addEventListener("click", load);
  $("sweep").addEventListener("click", () => sweep(1));
  $("sweep10").addEventListener("click", () => sweep(10));
  $("reset").addEventListener("click", async () => {
    try {
      showV(await exclusive(() => py.call("backup_reset")), "V reset to 0.");
      await show();
      if (sweepHandle) await showSweep();
    } catch (err) {
      report(err);
    }
  });
  for (const el of document.querySelectorAll("input[name=kind]")) el.addEventListener("change", () => show().catch(report));
  $("action").addEventListener("change", () => show().catch(report));
  $("policy").addEventListener("change", () => show().catch(report));
  $("backup-viz").addEventListener("rlf-viz-mode", (e) => {
    mode = e.detail.mode;
    say(`${mode === "expectation" ? "Expectation (Σ over π)" : "Optimality (max over actions)"} backup: ${fmt(Number($("backup-viz").dataset[mode]), 4)}.`);
  });
  $("show-sweep").addEventListener("click", () => showSweep().then(() => say("Next sweep shown: use Previous/Next or the slider to step through it.")).catch(report));
  $("in-place").addEventListener("change", () => sweepHandle && showSweep().catch(report));
  for (const id of controls) $(id).disabled = false;
  await load();
  document.body.dataset.ready = "true";
}

main().catch(report);
