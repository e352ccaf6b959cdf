// The visualiser gallery (every shared fixture, rendered by the built site): drawn numbers equal
// the payloads the Python builders produced, keyboard and toggles work, axe finds nothing serious.
import { readFileSync } from "node:fs";
import { createRequire } from "node:module";
import { join } from "node:path";
import { expect, test } from "@playwright/test";

const require = createRequire(import.meta.url);
const FIX = join(import.meta.dirname, "..", "fixtures", "viz");
const fixture = (name) => JSON.parse(readFileSync(join(FIX, `${name}.json`), "utf8"));

test.beforeEach(async ({ page }) => {
  await page.goto("src/viz/gallery.html");
  await page.locator('body[data-gallery-ready="true"]').waitFor({ timeout: 60_000 });
});

test("heatmap cells show the payload's values; terminal cells have no arrows", async ({ page }) => {
  const p = fixture("q-table-frozenlake");
  const host = page.getByTestId("gallery-q-table-frozenlake");
  for (let s = 0; s < p.value.length; s++) {
    const text = await host.getByTestId(`q-cell-text-${s}`).textContent();
    if (!p.terminal[s]) expect(Number(text)).toBeCloseTo(p.value[s], p.digits);
    expect(await host.locator(`[data-testid^="q-arrow-${s}-"]`).count()).toBe(p.terminal[s] ? 0 : p.greedy[s].length);
  }
});

test("a backup diagram shows the Bellman result computed in Python; the max toggle switches it", async ({ page }) => {
  const p = fixture("backup-v-tiny");
  const host = page.getByTestId("gallery-backup-v-tiny");
  await expect(host.getByTestId("backup-result")).toHaveAttribute("data-value", String(p.variants.expectation.result));
  await host.getByTestId("backup-mode-optimality").focus();
  await page.keyboard.press("Enter");
  await expect(host.getByTestId("backup-result")).toHaveAttribute("data-value", String(p.variants.optimality.result));
});

test("the gallery has no serious or critical accessibility violations", async ({ page }) => {
  await page.addScriptTag({ path: require.resolve("axe-core/axe.min.js") });
  const serious = await page.evaluate(async () => {
    const r = await window.axe.run(document, { resultTypes: ["violations"] });
    return r.violations.filter((v) => ["serious", "critical"].includes(v.impact)).map((v) => `${v.id}: ${v.nodes.length}`);
  });
  expect(serious).toEqual([]);
});
