// GridWorld playground: edit a grid, plan (value iteration / policy evaluation) sweep by sweep
// or continuously, learn (Q-learning) episode by episode or continuously. All RL numbers come
// from rlf.playground in the Python worker; this module only wires controls to calls.
import { renderLearningCurve, renderQTable } from "../viz/index.js";
import { ROLE_COLORS } from "../viz/shared/palette.js";
import { createCellGrid } from "./cell-grid.js";
import { announcer, bindRunButton, fmt, numberFrom, reporter, serialiser, startPython } from "./common.js";
import { applyTool, CELL_KINDS, cellLabel, gridSpec, resizeLayout, TOOLS, validateLayout } from "./grid-edit.js";
import { createRunner, SPEEDS } from "./runner.js";

const py = startPython();
const say = announcer();
const $ = (id) => document.getElementById(id);

// Okabe-Ito fills; every kind also has its letter.
const FILLS = { ".": "#FFFFFF", "#": ROLE_COLORS.ink, H: ROLE_COLORS.secondary, X: ROLE_COLORS.accent, G: ROLE_COLORS.positive, S: ROLE_COLORS.primary };
const PARAMS = ["step_cost", "goal_reward", "hole_reward", "penalty_reward", "slip", "gamma", "max_episode_steps"];
const RUN_CONTROLS = ["vi-step", "pe-step", "plan-reset", "ql-step", "ql-reset", "vi-run", "pe-run", "ql-run", "apply", "load-preset", "resize"];

let presets = [];
let layout = ["S.", ".G"];
let tool = "wall";
let planHandle = null;
let learnHandle = null;
let curveHandle = null;

const exclusive = serialiser();

const report = reporter(say);

// ── editor ──
const editor = createCellGrid($("editor"), {
  label: "Grid editor. Arrow keys move, Enter or Space paints the chosen tool.",
  testid: "edit-cell",
  onActivate: (r, c) => {
    const res = applyTool(layout, r, c, tool);
    $("edit-msg").textContent = res.message;
    if (res.changed) {
      layout = res.layout;
      drawEditor();
      rebuild(`Edited: ${res.message}. Values and Q reset.`);
    } else {
      say(res.message);
    }
  },
});

function drawEditor() {
  editor.render(layout.length, layout[0].length, (r, c) => {
    const ch = layout[r][c];
    return { text: ch === "." ? "" : ch, label: cellLabel(layout, r, c), fill: FILLS[ch], data: { cell: ch } };
  });
  $("rows").value = layout.length;
  $("cols").value = layout[0].length;
}

function drawTools() {
  const box = $("tools");
  for (const [name, ch] of Object.entries(TOOLS)) {
    const label = document.createElement("label");
    const input = document.createElement("input");
    input.type = "radio";
    input.name = "tool";
    input.value = name;
    input.checked = name === tool;
    input.setAttribute("data-testid", `tool-${name}`);
    input.addEventListener("change", () => {
      tool = name;
    });
    const sw = document.createElement("span");
    sw.className = "swatch";
    sw.style.background = FILLS[ch];
    sw.setAttribute("aria-hidden", "true");
    label.append(input, " ", sw, `${ch === "." ? "" : `${ch} `}${CELL_KINDS[ch].label}`);
    box.appendChild(label);
  }
}

function readSpec() {
  return gridSpec(layout, Object.fromEntries(PARAMS.map((p) => [p, $(p).value])));
}

function fillParams(spec) {
  for (const p of PARAMS) $(p).value = String(spec[p]); // exact: the page must build the preset itself
}

// ── views ──
async function showPlan(view) {
  const info = $("plan-info");
  info.dataset.sweeps = String(view.sweeps);
  info.dataset.converged = String(view.converged);
  info.dataset.method = view.method ?? "";
  info.dataset.v = JSON.stringify(view.v);
  const what = view.method === "policy_evaluation" ? "Policy evaluation (uniform random π)" : "Value iteration";
  info.textContent = view.sweeps
    ? `${what}: ${view.sweeps} sweep${view.sweeps === 1 ? "" : "s"}, last max |ΔV| = ${view.delta.toExponential(2)}${view.converged ? " — converged." : "."}`
    : "No sweeps yet: V = 0 everywhere.";
  if (planHandle) planHandle.update(view.payload);
  else planHandle = renderQTable($("plan-viz"), view.payload, { cellSize: 64 });
}

async function showLearn(view) {
  const info = $("learn-info");
  info.dataset.episodes = String(view.episodes);
  info.dataset.steps = String(view.steps);
  info.textContent = view.episodes
    ? `${view.episodes} episodes, ${view.steps} steps; last episode: return ${fmt(view.last?.return)}, ${view.last?.length} steps.`
    : "No episodes yet: Q = 0 everywhere.";
  if (learnHandle) learnHandle.update(view.payload);
  else learnHandle = renderQTable($("learn-viz"), view.payload, { cellSize: 64 });
  if (!view.curve) {
    curveHandle?.destroy();
    curveHandle = null;
  } else if (view.curve.schema === "rlf.viz.learning-curve/1" || !curveHandle) {
    curveHandle?.destroy();
    curveHandle = view.curve.schema === "rlf.viz.learning-curve/1" ? await renderLearningCurve($("learn-curve"), view.curve, { height: 380, maxPoints: 5000 }) : null;
  } else {
    await curveHandle.update(view.curve);
  }
}

