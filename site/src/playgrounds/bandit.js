// Bandit playground: strategy comparison on a testbed (one strategy per worker call, so Pause
// works between them) and a by-hand bandit whose agent statistics update after every pull.
// Numbers: rlf.playground -> rlf.bandits (Python worker). Visuals: rlf.viz payloads.
import { renderBanditArms, renderLearningCurve } from "../viz/index.js";
import { DASHES } from "../viz/shared/palette.js";
import { announcer, fmt, numberFrom, reporter, serialiser, startPython } from "./common.js";
import PlotlyModule from "plotly.js-basic-dist-min";

const Plotly = PlotlyModule.default ?? PlotlyModule;

const py = startPython();
const say = announcer();
const $ = (id) => document.getElementById(id);
let strategies = [];
let curve = null;
let hand = null;
let comparing = false;
let stopRequested = false;

const exclusive = serialiser();

const report = reporter(say);

function drawStrategyControls() {
  const box = $("cmp-strategies");
  for (const s of strategies) {
    const wrap = document.createElement("div");
    const label = document.createElement("label");
    const cb = document.createElement("input");
    cb.type = "checkbox";
    cb.id = `use-${s.id}`;
    cb.checked = true;
    cb.setAttribute("data-testid", `use-${s.id}`);
    label.append(cb, ` ${s.title}`);
    wrap.appendChild(label);
    if (s.param) {
      const pl = document.createElement("label");
      const input = document.createElement("input");
      input.type = "number";
      input.id = `param-${s.id}`;
      input.step = "0.05";
      input.min = "0";
      input.value = String(Math.round(s.default * 1000) / 1000);
      pl.append(`${s.param === "epsilon" ? "ε" : s.param === "tau" ? "τ" : "c"} `, input);
      wrap.appendChild(pl);
    }
    box.appendChild(wrap);
    const o = document.createElement("option");
    o.value = s.id;
    o.textContent = s.title;
    $("hand-strategy").appendChild(o);
  }
  $("hand-strategy").value = "ucb";
  syncHandParam();
}

function syncHandParam() {
  const s = strategies.find((x) => x.id === $("hand-strategy").value);
  const input = $("hand-param");
  input.disabled = !s?.param;
  input.value = s?.param ? String(Math.round(s.default * 1000) / 1000) : "";
}

// A second channel besides colour: each strategy's lines get their own dash pattern.
function dashLines(handle, payload) {
  const gd = handle.element.querySelector("[data-testid=learning-curve-chart]");
  if (!gd || !Plotly?.restyle) return;
  const ids = [...new Set(payload.streams.map((s) => s.name.split("-")[1]))];
  const dash = payload.streams.map((s) => DASHES[ids.indexOf(s.name.split("-")[1]) % DASHES.length]);
  Plotly.restyle(gd, { "line.dash": dash });
}

function drawSummary(summary) {
  const t = document.createElement("table");
  t.className = "data";
  t.setAttribute("data-testid", "cmp-summary");
  const cap = document.createElement("caption");
  cap.textContent = "Results (from rlf.bandits.run_testbed)";
  t.appendChild(cap);
  const head = document.createElement("tr");
  for (const h of ["strategy", "final cumulative regret", "% optimal, last 10% of steps"]) {
    const th = document.createElement("th");
    th.scope = "col";
    th.textContent = h;
    head.appendChild(th);
  }
  t.appendChild(head);
  for (const s of summary) {
    const tr = document.createElement("tr");
    const th = document.createElement("th");
    th.scope = "row";
    th.textContent = s.name;
    const a = document.createElement("td");
    a.textContent = fmt(s.final_regret, 2);
    a.dataset.testid = `cmp-regret-${s.id}`;
    a.setAttribute("data-testid", `cmp-regret-${s.id}`);
    a.dataset.value = String(s.final_regret);
    const b = document.createElement("td");
    b.textContent = fmt(s.pct_optimal_last, 1);
    b.setAttribute("data-testid", `cmp-optimal-${s.id}`);
    b.dataset.value = String(s.pct_optimal_last);
    tr.append(th, a, b);
    t.appendChild(tr);
  }
  $("cmp-table").replaceChildren(t);
}

