import { describe, expect, it } from "vitest";
import * as viz from "../../../site/src/viz/index.js";
import { createDocument, createFakePlotly } from "./fake-dom.js";
import { FIXTURE_NAMES, fixture } from "./fixtures.js";

describe("render() dispatcher", () => {
  it.each(FIXTURE_NAMES.filter((n) => n !== "learning-curve-delta"))("renders fixture %s", async (name) => {
    const doc = createDocument();
    const handle = await viz.render(doc.body, fixture(name), { plotly: createFakePlotly() });
    expect(handle.element.getAttribute("class")).toMatch(/^rlf-viz /);
    expect(doc.body.querySelector("[role=alert]")).toBeNull();
    // every visual ships a screen-reader text alternative
    expect(doc.body.querySelectorAll("p").some((p) => p.textContent.length > 20)).toBe(true);
    handle.destroy();
  });

  it("shows a visible alert and rethrows on a bad payload", async () => {
    const doc = createDocument();
    await expect(viz.render(doc.body, { schema: "rlf.viz.q-table/3" })).rejects.toThrow(/unsupported version/);
    const alert = doc.body.byTestId("viz-error");
    expect(alert.getAttribute("role")).toBe("alert");
    expect(alert.textContent).toMatch(/^Cannot draw this visual: unsupported version "rlf\.viz\.q-table\/3"/);
    expect(await viz.render(doc.body, { nope: 1 }, { quiet: true })).toBeNull();
  });

  it("refuses a bare delta (it belongs to a rendered learning curve)", async () => {
    const doc = createDocument();
    await expect(viz.render(doc.body, fixture("learning-curve-delta"))).rejects.toThrow(/is an update: pass it to the handle/);
  });

  it("exposes named exports only (no default export)", () => {
    expect(viz.default).toBeUndefined();
    for (const k of ["render", "renderQTable", "renderBackupDiagram", "renderValueIterationSweep", "renderBanditArms", "renderLearningCurve", "buildQTableSpec", "buildBackupDiagramSpec", "buildBanditSpec", "buildLearningCurveSpec", "validatePayload", "MIME_TYPE"]) {
      expect(viz[k], k).toBeDefined();
    }
    expect(viz.MIME_TYPE).toBe("application/vnd.rlf.viz+json");
  });
});
