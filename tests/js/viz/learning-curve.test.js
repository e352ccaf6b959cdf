import { describe, expect, it } from "vitest";
import {
  applyLearningCurveDelta, buildLearningCurveExtension, buildLearningCurveSpec,
} from "../../../site/src/viz/learning-curve/learning-curve-spec.js";
import { renderLearningCurve } from "../../../site/src/viz/learning-curve/learning-curve.js";
import { createDocument, createFakePlotly } from "./fake-dom.js";
import { fixture } from "./fixtures.js";

const LC = fixture("learning-curve");
const DELTA = fixture("learning-curve-delta");

describe("buildLearningCurveSpec", () => {
  const spec = buildLearningCurveSpec(LC);

  it("stacks one panel per quantity: return + running mean, schedule, loss", () => {
    expect(spec.data.map((t) => t.name)).toEqual(["Episode return", "Episode return, running mean (20)", "ε (exploration)", "Loss"]);
    expect(spec.data.map((t) => t.yaxis)).toEqual(["y", "y", "y2", "y3"]);
    expect(spec.traceIndex).toEqual({ return: { y: 0, mean: 1 }, epsilon: { y: 2, mean: null }, loss: { y: 3, mean: null } });
    expect(spec.data[1].y).toEqual(LC.streams[0].running_mean); // from Python, not recomputed
    expect(spec.layout.yaxis.domain[1]).toBe(1);
    expect(spec.layout.yaxis3.domain[0]).toBe(0);
    expect(spec.layout.yaxis2.title.text).toBe("Schedule");
    expect(spec.summary).toMatch(/Episode return: 200 points, last -5\.602 at episode 200, min -205\.609, max -5\.602, running mean -26\.123/);
  });

  it("is deterministic (snapshot)", () => {
    const { data, ...rest } = buildLearningCurveSpec(LC);
    expect(JSON.stringify(buildLearningCurveSpec(LC))).toBe(JSON.stringify(spec));
    expect({ layout: rest.layout, traces: data.map(({ x, y, ...t }) => ({ ...t, n: y.length })) }).toMatchSnapshot();
  });

  it("turns a delta into extendTraces arguments (raw + running mean)", () => {
    const ext = buildLearningCurveExtension(spec, DELTA, { maxPoints: 5000 });
    expect(ext.indices).toEqual([2, 3, 0, 1]); // delta stream order: epsilon, loss, return(+mean)
    expect(ext.update.x[2]).toEqual(Array.from({ length: 10 }, (_, i) => 201 + i));
    expect(ext.update.y[3]).toEqual(DELTA.streams.return.running_mean);
    expect(ext.maxPoints).toBe(5000);
  });

  it("rejects deltas for streams the chart does not have", () => {
    const bad = { ...DELTA, streams: { reward: { x: [1], y: [1], running_mean: null } } };
    expect(() => buildLearningCurveExtension(spec, bad)).toThrow('stream "reward" is not in the rendered chart; send a full rlf.viz.learning-curve/1 payload first');
  });

  it("applyLearningCurveDelta concatenates without recomputing", () => {
    const merged = applyLearningCurveDelta(LC, DELTA);
    expect(merged.streams[0].y).toHaveLength(210);
    expect(merged.streams[0].running_mean.slice(200)).toEqual(DELTA.streams.return.running_mean);
    expect(merged.streams[1].running_mean).toBeNull();
    expect(LC.streams[0].y).toHaveLength(200); // input untouched
  });
});

describe("renderLearningCurve (fake DOM + fake Plotly)", () => {
  it("streams deltas with Plotly.extendTraces and keeps the text alternative current", async () => {
    const doc = createDocument();
    const plotly = createFakePlotly();
    const h = await renderLearningCurve(doc.body, LC, { plotly });
    const chart = doc.body.byTestId("learning-curve-chart");
    expect(plotly.calls[0].fn).toBe("newPlot");
    expect(doc.body.byTestId("lc-count-return").getAttribute("data-value")).toBe("200");
    await h.update(DELTA);
    expect(plotly.calls.map((c) => c.fn)).toEqual(["newPlot", "extendTraces"]);
    expect(chart.data[0].y).toHaveLength(210);
    expect(chart.data[1].y.slice(-1)[0]).toBe(DELTA.streams.return.running_mean[9]);
    expect(doc.body.byTestId("lc-count-return").getAttribute("data-value")).toBe("210");
    expect(Number(doc.body.byTestId("lc-last-loss").getAttribute("data-value"))).toBe(DELTA.streams.loss.y[9]);
    expect(chart.getAttribute("aria-label")).toMatch(/210 points/);
    expect(doc.body.byTestId("learning-curve").getAttribute("data-points")).toBe("210,210,210");
    await h.update(LC); // a full payload redraws
    expect(plotly.calls.at(-1).fn).toBe("react");
    expect(doc.body.byTestId("lc-count-return").getAttribute("data-value")).toBe("200");
  });
});
