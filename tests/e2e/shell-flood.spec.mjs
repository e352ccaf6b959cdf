// Output floods (issue 33): a cell that prints as fast as it can must leave the page and its Stop
// button usable. The kernel coalesces and caps each cell's output (site/lite/rlf_output_limit.py,
// put into the kernel by tools/kernel_prewarm.py); before that, `while True: print(i)` froze the
// page for minutes and Stop could not be clicked. How fast Stop answers under a flood is a figure
// for the bench (`npm run bench -- --only print-flood`), not an assertion here.
import { expect, test } from "@playwright/test";
import { cellText, manifest, runNewCell, waitForKernelIdle } from "./shell-helpers.mjs";

const lesson = manifest().lessons[0];

test("while a cell prints as fast as it can, Stop can be clicked and ends it, and the next cell runs", async ({ page }) => {
  await page.goto(`lesson.html?id=${lesson.id}`);
  await waitForKernelIdle(page);
  const index = await runNewCell(page, "i = 0\nwhile True:\n    print(i)\n    i += 1", { wait: false });
  await expect(page.locator("#kernel-status")).toHaveAttribute("data-status", "busy");
  // the flood is on, past the cap: the note says what was left out (the first lines are kept)
  await expect.poll(() => cellText(page, index), { timeout: 120_000 }).toContain("[output truncated:");
  const shown = await cellText(page, index);
  expect(shown.startsWith("0\n1\n2\n")).toBe(true);
  expect(shown).toMatch(/more lines? \([\d,]+ characters\) not shown; a cell shows its first 2,000 lines\] \(still running\)/);
  // the page still answers, and so does its Stop button (a frozen page never gets the click)
  await page.getByRole("button", { name: /Stop/ }).click({ timeout: 120_000 });
  await expect(page.locator("#lesson-message")).toContainText(/Stopping|restarting Python/);
  // the loop never asks stop_requested(), so, as for `while True: pass`, Python is restarted
  await expect(page.getByRole("alert")).toContainText("Python was restarted", { timeout: 120_000 });
  await waitForKernelIdle(page, 400_000); // a fresh Pyodide: on a loaded 2-core machine it took 116 s
  await expect(page.locator("#lesson-message")).not.toContainText("restarting Python");
  const next = await runNewCell(page, "print('after the flood', 6 * 7)");
  expect(await cellText(page, next)).toBe("after the flood 42\n");
  // the head kept: 2,000 lines, in order
  const lines = (await cellText(page, index)).split("\n");
  expect(lines.slice(0, 2000)).toEqual(Array.from({ length: 2000 }, (_, k) => String(k)));
});

test("a bounded flood shows all its lines below the cap, in order, with no note", async ({ page }) => {
  await page.goto(`lesson.html?id=${lesson.id}`);
  await waitForKernelIdle(page);
  const index = await runNewCell(page, "for i in range(1500):\n    print(i)\nprint('done')");
  const text = await cellText(page, index);
  expect(text).toBe(Array.from({ length: 1500 }, (_, k) => `${k}\n`).join("") + "done\n");
});
