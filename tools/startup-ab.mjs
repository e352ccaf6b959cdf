// A/B a lesson's start-up between built sites, visited in turn in one browser run:
//   node tools/startup-ab.mjs DIST_A DIST_B [...]     (N=5 warm visits each by default)
// Each site gets its own server and browser context: one cold visit, then N warm ones
// interleaved with the other sites', so load changes hit all of them alike. Prints, per site,
// the cold visit and the warm medians: kernel worker created, kernel idle, `import numpy` done
// (seconds after navigation). To compare with an older commit:
//   git worktree add /tmp/old <commit> && cd /tmp/old && ln -s "$OLDPWD"/{node_modules,.venv,.cache} .
//   node tools/cli.mjs build && cd - && node tools/startup-ab.mjs /tmp/old/dist dist
import { parseCommandLine, parseOrUsage, UsageError } from "./args.mjs";
import { median } from "./bench-summary.mjs";
import { builtLessons, launchBrowser, waitForKernel } from "./run-lessons.mjs";
import { precompress, serve } from "./serve.mjs";

const USAGE = `usage: node tools/startup-ab.mjs DIST_A [DIST_B ...]   (env N: warm visits, default 5)
  --help                 this text`;
const { opts, exit } = parseOrUsage(() => {
  const { values, positionals } = parseCommandLine(process.argv.slice(2), { positionals: true });
  if (!values.help && !positionals.length) throw new UsageError("give the built sites to compare");
  return { help: values.help, roots: positionals };
}, USAGE);
if (exit !== undefined) process.exit(exit);
const { roots } = opts;
const N = Number(process.env.N || 5);
const id = builtLessons()[0].name;
const browser = await launchBrowser();
const sites = [];
for (const root of roots) {
  await precompress(root);
  const { server, url } = await serve({ root, port: 0 });
  const page = await (await browser.newContext()).newPage();
  const site = { root, server, url, page, t0: 0, worker: null, warm: [] };
  page.on("worker", (w) => {
    if (site.worker === null && w.url().includes("/pyodide-kernel-extension/static/")) site.worker = Date.now() - site.t0;
  });
  sites.push(site);
}

async function visit(site) {
  site.worker = null;
  site.t0 = Date.now();
  await site.page.goto(`${site.url}lesson.html?id=${encodeURIComponent(id)}`);
  let frame;
  while (!(frame = site.page.frames().find((f) => f.url().includes("/lite/notebooks/")))) await new Promise((r) => setTimeout(r, 50));
  await waitForKernel(frame, 240_000);
  const idle = Date.now() - site.t0;
  await frame.evaluate(async () => {
    const kernel = window.jupyterapp.shell.currentWidget.sessionContext.session.kernel;
    await kernel.requestExecute({ code: "import numpy", store_history: false }).done;
  });
  return { worker: site.worker / 1000, idle: idle / 1000, interactive: (Date.now() - site.t0) / 1000 };
}

try {
  for (const site of sites) {
    site.cold = await visit(site);
    await site.page.waitForFunction(() => JSON.parse(localStorage.getItem("rlf.offline/1") || "null")?.complete,
      null, { timeout: 180_000, polling: 250 });
  }
  for (let k = 0; k < N; k++) for (const site of sites) site.warm.push(await visit(site));
  for (const site of sites) {
    const warm = Object.fromEntries(["worker", "idle", "interactive"].map((key) => [key, median(site.warm.map((v) => v[key]))]));
    console.log(JSON.stringify({ site: site.root, cold: site.cold, warm_median: warm, warm: site.warm.map((v) => v.interactive) }));
  }
} finally {
  await browser.close();
  for (const site of sites) site.server.close();
}
