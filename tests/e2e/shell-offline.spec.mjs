// Offline after the first visit: with the server gone and the browser offline, the front page
// and every lesson (also one never opened) open and run, from the course's service worker cache.
import { rmSync } from "node:fs";
import { expect, test } from "@playwright/test";
import { serve } from "../../tools/serve.mjs";
import { cellText, copyOfDist, manifest, runNewCell, waitForKernelIdle } from "./shell-helpers.mjs";

const { lessons } = manifest();

test("after one online visit, lessons open and run with the network cut", async ({ browser }) => {
  const dir = copyOfDist();
  const site = await serve({ root: dir, port: 0 });
  const context = await browser.newContext();
  const page = await context.newPage();
  try {
    await page.goto(`${site.url}index.html`);
    await expect(page.locator("#offline-status")).toHaveText("Available offline.", { timeout: 120_000 });
    const first = lessons[0];
    await page.goto(`${site.url}lesson.html?id=${first.id}`);
    await waitForKernelIdle(page);

    // the network goes: the server stops and the browser is offline
    site.server.close();
    site.server.closeAllConnections();
    await context.setOffline(true);

    await page.goto(`${site.url}index.html`);
    await expect(page.locator("#lessons li")).toHaveCount(lessons.length);
    // really offline: anything not in the cache fails
    expect(await page.evaluate(() => fetch(`./not-cached-${Date.now()}.txt`).then(() => "fetched", () => "failed"))).toBe("failed");

    const other = lessons[lessons.length - 1]; // never opened online
    const t0 = Date.now();
    await page.goto(`${site.url}lesson.html?id=${other.id}`);
    await waitForKernelIdle(page);
    const idle = (Date.now() - t0) / 1000;
    const index = await runNewCell(page, [
      "import numpy as np, gymnasium as gym, matplotlib",
      "import rlf.tabular",
      "env = gym.make('FrozenLake-v1')",
      "print('offline ok', int(np.arange(4).sum()), env.observation_space.n)",
    ].join("\n"));
    expect(await cellText(page, index)).toBe("offline ok 6 16\n");
    test.info().annotations.push({ type: "offline: navigation -> kernel idle", description: `${idle.toFixed(1)} s` });
    console.log(`[shell-offline] offline lesson start: navigation -> kernel idle ${idle.toFixed(1)} s`);
  } finally {
    await context.close();
    site.server.close();
    rmSync(dir, { recursive: true, force: true });
  }
});