// ── runs ──
const speed = () => SPEEDS[Number($("speed").value) - 1] ?? SPEEDS[2];
const showSpeed = () => {
  $("speed-text").textContent = speed().label;
  $("speed").setAttribute("aria-valuetext", speed().label);
};

function planStep(method) {
  return (n) => exclusive(async () => {
    const view = await py.call("grid_plan", { method, sweeps: n });
    await showPlan(view);
    return { done: view.converged, ms: py.stats.calls.grid_plan?.lastMs };
  });
}

async function learnChunk(n) {
  return exclusive(async () => {
    const view = await py.call("grid_learn", { episodes: n, alpha: numberFrom("alpha", 0.5), epsilon: numberFrom("epsilon", 0.2), seed: numberFrom("seed", 0) });
    await showLearn(view);
    return { done: false, ms: py.stats.calls.grid_learn?.lastMs };
  });
}

const runners = {};
function makeRunner(key, step, button, labels, describe) {
  let sync = () => {};
  const runner = createRunner({
    step,
    getSpeed: speed,
    onError: report,
    onState: ({ running, reason }) => {
      sync();
      if (reason === "start") {
        for (const [k, r] of Object.entries(runners)) if (k !== key) r.pause();
        say(`${labels.what} running…`);
      } else if (reason === "pause") say(`${labels.what} pausing…`);
      else if (reason === "stopped") say(`${labels.what} paused ${describe()}.`);
      else if (reason === "done") say(`${labels.what} converged ${describe()}.`);
      document.body.dataset.running = Object.values(runners).some((r) => r.running) || running ? "true" : "false";
    },
  });
  runners[key] = runner;
  sync = bindRunButton(button, runner, labels);
  return runner;
}

const planDesc = () => `after ${$("plan-info").dataset.sweeps} sweeps`;
makeRunner("vi", planStep("value_iteration"), $("vi-run"), { what: "Value iteration", runLabel: "Run value iteration", pauseLabel: "Pause value iteration" }, planDesc);
makeRunner("pe", planStep("policy_evaluation"), $("pe-run"), { what: "Policy evaluation", runLabel: "Run policy evaluation", pauseLabel: "Pause policy evaluation" }, planDesc);
makeRunner("ql", learnChunk, $("ql-run"), { what: "Q-learning", runLabel: "Run Q-learning", pauseLabel: "Pause Q-learning" }, () => `after ${$("learn-info").dataset.episodes} episodes`);

const pauseAll = () => Object.values(runners).forEach((r) => r.pause());

async function rebuild(message) {
  pauseAll();
  const errors = validateLayout(layout);
  if (errors.length) return say(`Cannot use this grid: ${errors.join("; ")}`);
  try {
    await exclusive(async () => {
      const info = await py.call("grid_new", { spec: readSpec() });
      document.body.dataset.gridStates = String(info.n_states);
      await showPlan(info.plan);
      await showLearn(info.learn);
    });
    say(message);
  } catch (err) {
    report(err);
  }
}

function single(step, what) {
  return async () => {
    pauseAll();
    try {
      const res = await step(1);
      say(`${what}${res.done ? " (converged)" : ""}.`);
    } catch (err) {
      report(err);
    }
  };
}

async function main() {
  drawTools();
  drawEditor();
  showSpeed();
  $("speed").addEventListener("input", showSpeed);
  for (const id of RUN_CONTROLS) $(id).disabled = true;
  try {
    await py.ready;
  } catch (err) {
    return say(`Python could not start: ${err.message}`);
  }
  presets = await py.call("grid_presets");
  for (const p of presets) {
    const o = document.createElement("option");
    o.value = p.id;
    o.textContent = p.spec.title;
    $("preset").appendChild(o);
  }
  const load = async () => {
    const p = presets.find((x) => x.id === $("preset").value) ?? presets[0];
    layout = [...p.spec.layout];
    fillParams(p.spec);
    drawEditor();
    await rebuild(`Loaded ${p.spec.title}.`);
  };
  $("load-preset").addEventListener("click", load);
  $("apply").addEventListener("click", () => rebuild("Settings applied: values and Q reset."));
  $("resize").addEventListener("click", () => {
    layout = resizeLayout(layout, numberFrom("rows", layout.length), numberFrom("cols", layout[0].length));
    drawEditor();
    rebuild(`Resized to ${layout.length} by ${layout[0].length}.`);
  });
  $("vi-step").addEventListener("click", single(planStep("value_iteration"), "One value-iteration sweep done"));
  $("pe-step").addEventListener("click", single(planStep("policy_evaluation"), "One policy-evaluation sweep done"));
  $("ql-step").addEventListener("click", single(learnChunk, "One Q-learning episode done"));
  $("plan-reset").addEventListener("click", async () => {
    pauseAll();
    await exclusive(async () => showPlan(await py.call("grid_plan_reset")));
    say("V reset to 0.");
  });
  $("ql-reset").addEventListener("click", async () => {
    pauseAll();
    await exclusive(async () => showLearn(await py.call("grid_learn_reset")));
    say("Q reset to 0.");
  });
  for (const id of RUN_CONTROLS) $(id).disabled = false;
  await load();
  document.body.dataset.ready = "true";
}

main().catch(report);
