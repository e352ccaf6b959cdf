// Helpers for the course-shell end-to-end tests (tests/e2e/shell-*.spec.mjs).
import { createHash } from "node:crypto";
import { cpSync, mkdtempSync, readFileSync, writeFileSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";
import { expect } from "@playwright/test";

export const ROOT = join(import.meta.dirname, "..", "..");
export const DIST = join(ROOT, "dist");
export const AXE = join(ROOT, "node_modules", "axe-core", "axe.min.js");

export function manifest(dist = DIST) {
  return JSON.parse(readFileSync(join(dist, "lessons.json"), "utf8"));
}

// A private copy of the built site (to serve on its own port, change, or take away).
export function copyOfDist() {
  const dir = mkdtempSync(join(tmpdir(), "rlf-dist-"));
  cpSync(DIST, dir, { recursive: true });
  return dir;
}

// Change one file of a copy of the site as a rebuild would: its bytes and its sha256 in the
// deploy's manifest (precache.json), which the service worker reads at every navigation.
export function redeployFile(dir, rel, text) {
  writeFileSync(join(dir, rel), text);
  const path = join(dir, "precache.json");
  const precache = JSON.parse(readFileSync(path, "utf8"));
  const entry = precache.files.find((f) => f.path === rel);
  if (!entry) throw new Error(`${rel} is not in ${path}`);
  entry.sha256 = createHash("sha256").update(text).digest("hex");
  entry.bytes = Buffer.byteLength(text);
  writeFileSync(path, JSON.stringify(precache));
}

// The notebook app inside the lesson page.
export function lessonFrame(page) {
  return page.frameLocator("#lesson-frame");
}

export function notebookFrame(page) {
  return page.frames().find((f) => f.url().includes("/lite/notebooks/"));
}

export async function waitForKernelIdle(page, timeout = 180_000) {
  await expect(page.locator("#kernel-status")).toHaveAttribute("data-status", "idle", { timeout });
}

// Append a code cell to the open notebook and run it; resolves when the run was started
// (pass wait: true to wait for it to finish). Returns the new cell's index.
export async function runNewCell(page, source, { wait = true } = {}) {
  const frame = notebookFrame(page);
  return frame.evaluate(async ({ source, wait }) => {
    const app = window.jupyterapp;
    const nb = app.shell.currentWidget.content;
    const index = nb.model.cells.length;
    nb.model.sharedModel.insertCell(index, { cell_type: "code", source, metadata: {}, outputs: [], execution_count: null });
    nb.activeCellIndex = index;
    const done = app.commands.execute("notebook:run-cell");
    if (wait) await done;
    return index;
  }, { source, wait });
}

export async function cellText(page, index) {
  return notebookFrame(page).evaluate((i) => {
    const outs = window.jupyterapp.shell.currentWidget.content.model.cells.get(i).outputs.toJSON();
    return outs.map((o) => (o.output_type === "stream" ? [].concat(o.text).join("")
      : o.output_type === "error" ? `${o.ename}: ${o.evalue}` : [].concat((o.data || {})["text/plain"] || "").join(""))).join("");
  }, index);
}

// axe-core on the page (the notebook iframe is JupyterLab's own UI and is checked apart).
export async function seriousA11yViolations(page) {
  await page.addScriptTag({ path: AXE });
  const violations = await page.evaluate(async () => {
    const r = await window.axe.run(document, { iframes: false, resultTypes: ["violations"] });
    return r.violations.map((v) => ({ id: v.id, impact: v.impact, help: v.help, nodes: v.nodes.map((n) => n.target.join(" ")).slice(0, 5) }));
  });
  return violations.filter((v) => v.impact === "serious" || v.impact === "critical");
}

// Wait until the lesson's notebook is open in the iframe (the kernel may still be starting).
export async function waitForNotebook(page, timeout = 120_000) {
  await expect.poll(async () => {
    const f = notebookFrame(page);
    if (!f) return false;
    return f.evaluate(() => {
      const w = window.jupyterapp && window.jupyterapp.shell && window.jupyterapp.shell.currentWidget;
      return Boolean(w && w.context && w.context.isReady && w.content.model.cells.length);
    }).catch(() => false);
  }, { timeout, intervals: [250] }).toBe(true);
}

export async function cellSources(page) {
  return notebookFrame(page).evaluate(() => {
    const cells = window.jupyterapp.shell.currentWidget.content.model.cells;
    return Array.from({ length: cells.length }, (_, i) => cells.get(i).sharedModel.getSource());
  });
}

// Edit cell `index` of the open notebook as a student would, and save it.
export async function editAndSave(page, index, source) {
  await notebookFrame(page).evaluate(async ({ index, source }) => {
    const panel = window.jupyterapp.shell.currentWidget;
    panel.content.model.cells.get(index).sharedModel.setSource(source);
    await panel.context.save();
  }, { index, source });
}
