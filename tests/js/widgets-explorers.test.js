// The front ends of rlf.viz.BackupWidget and rlf.viz.BanditWidget against a stand-in anywidget
// model: they draw the model's payloads with the site's renderers and turn each control into
// one command. The kernel round trip is tests/e2e/widgets-explorers.spec.mjs.
import { describe, expect, it } from "vitest";
import widget, { VIEWS } from "../../site/src/widgets/index.js";

const { render } = widget;
import { renderBackupWidget } from "../../site/src/widgets/backup.js";
import { renderBanditWidget } from "../../site/src/widgets/bandit.js";
import { createDocument, createFakePlotly } from "./viz/fake-dom.js";
import { fixture } from "./viz/fixtures.js";
import { fakeModel, WIDGET_SPECS } from "./widget-model.js";

function doc() {
  const d = createDocument();
  d.defaultView.requestAnimationFrame = (f) => f();
  return d;
}

const flush = () => new Promise((r) => setTimeout(r, 0));

describe("BackupWidget view", () => {
  const payload = fixture("backup-v-frozenlake");
  const info = { shape: [4, 4], labels: [..."SFFFFHFHFFFHHFFG"], actions: ["left", "down", "right", "up"], terminal: [..."SFFFFHFHFFFHHFFG"].map((c) => c === "H" || c === "G"), title: "FrozenLake", gamma: 0.9, n_states: 16 };
  function setup(extra = {}) {
    const d = doc();
    const model = fakeModel({
      _rlf_view: "backup", info: JSON.stringify(info), payload: JSON.stringify(payload), v: Array(16).fill(0).map((_, s) => s / 100),
      sweeps: 2, state: payload.state, kind: "v", action: 0, mode: "expectation", policy: "uniform", status: "V after 2 value-iteration sweeps", ack: 0, ...extra,
    }, "backup");
    const destroy = render({ model, el: d.body });
    return { d, model, destroy, root: d.body.byTestId("backup-widget") };
  }

  it("draws the picker with the model's V, the diagram with its payload, and the status", () => {
    const { root } = setup();
    expect(root.getAttribute("aria-label")).toBe("Bellman backup explorer");
    expect(root.byTestId("bw-state-6").dataset.value).toBe("0.06");
    expect(root.byTestId(`bw-state-${payload.state}`).getAttribute("aria-pressed")).toBe("true");
    expect(root.byTestId("bw-state-5").textContent).toContain("H"); // a hole is labelled
    const diagram = root.byTestId("bw-diagram");
    expect(diagram.getAttribute("data-expectation")).toBe(String(payload.variants.expectation.result));
    expect(diagram.byTestId("backup-diagram")).not.toBeNull();
    expect(root.byTestId("bw-status").textContent).toBe("V after 2 value-iteration sweeps");
    expect(root.byTestId("bw-action").hasAttribute("disabled") || root.byTestId("bw-action").disabled).toBe(true); // V(s): no action
  });

  it("sends one command per control and per grid key", () => {
    const { model, root } = setup();
    root.byTestId("bw-state-9").click();
    expect(model.sent.at(-1)).toEqual({ cmd: "select", state: 9 });
    root.byTestId("bw-state-9").key("ArrowRight");
    root.byTestId("bw-sweep").click();
    root.byTestId("bw-sweep10").click();
    root.byTestId("bw-reset").click();
    expect(model.sent.slice(-3)).toEqual([{ cmd: "sweep", n: 1 }, { cmd: "sweep", n: 10 }, { cmd: "reset" }]);
    const q = root.byTestId("bw-kind-q");
    q.checked = true;
    q.dispatchEvent({ type: "change" });
    expect(model.sent.at(-1)).toEqual({ cmd: "configure", kind: "q" });
    const policy = root.byTestId("bw-policy");
    policy.value = "greedy";
    policy.dispatchEvent({ type: "change" });
    expect(model.sent.at(-1)).toEqual({ cmd: "configure", policy: "greedy" });
    // the diagram's own toggle: expectation -> optimality goes to the kernel
    root.byTestId("backup-mode-optimality").click();
    expect(model.sent.at(-1)).toEqual({ cmd: "configure", mode: "optimality" });
    // every control keeps its keys from JupyterLab's shortcuts
    for (const id of ["bw-sweep", "bw-policy", "bw-action", "bw-kind-q", "bw-state-3"]) expect(root.byTestId(id).getAttribute("data-lm-suppress-shortcuts")).toBe("true");
  });

  it("redraws on a push, shows a refusal as an alert, and lets go of the model on destroy", () => {
    const { model, root, destroy } = setup();
    model.set("v", Array(16).fill(0.5));
    expect(root.byTestId("bw-state-0").dataset.value).toBe("0.5");
    model.set("status", "Not done: state 99 is not in the model (0..15)");
    expect(root.byTestId("bw-error").textContent).toBe("Not done: state 99 is not in the model (0..15)");
    expect(root.byTestId("bw-status").textContent).toBe("");
    model.set("kind", "q");
    expect(root.byTestId("bw-action").disabled).toBe(false);
    destroy();
    expect(model.listeners()).toBe(0);
  });
});

