// Every visual fits its box at phone, tablet and desktop widths: no element of a visual sticks
// out of it (or out of the page), and no two text boxes (chart titles, legends, axis titles and
// tick labels, diagram labels, heatmap numbers) overlap, and axe finds nothing serious at that
// width (a diagram that scrolls sideways on a phone must be reachable by keyboard). One page
// load per width: the gallery renders every shared fixture.
import { readFileSync } from "node:fs";
import { createRequire } from "node:module";
import { expect, test } from "@playwright/test";

const AXE = readFileSync(createRequire(import.meta.url).resolve("axe-core/axe.min.js"), "utf8");

const WIDTHS = [360, 768, 1280];

// Runs in the page: a list of problems, empty when everything fits.
function measure() {
  const problems = [];
  const vw = document.documentElement.clientWidth;
  const box = (el) => el.getBoundingClientRect();
  const name = (el) => el.getAttribute("data-testid") || el.getAttribute("class")?.baseVal || el.getAttribute("class") || el.tagName;
  const visible = (r) => r.width > 0.5 && r.height > 0.5;
  const scrolls = (el) => {
    for (let p = el.parentElement; p; p = p.parentElement) {
      if (p.classList?.contains("rlf-viz")) return null;
      const ox = getComputedStyle(p).overflowX;
      if (ox === "auto" || ox === "scroll") return p;
    }
    return null;
  };
  if (document.documentElement.scrollWidth > vw + 1) {
    problems.push(`page is ${document.documentElement.scrollWidth}px wide in a ${vw}px viewport`);
  }
  const roots = [...document.querySelectorAll(".rlf-viz")].filter((el) => !el.parentElement.closest(".rlf-viz"));
  for (const root of roots) {
    const R = box(root);
    const where = root.closest("[data-testid^=gallery-]")?.getAttribute("data-testid") ?? name(root);
    if (R.right > vw + 1) problems.push(`${where}: visual ends at ${Math.round(R.right)}px, viewport ${vw}px`);
    // 1. nothing outside the visual's box (children of a horizontal scroller: outside the scroller)
    for (const el of root.querySelectorAll("svg, svg text, svg rect, svg path, svg circle, div, p, button, figure")) {
      if (el.closest("[style*='clip:rect'], [hidden]")) continue; // screen-reader-only text, hidden tips
      const r = box(el);
      if (!visible(r)) continue;
      // inside a horizontal scroller (a wide diagram on a phone) the content may be wider than
      // the view: it scrolls, nothing is cut; the scroller itself must fit
      if (scrolls(el)) continue;
      if (r.left < R.left - 1 || r.right > R.right + 1) {
        problems.push(`${where}: ${name(el)} spans ${Math.round(r.left)}..${Math.round(r.right)}, its box ${Math.round(R.left)}..${Math.round(R.right)}`);
      }
    }
    // a Plotly chart no wider than the element that holds it
    for (const svg of root.querySelectorAll(".js-plotly-plot .main-svg")) {
      const holder = svg.closest(".js-plotly-plot");
      if (box(svg).width > box(holder).width + 1) problems.push(`${where}: Plotly chart ${Math.round(box(svg).width)}px in a ${Math.round(box(holder).width)}px box`);
    }
    // 2. text boxes do not overlap
    const texts = [];
    const add = (el, kind) => {
      const r = box(el);
      if (visible(r)) texts.push({ el, kind, r });
    };
    root.querySelectorAll(".rlf-viz-chart-title").forEach((el) => add(el, "chart title"));
    root.querySelectorAll(".js-plotly-plot").forEach((gd) => {
      gd.querySelectorAll(".gtitle").forEach((el) => add(el, "plotly title"));
      gd.querySelectorAll(".legend .bg").forEach((el) => add(el, "legend"));
      gd.querySelectorAll(".g-xtitle, .g-ytitle, .g-y2title, .g-y3title").forEach((el) => add(el, "axis title"));
      gd.querySelectorAll(".xtick text, .ytick text, .y2tick text, .y3tick text").forEach((el) => add(el, "tick"));
    });
    root.querySelectorAll("svg:not(.main-svg) text").forEach((el) => {
      if (!el.closest(".js-plotly-plot")) add(el, "label");
    });
    root.querySelectorAll("pre, [data-testid^=backup-line-]").forEach((el) => add(el, "arithmetic"));
    for (let i = 0; i < texts.length; i++) {
      for (let j = i + 1; j < texts.length; j++) {
        const a = texts[i];
        const b = texts[j];
        if (a.el.contains(b.el) || b.el.contains(a.el)) continue;
        const dx = Math.min(a.r.right, b.r.right) - Math.max(a.r.left, b.r.left);
        const dy = Math.min(a.r.bottom, b.r.bottom) - Math.max(a.r.top, b.r.top);
        if (dx > 1 && dy > 1) {
          problems.push(`${where}: ${a.kind} "${(a.el.textContent || name(a.el)).slice(0, 40)}" overlaps ${b.kind} "${(b.el.textContent || name(b.el)).slice(0, 40)}"`);
        }
      }
    }
  }
  return { problems, nVisuals: roots.length };
}

