// Text first (site/src/shell/lesson-loading.js, lesson-text.js): the lesson page draws the
// lesson's text from its .ipynb before the notebook app has loaded, with a loading line that
// says what is loading and how much, and gives way to the real notebook once the app has drawn
// it; the line goes when Python is ready. Slowness is not timed here (that is the bench,
// `--network`): the notebook app's requests are held back instead, so the order is certain.
import { readFileSync, statSync } from "node:fs";
import { join } from "node:path";
import { expect, test } from "@playwright/test";
import { DIST, manifest, notebookFrame, seriousA11yViolations } from "./shell-helpers.mjs";
import { inlineSpans, lessonTextSpec, plainTex } from "../../site/src/shell/lesson-text.js";
import { pythonStartFiles } from "../../site/src/shell/lesson-loading.js";

const lesson = manifest().lessons[0];
const notebook = JSON.parse(readFileSync(join(DIST, "lite", "files", lesson.path), "utf8"));
const flat = (spans) => spans.map((s) => (s.kind === "math" ? plainTex(s.text) : s.text ?? flat(s.spans))).join("");

// Hold every request of the notebook app (lite/, but not the lesson files it serves, which
// the page reads itself) until release() is called.
async function holdLite(context) {
  let release;
  const gate = new Promise((r) => { release = r; });
  await context.route((url) => url.pathname.includes("/lite/") && !url.pathname.includes("/lite/files/"), async (route) => {
    await gate;
    await route.continue().catch(() => {});
  });
  return release;
}

test("the lesson's text is readable before the notebook app loads, then gives way to the notebook", async ({ page, context }) => {
  await context.route("**/lite/static/pyodide/**", (route) => route.abort()); // no Python needed here
  const release = await holdLite(context);
  await page.goto(`lesson.html?id=${lesson.id}`);
  const copy = page.locator("[data-lesson-text]");
  const spec = lessonTextSpec(notebook);
  await expect(copy.locator("h2").first()).toHaveText(flat(inlineSpans(spec[0].blocks[0].text)));
  await expect(copy.locator("pre.lesson-text-code")).toHaveCount(spec.filter((p) => p.kind === "code").length);
  await expect(copy.locator("pre.lesson-text-code").first()).toHaveText(spec.find((p) => p.kind === "code").text);
  // nothing of the notebook app has arrived, yet the page says what it is waiting for
  await expect(page.locator(".lesson-loading")).toContainText("Loading the notebook app and Python");
  await expect(page.locator(".lesson-loading [role=status]")).toHaveText(/text is shown/);
  // a keyboard reader can scroll the copy; it is labelled; axe finds nothing serious
  await copy.focus();
  await expect(copy).toBeFocused();
  await expect(copy).toHaveAttribute("aria-label", /reading copy/);
  expect(await seriousA11yViolations(page)).toEqual([]);
  release();
  await expect(copy).toHaveCount(0, { timeout: 180_000 });
  await expect(page.frameLocator("#lesson-frame").locator(".jp-Notebook .jp-Cell").first()).toBeVisible();
  await expect(page.locator(".lesson-loading")).toContainText("Notebook ready.");
});

test("the loading line counts Python's start files and goes once Python is ready", async ({ page }) => {
  const lite = join(DIST, "lite");
  const files = pythonStartFiles(JSON.parse(readFileSync(join(lite, "static", "pyodide", "pyodide-lock.json"), "utf8")),
    JSON.parse(readFileSync(join(lite, "jupyter-lite.json"), "utf8")));
  const total = files.reduce((s, f) => s + statSync(join(lite, "static", "pyodide", f)).size, 0);
  await page.addInitScript(() => {
    self.rlfLines = [];
    const seen = () => {
      const t = document.querySelector(".lesson-loading span")?.textContent;
      if (t && self.rlfLines.at(-1) !== t) self.rlfLines.push(t);
    };
    document.addEventListener("DOMContentLoaded", () => new MutationObserver(seen).observe(document.body, { subtree: true, childList: true, characterData: true }));
  });
  await page.goto(`lesson.html?id=${lesson.id}`);
  await expect(page.locator("#kernel-status")).toHaveText("Python: ready", { timeout: 300_000 });
  await expect(page.locator(".lesson-loading")).toHaveCount(0);
  await expect(page.locator("[data-lesson-text]")).toHaveCount(0);
  const lines = await page.evaluate(() => self.rlfLines);
  // the total is the runtime and the start packages as built, counted as they arrived
  expect(lines.some((t) => t.includes(`of ${(total / 1e6).toFixed(1)} MB`) || t.includes(`all ${(total / 1e6).toFixed(1)} MB loaded`)), lines.join("\n")).toBe(true);
  expect(notebookFrame(page)).toBeTruthy();
});