describe("BanditWidget view", () => {
  const payload = { ...fixture("bandit-ucb"), interactive: true }; // the widget always sends interactive payloads
  const limits = WIDGET_SPECS.bandit.limits; // the kernel's strategy list carries each parameter's range
  const strategies = [{ id: "eps", title: "ε-greedy", param: "epsilon", default: 0.1, ...limits.eps }, { id: "ucb", title: "UCB1", param: "c", default: Math.SQRT2, ...limits.ucb }, { id: "thompson", title: "Thompson sampling", param: null, default: null }];
  function setup(extra = {}, plotly = null) {
    const d = doc();
    if (plotly) d.defaultView.Plotly = plotly;
    const model = fakeModel({
      _rlf_view: "bandit", payload: JSON.stringify(payload), curves: "", summary: "[]", strategies: JSON.stringify(strategies),
      strategy: "ucb", param: -1, kind: "bernoulli", revealed: false, t: payload.t, running: false, status: `t = ${payload.t}`, ack: 0, ...extra,
    }, "bandit");
    const destroy = render({ model, el: d.body });
    return { d, model, destroy, root: d.body.byTestId("bandit-widget") };
  }

  it("with the page's Plotly: the site's arms chart; a pull button sends the pull", async () => {
    const plotly = createFakePlotly();
    const { model, root } = setup({}, plotly);
    await flush();
    await flush();
    expect(plotly.calls.some((c) => c.fn === "newPlot")).toBe(true);
    expect(root.byTestId("bd-arms").getAttribute("data-counts")).toBe(payload.counts.join(","));
    root.byTestId("bandit-pull-1").click();
    expect(model.sent.at(-1)).toEqual({ cmd: "pull", arm: 1 });
  });

  it("off the course site (no Plotly): the same numbers as a table, with pull buttons", async () => {
    const { model, root } = setup();
    await flush();
    await flush();
    const table = root.byTestId("bandit-arms-table");
    expect(table).not.toBeNull();
    expect(table.textContent).toContain(`${payload.counts[0]}`);
    expect(table.textContent).toContain("The charts need the course site");
    table.byTestId("bandit-pull-0").click();
    expect(model.sent.at(-1)).toEqual({ cmd: "pull", arm: 0 });
  });

  it("sends the strategy's pulls, Play, reveal, a new strategy with its parameter, and compare", async () => {
    const { model, root } = setup();
    root.byTestId("bd-agent").click();
    root.byTestId("bd-agent10").click();
    root.byTestId("bd-play").click();
    expect(model.sent.slice(-3)).toEqual([{ cmd: "agent", n: 1 }, { cmd: "agent", n: 10 }, { cmd: "play" }]);
    model.set("running", true);
    expect(root.byTestId("bd-play").textContent).toBe("Pause");
    root.byTestId("bd-play").click();
    expect(model.sent.at(-1)).toEqual({ cmd: "pause" });
    const reveal = root.byTestId("bd-reveal");
    reveal.checked = true;
    reveal.dispatchEvent({ type: "change" });
    expect(model.sent.at(-1)).toEqual({ cmd: "reveal", on: true });
    // the parameter box shows the strategy's default, and Thompson has none
    expect(root.byTestId("bd-param").value).toBe("1.414");
    const sel = root.byTestId("bd-strategy");
    sel.value = "thompson";
    sel.dispatchEvent({ type: "change" });
    expect(root.byTestId("bd-param").disabled).toBe(true);
    root.byTestId("bd-apply").click();
    expect(model.sent.at(-1)).toEqual({ cmd: "configure", strategy: "thompson", param: null });
    sel.value = "eps";
    sel.dispatchEvent({ type: "change" });
    root.byTestId("bd-param").value = "0.3";
    root.byTestId("bd-apply").click();
    expect(model.sent.at(-1)).toEqual({ cmd: "configure", strategy: "eps", param: 0.3 });
    root.byTestId("bd-compare").click();
    expect(model.sent.at(-1)).toEqual({ cmd: "compare" });
  });

  it("shows the comparison's table from the kernel's summary", async () => {
    const summary = [{ id: "eps", name: "eps-greedy(eps=0.1)", final_regret: 16.408, pct_optimal_last: 77.6 }, { id: "thompson", name: "Thompson(Beta)", final_regret: 9.735, pct_optimal_last: 86.5 }];
    const { model, root } = setup();
    model.set("summary", JSON.stringify(summary));
    expect(root.byTestId("bd-summary-thompson").getAttribute("data-regret")).toBe("9.735");
    expect(root.byTestId("bd-summary").textContent).toContain("86.5%");
  });
});