for (const width of WIDTHS) {
  test(`every visual fits its box and no text overlaps at ${width} px`, async ({ browser }) => {
    const page = await browser.newPage({ viewport: { width, height: 900 } });
    await page.goto("src/viz/gallery.html");
    await page.locator('body[data-gallery-ready="true"]').waitFor({ timeout: 60_000 });
    // Plotly redraws once its box has its final width (ResizeObserver -> next frame)
    await page.waitForTimeout(400);
    const { problems, nVisuals } = await page.evaluate(measure);
    expect(nVisuals).toBeGreaterThanOrEqual(8);
    expect(problems).toEqual([]);
    await page.addScriptTag({ content: AXE });
    const serious = await page.evaluate(async () =>
      (await window.axe.run(document, { resultTypes: ["violations"] })).violations
        .filter((v) => v.impact === "serious" || v.impact === "critical")
        .map((v) => `${v.id}: ${v.nodes.map((n) => n.target.join(" ")).slice(0, 3).join(" | ")}`));
    expect(serious).toEqual([]);
    await page.close();
  });
}

test("a Q-table tooltip stays on a 390 px screen, also for the right-hand column", async ({ browser }) => {
  const page = await browser.newPage({ viewport: { width: 390, height: 900 } });
  await page.goto("src/viz/gallery.html");
  await page.locator('body[data-gallery-ready="true"]').waitFor({ timeout: 60_000 });
  const table = page.getByTestId("q-table").first();
  for (const s of [3, 7, 0]) { // right-hand column, and the left one for comparison
    await table.getByTestId(`q-cell-${s}`).hover();
    const tip = table.getByTestId("q-table-tooltip");
    await expect(tip).toBeVisible();
    const box = await tip.boundingBox();
    const frame = await table.boundingBox();
    expect(box.x).toBeGreaterThanOrEqual(0);
    expect(box.x + box.width).toBeLessThanOrEqual(Math.max(390, frame.x + frame.width) + 0.5);
  }
  await page.close();
});

// issue 33: on a phone the backup diagram scrolls sideways, and its "γ = 0.9" sat at the far
// right, out of view until scrolled. Every backup diagram's γ must show without scrolling.
test("a backup diagram's γ shows without scrolling on a 390 px screen", async ({ browser }) => {
  const page = await browser.newPage({ viewport: { width: 390, height: 844 } });
  await page.goto("src/viz/gallery.html");
  await page.locator('body[data-gallery-ready="true"]').waitFor({ timeout: 60_000 });
  const labels = await page.getByTestId("backup-gamma").evaluateAll((els) => els.map((el) => {
    const r = el.getBoundingClientRect();
    const scroller = el.closest(".rlf-viz-scroll");
    const s = (scroller ?? document.documentElement).getBoundingClientRect();
    return { text: el.textContent, left: r.left, right: r.right, visible: [s.left, Math.min(s.right, 390)], wide: scroller ? scroller.scrollWidth > scroller.clientWidth : false };
  }));
  expect(labels.length).toBeGreaterThanOrEqual(2);
  expect(labels.some((l) => l.wide)).toBe(true); // at least one diagram is wider than the phone
  for (const l of labels) {
    expect(l.text).toMatch(/^γ = /);
    expect(l.left).toBeGreaterThanOrEqual(l.visible[0] - 0.5);
    expect(l.right).toBeLessThanOrEqual(l.visible[1] + 0.5);
  }
  await page.close();
});
