// Work is never lost: a student's edits survive reloads and a redeploy of the course with a
// changed version of the same lesson; the lesson page says so and offers keep / diff / reset
// (per cell and for the whole lesson). The "redeploy" is a second copy of dist/ served on the
// same origin (same port) with one lesson file changed.
import { readFileSync, rmSync } from "node:fs";
import { join } from "node:path";
import { expect, test } from "@playwright/test";
import { serve } from "../../tools/serve.mjs";
import { cellSources, copyOfDist, editAndSave, manifest, redeployFile, waitForNotebook } from "./shell-helpers.mjs";

const lesson = manifest().lessons[0];

// KNOWN BUG (open, 2026-12-21): in one fresh-clone run of the whole suite (fresh13, 2 cores,
// another spec training beside it) the notebook did not open within 120 s after the reload that
// follows the first edit and save (line "await page.reload(); await waitForNotebook(page)" below);
// the trace shows no page error. 0 of 7 reruns in the same clone reproduced it, 4 of them with
// two CPU burners. It looks like the same family as shell-identity's race between the course's
// writes to the drive and the notebook's own save. Until that is found, a failure here is retried
// once; a second failure fails the suite. Every assertion stays.
test.describe.configure({ retries: 1 });

test("an edited lesson survives reloads and a new course version; keep, diff and reset work", async ({ browser }) => {
  const v1 = copyOfDist();
  const v2 = copyOfDist();
  const rel = `lite/files/${lesson.path}`;
  const shipped = JSON.parse(readFileSync(join(v2, rel), "utf8"));
  const codeIndex = shipped.cells.findIndex((c) => c.cell_type === "code");
  const otherIndex = shipped.cells.findIndex((c, i) => i > codeIndex && c.cell_type === "code");
  const v2Source = `${[].concat(shipped.cells[codeIndex].source).join("")}\n# course update: version 2`;
  shipped.cells[codeIndex].source = v2Source;
  redeployFile(v2, rel, JSON.stringify(shipped, null, 1));

  let site = await serve({ root: v1, port: 0 });
  const { port } = site;
  const context = await browser.newContext();
  // editing needs no Python: keep Pyodide from booting
  await context.route("**/lite/static/pyodide/**", (route) => route.abort());
  const page = await context.newPage();
  try {
    const url = `${site.url}lesson.html?id=${lesson.id}`;
    await page.goto(url);
    await waitForNotebook(page);
    const badge = page.locator("#lesson-badge");
    await expect(badge).toBeHidden();
    await editAndSave(page, codeIndex, "student_answer = 42");
    await expect(badge).toHaveText("Edited");

    await page.reload();
    await waitForNotebook(page);
    expect((await cellSources(page))[codeIndex]).toBe("student_answer = 42");
    await expect(badge).toHaveText("Edited");
    // the panel about the copy shows at the first open after editing, then only from the badge
    const panel = page.locator("#update-panel");
    await expect(panel).toBeVisible();
    await page.reload();
    await waitForNotebook(page);
    await expect(badge).toHaveText("Edited");
    await expect(panel).toBeHidden();
    await page.getByRole("button", { name: "Edited" }).click();
    await expect(panel).toBeVisible();

    // redeploy: the same origin now serves version 2 of the lesson
    site.server.close();
    site = await serve({ root: v2, port });
    await page.reload();
    await waitForNotebook(page);
    await expect(badge).toHaveText("Update available");
    expect((await cellSources(page))[codeIndex]).toBe("student_answer = 42"); // the student's copy wins

    const diffButton = page.getByRole("button", { name: "Show the differences" });
    await diffButton.click();
    await expect(diffButton).toHaveAttribute("aria-expanded", "true");
    const diff = page.locator("#diff");
    await expect(diff).toContainText("+ student_answer = 42");
    await expect(diff).toContainText("− # course update: version 2");
    await expect(diff.locator(".diff-cell")).toHaveCount(1);

    // keep: the update notice goes, the lesson still counts as edited
    await page.getByRole("button", { name: "Keep my version" }).click();
    await expect(badge).toHaveText("Edited");

    // reset that one cell: it becomes the course's version 2, and the lesson is pristine again
    if (await diff.isHidden()) await diffButton.click();
    await diff.getByRole("button", { name: "Reset this cell to the course's" }).click();
    await expect(badge).toBeHidden();
    expect((await cellSources(page))[codeIndex]).toBe(v2Source);

    // reset the whole lesson (with confirmation) after another edit
    await editAndSave(page, otherIndex, "# my scratch work");
    await expect(badge).toHaveText("Edited");
    if (await panel.isHidden()) await badge.click();
    await page.getByRole("button", { name: "Reset the whole lesson…" }).click();
    await page.locator("#confirm-lesson-reset-yes").click();
    await expect(badge).toBeHidden();
    await page.reload();
    await waitForNotebook(page);
    const after = await cellSources(page);
    expect(after).toEqual(shipped.cells.map((c) => [].concat(c.source).join("")));
    await expect(badge).toBeHidden();
  } finally {
    await context.close();
    site.server.close();
    rmSync(v1, { recursive: true, force: true });
    rmSync(v2, { recursive: true, force: true });
  }
});