describe("the widgets' module", () => {
  it("picks the view the model names, and says so when it does not know it", () => {
    expect(Object.keys(VIEWS).sort()).toEqual(["backup", "bandit", "curve", "gridworld"]);
    expect(VIEWS.backup).toBe(renderBackupWidget);
    expect(VIEWS.bandit).toBe(renderBanditWidget);
    const d = doc();
    render({ model: fakeModel({ _rlf_view: "maze" }), el: d.body });
    expect(d.body.textContent).toBe('This widget needs a newer course package: no view named "maze".');
  });
});

describe("LearningCurveWidget view", () => {
  const payload = fixture("learning-curve");
  function setup(extra = {}, plotly = null) {
    const d = doc();
    if (plotly) d.defaultView.Plotly = plotly;
    const model = fakeModel({
      _rlf_view: "curve", payload: JSON.stringify(payload), last: "{}", episodes: payload.streams[0].y.length, window: payload.window,
      chunk: 100, running: false, finished: false, can_reset: true, status: "40 episodes", ack: 0, ...extra,
    }, "curve");
    const destroy = render({ model, el: d.body });
    return { d, model, destroy, root: d.body.byTestId("curve-widget") };
  }

  it("draws the kernel's curve with the site's renderer and sends one command per control", async () => {
    const plotly = createFakePlotly();
    const { model, root } = setup({}, plotly);
    await flush();
    await flush();
    expect(plotly.calls.filter((c) => c.fn === "newPlot")).toHaveLength(1);
    const chart = root.byTestId("lc-chart");
    expect(chart.getAttribute("data-window")).toBe(String(payload.window));
    expect(chart.getAttribute("data-points")).toBe(payload.streams.map((s) => s.y.length).join(","));
    root.byTestId("lc-play").click();
    root.byTestId("lc-step").click();
    root.byTestId("lc-reset").click();
    const slider = root.byTestId("lc-window");
    slider.value = "7";
    slider.dispatchEvent({ type: "change" });
    expect(model.sent).toEqual([{ cmd: "play" }, { cmd: "step" }, { cmd: "reset" }, { cmd: "configure", window: 7 }]);
    expect(root.byTestId("lc-step").textContent).toBe("100 more episodes");
    model.set("running", true);
    expect(root.byTestId("lc-play").textContent).toBe("Pause");
    root.byTestId("lc-play").click();
    expect(model.sent.at(-1)).toEqual({ cmd: "pause" });
  });

  it("coalesces pushes that arrive during a redraw into one more redraw", async () => {
    const plotly = createFakePlotly();
    const { model } = setup({}, plotly);
    await flush();
    await flush();
    for (let k = 0; k < 5; k++) model.set("payload", JSON.stringify({ ...payload, window: 3 + k }));
    for (let k = 0; k < 6; k++) await flush();
    const reacts = plotly.calls.filter((c) => c.fn === "react");
    expect(reacts.length).toBeGreaterThanOrEqual(1);
    expect(reacts.length).toBeLessThan(5);
  });

  it("off the course site: the curve's summary as text; a finished run disables Play; no Reset without a run function", async () => {
    const { model, root } = setup({ finished: true, can_reset: false });
    await flush();
    await flush();
    expect(root.byTestId("learning-curve-text").textContent).toMatch(/The chart needs the course site/);
    expect(root.byTestId("lc-play").disabled).toBe(true);
    expect(root.byTestId("lc-reset").disabled).toBe(true);
    model.set("status", "Not done: the smoothing window must be 1 to 1000 episodes, got 0");
    expect(root.byTestId("lc-error").textContent).toMatch(/^Not done/);
  });
});
