// Offline after the first visit: with the server gone and the browser offline, the front page
// and every lesson (also one never opened) open and run, from the course's service worker cache.
import { readFileSync, rmSync } from "node:fs";
import { join } from "node:path";
import { expect, test } from "@playwright/test";
import { serve } from "../../tools/serve.mjs";
import { cellText, copyOfDist, manifest, redeployFile, runNewCell, waitForKernelIdle } from "./shell-helpers.mjs";

const { lessons } = manifest();

// This file keeps the screencast in its traces, as every spec had until 4c98bab. Without it the
// repeat visit below lost 1-4 of JupyterLab's chunk loads (net::ERR_ABORTED ~150-230 ms after
// the navigation, ChunkLoadError, the kernel never started) in both fresh-clone runs of
// 4c98bab, and in none of the runs before: a race on a repeat visit that comes straight after
// the first one, not yet explained (see the closing note of 2026-12-18). With the screencast on,
// which slows the pages, it has not happened in any run so far; the race itself stays to fix.
// DOM snapshots are not part of that: they were on in the 4c98bab runs that failed. Left out,
// the spec alone took 71 CPU-s against 104 (2 cores, idle, 2026-12-22) and passed 3 of 3 runs
// with two CPU burners beside it.
test.use({ trace: { mode: "retain-on-failure", screenshots: true, snapshots: false, sources: true } });

// Repeat visits: the service worker answers every file the deploy's manifest lists from its
// cache (sha256-tagged), so the network sees only the pages and the manifest. A redeploy
// changes a file and its sha256 in the manifest: that file, and only that, is fetched again.
// Then offline: with the server gone and the browser offline, lessons open and run. (One test:
// as two, each paid for its own copy of dist/, first visit and offline copy, ~40 s of a core.)
test("a repeat visit fetches only pages and the manifest; a redeployed file is fetched again; offline, lessons run", async ({ browser }) => {
  const dir = copyOfDist();
  const site = await serve({ root: dir, port: 0 });
  const log = [];
  site.server.on("request", (req) => log.push((req.url || "").split("?")[0]));
  const context = await browser.newContext();
  const page = await context.newPage();
  const lesson = lessons[0];
  try {
    await page.goto(`${site.url}index.html`);
    await expect(page.locator("#offline-status")).toHaveText("Available offline.", { timeout: 120_000 });
    await page.goto(`${site.url}lesson.html?id=${lesson.id}`);
    await waitForKernelIdle(page);

    log.length = 0;
    await page.goto(`${site.url}lesson.html?id=${lesson.id}`);
    await waitForKernelIdle(page);
    const pyodideFiles = log.filter((p) => p.startsWith("/lite/static/pyodide/"));
    expect(pyodideFiles).toEqual([]);
    // the two navigations (the lesson page and the notebook inside it), their manifests, the
    // shell's own no-cache reads; nothing of JupyterLite's or Pyodide's files
    expect(log.filter((p) => p.startsWith("/lite/build/") || p.startsWith("/lite/extensions/"))).toEqual([]);
    expect(log).toContain("/precache.json");
    // the cached copies are decoded bodies: none may claim the wire's gzip encoding or length,
    // tagged or not (the manifest itself is kept untagged; served offline with the wire's
    // length, a copy is cut off)
    const wrong = await page.evaluate(async () => {
      const cache = await caches.open("rlf-offline-v1");
      const bad = [];
      let tagged = 0;
      let all = 0;
      for (const req of await cache.keys()) {
        const res = await cache.match(req);
        all++;
        if (res.headers.get("x-rlf-sha256")) tagged++;
        if (res.headers.get("content-encoding") || res.headers.get("content-length")) bad.push(req.url);
      }
      return { tagged, all, bad: bad.slice(0, 5), manifest: (await cache.keys()).some((r) => r.url.endsWith("/precache.json")) };
    });
    expect(wrong.bad).toEqual([]);
    expect(wrong.tagged).toBeGreaterThan(100);
    expect(wrong.manifest).toBe(true);
    console.log(`[shell-offline] repeat visit asked the server for ${log.length} files: ${[...new Set(log)].join(" ")}`);

    // redeploy: the lock changes (as a new build would change it) and so does its manifest entry
    const lockRel = "lite/static/pyodide/pyodide-lock.json";
    redeployFile(dir, lockRel, readFileSync(join(dir, lockRel), "utf8") + "\n");

    log.length = 0;
    await page.goto(`${site.url}lesson.html?id=${lesson.id}`);
    await waitForKernelIdle(page);
    expect(log.filter((p) => p.startsWith("/lite/static/pyodide/"))).toEqual(["/lite/static/pyodide/pyodide-lock.json"]);
    // and the new copy is what is kept: the next visit takes it from the cache again
    log.length = 0;
    await page.goto(`${site.url}lesson.html?id=${lesson.id}`);
    await waitForKernelIdle(page);
    expect(log.filter((p) => p.startsWith("/lite/static/pyodide/"))).toEqual([]);

    // Then the network goes: the server stops and the browser is offline. The front page and
    // every lesson (also one never opened) open and run from the cache, the redeployed lock too.
    site.server.close();
    site.server.closeAllConnections();
    await context.setOffline(true);

    await page.goto(`${site.url}index.html`);
    await expect(page.locator("#lessons li")).toHaveCount(lessons.length);
    // the playgrounds work offline, so the front page lists them (a HEAD request hid them: the
    // service worker keeps GETs only, issue 33)
    await expect(page.locator("#playgrounds")).toBeVisible();
    await expect(page.locator("#playgrounds li:not([hidden])")).toHaveCount(3);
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
