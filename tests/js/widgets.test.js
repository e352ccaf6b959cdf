// The front end of rlf.viz.GridWorldWidget against a stand-in anywidget model: it renders the
// model's payloads with the site's renderers and turns clicks, keys and sliders into commands.
// The real kernel round trip is tests/e2e/widgets.spec.mjs.
import { describe, expect, it, vi } from "vitest";
import { renderGridWorldWidget } from "../../site/src/widgets/gridworld.js";
import { createDocument } from "./viz/fake-dom.js";
import { fixture } from "./viz/fixtures.js";
import { fakeModel } from "./widget-model.js";

function setup(extra = {}) {
  const doc = createDocument();
  doc.defaultView.requestAnimationFrame = (f) => f(); // draw at once
  const q = fixture("q-table-frozenlake");
  const backup = fixture("backup-q-frozenlake");
  const model = fakeModel({
    payload: JSON.stringify(q), detail: "{}", episodes: 400, alpha: 0.1, epsilon: 0.1, gamma: 0.99,
    selected: -1, running: false, status: "400 episodes, 6,277 steps", chunk: 200, ack: 0, ...extra,
  }, "gridworld");
  const destroy = renderGridWorldWidget({ model, el: doc.body });
  return { doc, model, q, backup, destroy, root: doc.body.byTestId("gridworld-widget") };
}

describe("GridWorldWidget view", () => {
  it("draws the model's Q-table and controls, and sends a command per control", () => {
    const { root, model, q } = setup();
    expect(root.byTestId("q-cell-14").getAttribute("data-q")).toBe(q.q[14].join(","));
    expect(root.byTestId("gw-train").textContent).toBe("Train 200 episodes");
    expect(root.byTestId("gw-alpha-value").textContent).toBe("0.10");
    expect(root.getAttribute("data-episodes")).toBe("400");
    for (const cmd of ["step", "train", "play", "reset"]) root.byTestId(`gw-${cmd}`).click();
    expect(model.sent).toEqual([{ cmd: "step" }, { cmd: "train" }, { cmd: "play" }, { cmd: "reset" }]);
    model.set("running", true);
    expect(root.byTestId("gw-play").textContent).toBe("Pause");
    root.byTestId("gw-play").click();
    expect(model.sent.at(-1)).toEqual({ cmd: "pause" });
  });

  it("a click or Enter on a cell selects it; with a paint tool it paints", () => {
    const { root, model } = setup();
    root.byTestId("q-cell-6").click();
    expect(model.sent.at(-1)).toEqual({ cmd: "select", state: 6 });
    root.byTestId("q-cell-6").focus();
    root.byTestId("q-cell-6").key("ArrowRight");
    root.byTestId("q-cell-7").key("Enter");
    expect(model.sent.at(-1)).toEqual({ cmd: "select", state: 7 });
    const hole = root.byTestId("gw-tool-H");
    hole.checked = true;
    hole.dispatchEvent({ type: "change", bubbles: true });
    root.byTestId("q-cell-9").click();
    expect(model.sent.at(-1)).toEqual({ cmd: "paint", state: 9, letter: "H" });
    // the selected state is marked, for eyes and screen readers
    model.set("selected", 7);
    expect(root.byTestId("q-cell-7").getAttribute("aria-selected")).toBe("true");
    expect(root.byTestId("q-cell-6").getAttribute("aria-selected")).toBe("false");
    expect(root.byTestId("q-cell-rect-7").getAttribute("stroke-width")).toBe("5");
    expect(root.byTestId("q-cell-ring-7").getAttribute("stroke")).toBe("#FFFFFF"); // two-tone ring
    expect(root.byTestId("q-cell-ring-6")).toBe(null);
  });

  it("a slider sends one configure on change, and shows the kernel's value after", () => {
    const { root, model } = setup();
    const slider = root.byTestId("gw-epsilon");
    slider.value = "0.35";
    slider.dispatchEvent({ type: "input", bubbles: true });
    expect(root.byTestId("gw-epsilon-value").textContent).toBe("0.35");
    expect(model.sent).toEqual([]);
    slider.dispatchEvent({ type: "change", bubbles: true });
    expect(model.sent).toEqual([{ cmd: "configure", epsilon: 0.35 }]);
    model.set("epsilon", 0.3); // the kernel's value wins
    expect(root.byTestId("gw-epsilon-value").textContent).toBe("0.30");
    expect(slider.value).toBe("0.3");
    const algo = root.byTestId("gw-algorithm");
    expect(algo.querySelectorAll("option").map((o) => o.textContent)).toEqual(["Q-learning", "SARSA", "Expected SARSA"]);
    algo.value = "sarsa";
    algo.dispatchEvent({ type: "change", bubbles: true });
    expect(model.sent.at(-1)).toEqual({ cmd: "configure", algorithm: "sarsa" });
    model.set("algorithm", "expected_sarsa");
    expect(algo.value).toBe("expected_sarsa");
  });

  it("shows the selected state's numbers and its backup diagram", () => {
    const { root, model, backup } = setup();
    expect(root.byTestId("gw-detail-empty")).not.toBe(null);
    model.set("detail", JSON.stringify({ state: 14, q: [0.1, 0.6964, 0.08, 0.13], action: 1, target: 0.6879, error: -0.0088, terminal: false, backup }));
    const text = root.byTestId("gw-detail-text");
    expect(text.getAttribute("data-state")).toBe("14");
    expect(text.textContent).toContain("Greedy: down. Optimality backup of Q(s14, down) under the true model = 0.688; Bellman optimality error -0.009.");
    model.set("detail", JSON.stringify({ state: 0, q: [0.207, 0.17, 0.16, 0.15], action: 0, target: 0.20699, error: -0.00001, terminal: false, backup }));
    expect(root.byTestId("gw-detail-text").textContent).toContain("Bellman optimality error 0.000.");
    expect(root.byTestId("gw-detail").byTestId("backup-diagram")).not.toBe(null);
  });

  it("a refused command shows as an alert; a bad payload as an error, not a broken grid", () => {
    const { root, model } = setup();
    model.set("status", "Not done: the start cell cannot be painted");
    expect(root.byTestId("gw-error").textContent).toBe("Not done: the start cell cannot be painted");
    expect(root.byTestId("gw-status").textContent).toBe("");
    model.set("payload", JSON.stringify({ schema: "rlf.viz.q-table/1" }));
    expect(root.byTestId("gw-table-error").textContent).toMatch(/^Cannot draw the Q-table: /);
    expect(root.byTestId("q-cell-14")).not.toBe(null); // the last good table stays
  });

  it("says so when no kernel answers (a view restored from a saved notebook)", () => {
    vi.useFakeTimers();
    try {
      const { root, model } = setup();
      root.byTestId("gw-train").click();
      vi.advanceTimersByTime(2900);
      expect(root.byTestId("gw-error").textContent).toBe("");
      vi.advanceTimersByTime(200);
      expect(root.byTestId("gw-error").textContent).toMatch(/^No answer from Python/);
      root.byTestId("gw-step").click();
      model.set("ack", 1); // answered: no message
      vi.advanceTimersByTime(3100);
      expect(root.byTestId("gw-error").textContent).toBe("");
    } finally {
      vi.useRealTimers();
    }
  });

  it("cleans up its model listeners", () => {
    const { model, destroy } = setup();
    expect(model.listeners()).toBeGreaterThan(5);
    destroy();
    expect(model.listeners()).toBe(0);
  });
});