async function runComparison() {
  if (comparing) {
    stopRequested = true;
    $("cmp-run").textContent = "Run comparison";
    $("cmp-run").setAttribute("aria-pressed", "false");
    say("Comparison paused after the strategy in progress.");
    return;
  }
  const chosen = strategies.filter((s) => $(`use-${s.id}`).checked);
  if (!chosen.length) return say("Choose at least one strategy.");
  comparing = true;
  stopRequested = false;
  $("cmp-run").textContent = "Pause comparison";
  $("cmp-run").setAttribute("aria-pressed", "true");
  document.body.dataset.running = "true";
  const t0 = performance.now();
  try {
    await exclusive(() => py.call("bandit_compare_new", {
      kind: $("cmp-kind").value, k: numberFrom("cmp-k", 10), n_runs: numberFrom("cmp-runs", 200),
      n_steps: numberFrom("cmp-steps", 1000), seed: numberFrom("cmp-seed", 0),
    }));
    for (const [i, s] of chosen.entries()) {
      if (stopRequested) break;
      say(`Running ${s.title} (${i + 1} of ${chosen.length})…`);
      const param = s.param ? numberFrom(`param-${s.id}`, s.default) : null;
      const out = await exclusive(() => py.call("bandit_compare_run", { strategy: s.id, param }));
      curve?.destroy();
      $("cmp-curve").replaceChildren();
      curve = await renderLearningCurve($("cmp-curve"), out.payload, { height: 560, plotly: Plotly });
      dashLines(curve, out.payload);
      drawSummary(out.summary);
      $("cmp-info").dataset.done = out.done.join(",");
    }
    const secs = ((performance.now() - t0) / 1000).toFixed(1);
    $("cmp-info").dataset.seconds = secs;
    say(stopRequested ? "Comparison paused." : `Comparison finished in ${secs} s.`);
  } catch (err) {
    report(err);
  } finally {
    comparing = false;
    $("cmp-run").textContent = "Run comparison";
    $("cmp-run").setAttribute("aria-pressed", "false");
    document.body.dataset.running = "false";
  }
}

async function showHand(out, message) {
  const info = $("hand-info");
  info.dataset.t = String(out.t);
  info.dataset.counts = out.payload.counts.join(",");
  if (out.arm !== null) info.dataset.lastArm = String(out.arm);
  info.textContent = out.arm === null ? "No pulls yet." : `Pull ${out.t}: ${out.payload.arm_names[out.arm]} paid ${fmt(out.reward)}.`;
  if (hand) await hand.update(out.payload);
  else {
    $("hand-viz").replaceChildren();
    hand = await renderBanditArms($("hand-viz"), out.payload, { plotly: Plotly });
  }
  if (message) say(message);
}

async function newHand() {
  try {
    hand?.destroy();
    hand = null;
    const s = $("hand-strategy").value;
    const out = await exclusive(() => py.call("bandit_hand_new", {
      strategy: s, kind: $("hand-kind").value, k: numberFrom("hand-k", 4), seed: numberFrom("hand-seed", 0),
      param: $("hand-param").disabled ? null : numberFrom("hand-param", null), reveal: $("hand-reveal").checked,
    }));
    await showHand(out, `New ${out.payload.n_arms}-armed bandit; agent ${out.payload.title.split(" on ")[0]}.`);
  } catch (err) {
    report(err);
  }
}

// The bandit visual redraws its pull buttons after every update: keep keyboard focus on
// the button the student used.
function refocus(testid) {
  if (!testid || document.activeElement?.getAttribute("data-testid") === testid) return;
  $("hand-viz").querySelector(`[data-testid="${testid}"]`)?.focus();
}

async function pull(arm, times = 1) {
  const focused = document.activeElement?.getAttribute("data-testid");
  try {
    let out;
    for (let i = 0; i < times; i++) {
      out = await exclusive(() => py.call("bandit_hand_pull", { arm, reveal: $("hand-reveal").checked }));
    }
    await showHand(out, `${arm === null ? "The agent pulled" : "You pulled"} ${out.payload.arm_names[out.arm]}: reward ${fmt(out.reward)}. It has been pulled ${out.payload.counts[out.arm]} times.`);
    refocus(focused);
  } catch (err) {
    report(err);
  }
}

async function main() {
  const controls = ["cmp-run", "hand-new", "hand-agent", "hand-agent10"];
  for (const id of controls) $(id).disabled = true;
  try {
    await py.ready;
  } catch (err) {
    return say(`Python could not start: ${err.message}`);
  }
  strategies = await py.call("bandit_strategies");
  drawStrategyControls();
  $("hand-strategy").addEventListener("change", syncHandParam);
  $("cmp-run").addEventListener("click", runComparison);
  $("hand-new").addEventListener("click", newHand);
  $("hand-agent").addEventListener("click", () => pull(null));
  $("hand-agent10").addEventListener("click", () => pull(null, 10));
  $("hand-reveal").addEventListener("change", async () => {
    try {
      const out = await exclusive(() => py.call("bandit_hand_view", { reveal: $("hand-reveal").checked }));
      await showHand(out, $("hand-reveal").checked ? "True means shown (diamonds; the optimal arm has a star)." : "True means hidden.");
    } catch (err) {
      report(err);
    }
  });
  $("hand-viz").addEventListener("pull", (e) => pull(e.detail.arm));
  for (const id of controls) $(id).disabled = false;
  await newHand();
  document.body.dataset.ready = "true";
  say("Ready. Run a comparison or pull an arm.");
}

main().catch(report);
