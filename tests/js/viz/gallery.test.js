import { describe, expect, it } from "vitest";
import { GALLERY_FIXTURES, mountGallery } from "../../../site/src/viz/gallery.js";
import { createDocument, createFakePlotly } from "./fake-dom.js";
import { FIXTURE_NAMES } from "./fixtures.js";

describe("gallery", () => {
  it("bundles every shared fixture", () => {
    expect(Object.keys(GALLERY_FIXTURES)).toEqual(FIXTURE_NAMES);
  });

  it("renders every fixture, streams the delta, and shows the bad-payload alert", async () => {
    const doc = createDocument();
    const root = doc.createElement("div");
    doc.body.appendChild(root);
    const handles = await mountGallery(root, GALLERY_FIXTURES, { plotly: createFakePlotly() });
    expect(Object.keys(handles).sort()).toEqual(FIXTURE_NAMES.filter((n) => n !== "learning-curve-delta"));
    expect(doc.body.getAttribute("data-gallery-ready")).toBe("true");
    expect(root.querySelectorAll("[role=alert]")).toHaveLength(1);
    expect(root.byTestId("gallery-bad-payload").byTestId("viz-error").textContent).toMatch(/unsupported version/);
    root.byTestId("gallery-stream-delta").click();
    await new Promise((r) => setTimeout(r, 0));
    expect(root.byTestId("lc-count-return").getAttribute("data-value")).toBe("210");
    root.byTestId("bandit-pull-1").click();
    expect(root.byTestId("gallery-pull-log-bandit-thompson").getAttribute("data-arm")).toBe("1");
  });
});
