// The design tokens (site/src/shell/tokens.css) share the visualisers' colour roles and keep
// text readable in both colour schemes.
import { readFileSync } from "node:fs";
import { describe, expect, it } from "vitest";
import { contrastRatio, ROLE_COLORS } from "../../site/src/viz/shared/palette.js";

const css = readFileSync(new URL("../../site/src/shell/tokens.css", import.meta.url), "utf8");
const block = (re) => Object.fromEntries([...(re.exec(css)?.[1] ?? "").matchAll(/--([\w-]+):\s*(#[0-9A-Fa-f]{6})/g)].map((m) => [m[1], m[2].toUpperCase()]));
const light = block(/:root\s*\{([\s\S]*?)\n\}/);
const dark = { ...light, ...block(/prefers-color-scheme: dark\)\s*\{\s*:root\s*\{([\s\S]*?)\}/) };

describe("design tokens", () => {
  it("carry the visualisers' Okabe–Ito roles unchanged", () => {
    for (const role of ["primary", "accent", "highlight", "secondary", "positive", "ink"]) {
      expect(light[`rlf-${role}`]).toBe(ROLE_COLORS[role].toUpperCase());
    }
  });

  it("have a dark scheme that changes the page colours", () => {
    expect(Object.keys(dark).length).toBe(Object.keys(light).length);
    expect(dark.bg).not.toBe(light.bg);
    expect(dark.text).not.toBe(light.text);
  });

  for (const [scheme, t] of [["light", light], ["dark", dark]]) {
    it(`keep text at 4.5:1 or more in the ${scheme} scheme`, () => {
      const pairs = [["text", "bg"], ["text", "surface"], ["text-muted", "bg"], ["text-muted", "surface"], ["link", "bg"], ["link", "surface"],
        ["button-text", "button-bg"], ["button-text", "button-hover"], ["pressed-text", "pressed-bg"], ["danger", "bg"], ["warn-text", "warn-bg"], ["viz-text", "viz-bg"]];
      const low = pairs.map(([f, b]) => [f, b, contrastRatio(t[f], t[b])]).filter(([, , r]) => r < 4.5);
      expect(low).toEqual([]);
      expect(contrastRatio(t.focus, t.bg)).toBeGreaterThanOrEqual(3); // focus ring: non-text contrast
    });
  }
});
