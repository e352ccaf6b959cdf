// The lesson page on a phone (390 x 844, issue 33): the header and the "Your copy" panel leave
// the screen to the notebook, nothing is cut off at the screen's edge, code does not scroll
// sideways. No Python is needed: the kernel's files are refused, the notebook opens without it.
import { expect, test } from "@playwright/test";
import { editAndSave, manifest, notebookFrame, waitForNotebook } from "./shell-helpers.mjs";

const lesson = manifest().lessons.find((l) => l.id.startsWith("04a"));
test.use({ viewport: { width: 390, height: 844 }, hasTouch: true, isMobile: true });
test.beforeEach(async ({ context }) => {
  await context.route("**/lite/static/pyodide/**", (route) => route.abort());
});

test("on a phone: the title is not cut, the Your copy panel is compact, code wraps, no badge or menu is cut off", async ({ page }) => {
  await page.goto(`lesson.html?id=${lesson.id}`);
  await waitForNotebook(page);
  await editAndSave(page, 0, "# my note\n");
  await page.reload(); // an edited lesson, opened again: the panel shows once
  await waitForNotebook(page);
  await expect(page.locator("#update-panel")).toBeVisible();
  const header = await page.evaluate(() => {
    const h = document.getElementById("lesson-title");
    return { width: h.clientWidth, scroll: h.scrollWidth, lines: Math.round(h.clientHeight / parseFloat(getComputedStyle(h).lineHeight)),
      panel: document.getElementById("update-panel").getBoundingClientRect().height,
      frameTop: document.getElementById("lesson-frame").getBoundingClientRect().top };
  });
  expect(header.scroll).toBeLessThanOrEqual(header.width + 1); // the whole title, on up to two lines
  expect(header.width).toBeGreaterThan(300);
  expect(header.panel).toBeLessThan(150); // was ~270 of 844 px
  test.info().annotations.push({ type: "phone layout", description: JSON.stringify(header) });

  const frame = notebookFrame(page);
  const inner = page.frameLocator("#lesson-frame");
  // no "Not Trusted" badge (the course's notebooks need no trust step; it was cut off at the edge)
  await expect(inner.getByText("Not Trusted")).toHaveCount(0);
  // the first 30 code cells: none scrolls sideways (10 did)
  const sideways = await frame.evaluate(async () => {
    const scroller = document.querySelector(".jp-WindowedPanel-outer") || document.scrollingElement;
    let seen = new Map();
    for (let y = 0; y < 60 && seen.size < 30; y++) {
      for (const c of document.querySelectorAll(".jp-CodeCell")) {
        const s = c.querySelector(".cm-scroller");
        if (s && s.clientWidth && !seen.has(c.dataset.windowedListIndex ?? c)) seen.set(c.dataset.windowedListIndex ?? c, s.scrollWidth > s.clientWidth + 1);
      }
      scroller.scrollTop += scroller.clientHeight;
      await new Promise((r) => setTimeout(r, 50));
    }
    return { checked: seen.size, wide: [...seen.values()].filter(Boolean).length };
  });
  expect(sideways.checked).toBeGreaterThanOrEqual(10);
  expect(sideways.wide).toBe(0);
  // the Run menu fits the screen: its items, shortcuts included, end inside it
  await inner.getByRole("menuitem", { name: "Run" }).click();
  const menu = inner.locator(".lm-Menu").first();
  await expect(menu).toBeVisible();
  const overflow = await frame.evaluate(() => {
    const m = document.querySelector(".lm-Menu");
    const out = [];
    for (const el of m.querySelectorAll(".lm-Menu-itemLabel, .lm-Menu-itemShortcut")) {
      const r = el.getBoundingClientRect();
      if (r.width && r.right > window.innerWidth + 0.5) out.push(el.textContent);
    }
    return { right: m.getBoundingClientRect().right, width: window.innerWidth, out };
  });
  expect(overflow.out).toEqual([]);
  expect(overflow.right).toBeLessThanOrEqual(overflow.width + 0.5);
});
