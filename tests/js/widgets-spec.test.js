// The widget views take their redraw parts and every slider's range from the kernel's spec
// (rlf.viz.widget/1, declared once in py/rlf/viz/widget_spec.py). WIDGET_SPECS is that table as
// Python writes it (tests/py/test_viz_widget_spec.py checks the file against the table), so the
// ranges asserted here are Python's.
import { describe, expect, it } from "vitest";
import widget from "../../site/src/widgets/index.js";

const { render } = widget;
import { validateWidgetSpec, WIDGET_SCHEMA } from "../../site/src/viz/shared/schema.js";
import { createDocument } from "./viz/fake-dom.js";
import { fixture } from "./viz/fixtures.js";
import { fakeModel, WIDGET_SPECS } from "./widget-model.js";

function draw(view, state) {
  const d = createDocument();
  d.defaultView.requestAnimationFrame = (f) => f();
  const model = fakeModel(state, view);
  render({ model, el: d.body });
  return { d, model, body: d.body };
}

const range = (el) => ["min", "max", "step"].map((k) => Number(el.getAttribute(k)));
const gridState = () => ({ payload: JSON.stringify(fixture("q-table-frozenlake")), detail: "{}", episodes: 0, alpha: 0.1, epsilon: 0.1, gamma: 0.99, selected: -1, running: false, status: "", chunk: 10, ack: 0 });

describe("the widget spec", () => {
  it("the gridworld's sliders span the kernel's ranges of alpha, epsilon and gamma", () => {
    const { body } = draw("gridworld", gridState());
    const limits = WIDGET_SPECS.gridworld.limits;
    for (const name of ["alpha", "epsilon", "gamma"]) {
      expect(range(body.byTestId(`gw-${name}`))).toEqual([limits[name].min, limits[name].max, limits[name].step]);
    }
    // the ranges that used to differ: the view's alpha from 0.01 and gamma from 0.5, the kernel's 1e-4 and 0
    expect([limits.alpha.min, limits.gamma.min]).toEqual([0.01, 0]);
  });

  it("the smoothing slider spans the kernel's window range, and shows a window beyond 200", () => {
    const payload = fixture("learning-curve");
    const { body } = draw("curve", { payload: JSON.stringify(payload), last: "{}", episodes: 1, window: 500, chunk: 10, running: false, finished: false, can_reset: false, status: "", ack: 0 });
    const lim = WIDGET_SPECS.curve.limits.window;
    const slider = body.byTestId("lc-window");
    expect(range(slider)).toEqual([lim.min, lim.max, lim.step]);
    expect(slider.value).toBe("500");
  });

  it("the bandit's parameter box takes the range of the chosen strategy", () => {
    const lim = WIDGET_SPECS.bandit.limits;
    const strategies = [{ id: "eps", title: "ε-greedy", param: "epsilon", default: 0.1, ...lim.eps }, { id: "boltzmann", title: "Boltzmann", param: "tau", default: 0.1, ...lim.boltzmann }, { id: "thompson", title: "Thompson sampling", param: null, default: null }];
    const { body } = draw("bandit", { payload: JSON.stringify({ ...fixture("bandit-ucb"), interactive: true }), curves: "", summary: "[]", strategies: JSON.stringify(strategies), strategy: "eps", param: 0.1, kind: "bernoulli", revealed: false, t: 0, running: false, status: "", ack: 0 });
    const param = body.byTestId("bd-param");
    expect(range(param)).toEqual([lim.eps.min, lim.eps.max, lim.eps.step]);
    const sel = body.byTestId("bd-strategy");
    sel.value = "boltzmann";
    sel.dispatchEvent({ type: "change" });
    expect(range(param)).toEqual([lim.boltzmann.min, lim.boltzmann.max, lim.boltzmann.step]);
    sel.value = "thompson";
    sel.dispatchEvent({ type: "change" });
    expect(param.getAttribute("min")).toBe(null);
  });

  it("redraws a part for the traits the spec lists, and not for the others", () => {
    const { body, model } = draw("gridworld", gridState());
    const root = body.byTestId("gridworld-widget");
    const count = () => Number(root.getAttribute("data-updates"));
    const before = count();
    model.set("desc", ["SFFF"]); // synced, read by no part
    expect(count()).toBe(before);
    model.set("chunk", 50); // controls
    expect(count()).toBe(before + 1);
    expect(body.byTestId("gw-train").textContent).toBe("Train 50 episodes");
  });

  it("a model without a spec, or with another view's, says what is wrong instead of drawing", () => {
    const d = createDocument();
    render({ model: fakeModel({ _rlf_view: "gridworld" }), el: d.body });
    expect(d.body.textContent).toBe(`This widget cannot be drawn: ${WIDGET_SCHEMA}: spec must be an object, got null`);
    const other = createDocument();
    render({ model: fakeModel({ _rlf_view: "gridworld", _rlf_spec: JSON.stringify(WIDGET_SPECS.curve) }), el: other.body });
    expect(other.body.textContent).toBe(`This widget cannot be drawn: ${WIDGET_SCHEMA}: spec.view must be "gridworld", got "curve"`);
    expect(() => validateWidgetSpec({ ...WIDGET_SPECS.curve, schema: "rlf.viz.widget/2" })).toThrow(/spec.schema must be "rlf.viz.widget\/1"/);
    expect(() => validateWidgetSpec({ ...WIDGET_SPECS.curve, limits: { window: { min: 5, max: 1, step: 1 } } })).toThrow(/min <= max/);
    for (const spec of Object.values(WIDGET_SPECS)) expect(validateWidgetSpec(spec)).toBe(spec);
  });
});
