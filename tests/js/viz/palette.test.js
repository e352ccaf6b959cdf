import { describe, expect, it } from "vitest";
import {
  CIVIDIS, OKABE_ITO, PUOR, categoryColor, categoryDash, cividis, colorScale, contrastRatio, diverging, interpolateStops, relativeLuminance, textColorOn,
} from "../../../site/src/viz/shared/palette.js";

describe("palette", () => {
  it("ships the 8 Okabe–Ito colours in their canonical order", () => {
    expect(OKABE_ITO).toEqual(["#E69F00", "#56B4E9", "#009E73", "#F0E442", "#0072B2", "#D55E00", "#CC79A7", "#000000"]);
    expect(Object.isFrozen(OKABE_ITO)).toBe(true);
    expect(categoryColor(9)).toBe(OKABE_ITO[1]);
    expect(categoryColor(-1)).toBe(OKABE_ITO[7]);
    expect(categoryDash(0)).toBe("solid");
  });

  it("cividis and PuOr stops are 11 valid hex colours; cividis runs dark to light", () => {
    for (const stops of [CIVIDIS, PUOR]) {
      expect(stops).toHaveLength(11);
      for (const c of stops) expect(c).toMatch(/^#[0-9A-F]{6}$/);
    }
    const lum = CIVIDIS.map(relativeLuminance);
    for (let i = 1; i < lum.length; i++) expect(lum[i]).toBeGreaterThan(lum[i - 1]); // monotone: perceptually ordered
    expect(cividis(0)).toBe(CIVIDIS[0]);
    expect(cividis(1)).toBe(CIVIDIS[10]);
    expect(cividis(-5)).toBe(CIVIDIS[0]);
    expect(cividis(Number.NaN)).toBe(CIVIDIS[0]);
  });

  it("diverging map is light at 0 and dark at both ends", () => {
    expect(diverging(0.5)).toBe(PUOR[5]);
    expect(relativeLuminance(diverging(0.5))).toBeGreaterThan(0.85);
    expect(relativeLuminance(diverging(0))).toBeLessThan(0.1);
    expect(relativeLuminance(diverging(1))).toBeLessThan(0.1);
  });

  it("interpolates linearly between stops", () => {
    expect(interpolateStops(["#000000", "#FFFFFF"], 0.5)).toBe("#808080");
    expect(() => interpolateStops(["red", "#FFFFFF"], 0.5)).toThrow(/#rrggbb/);
  });

  it("colorScale maps a domain (sequential) or symmetric range (diverging)", () => {
    const seq = colorScale({ domain: [10, 20] });
    expect(seq(10)).toBe(CIVIDIS[0]);
    expect(seq(20)).toBe(CIVIDIS[10]);
    const div = colorScale({ domain: [-1, 4], scheme: "diverging" });
    expect(div(0)).toBe(PUOR[5]);
    expect(div(-4)).toBe(PUOR[0]);
    expect(div(4)).toBe(PUOR[10]);
    expect(colorScale({ domain: [3, 3] })(3)).toBe(CIVIDIS[0]);
  });

  it("text colour on every heatmap colour meets WCAG AA for large text (3:1)", () => {
    for (let i = 0; i <= 20; i++) {
      for (const bg of [cividis(i / 20), diverging(i / 20)]) {
        expect(contrastRatio(bg, textColorOn(bg))).toBeGreaterThanOrEqual(3);
      }
    }
    expect(textColorOn("#00224E")).toBe("#FFFFFF");
    expect(textColorOn("#FEE838")).toBe("#000000");
    expect(contrastRatio("#000000", "#FFFFFF")).toBeCloseTo(21, 5);
  });
});
