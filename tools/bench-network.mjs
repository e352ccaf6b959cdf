// The first visit on a student's connection (`npm run bench -- --only lesson-start --network
// 10mbit,3g`): a lesson opened through tools/throttle-proxy.mjs, so that the page, the service
// worker and the kernel's worker all share one slow link, cold (a fresh browser context) and
// warm (the same context again once the course was saved for offline use). The unthrottled
// figures are measured in the same run, through the same proxy passing everything through.
// Per visit, in seconds after navigation:
//   text       the lesson's text is on screen (the page's text-first copy, or the notebook's
//              rendered markdown, whichever is first)
//   notebook   the notebook app has drawn its cells with editors (reading and editing work)
//   kernel_idle, interactive   as the plain lesson-start bench (`import numpy` done)
// and the bytes that passed the link before `interactive`, by package.
import { median } from "./bench-summary.mjs";
import { NETWORKS, throttleProxy } from "./throttle-proxy.mjs";

// Runs in every frame before its scripts: stamps (epoch ms, at the next animation frame) when
// lesson text and the notebook's editors first appear. [data-lesson-text] is the lesson page's
// own copy of the text; .jp-RenderedMarkdown is JupyterLab's rendered markdown cell.
function phaseProbe() {
  if (self.rlfPhases) return;
  const marks = (self.rlfPhases = {});
  const stamp = (k) => requestAnimationFrame(() => { marks[k] ??= performance.timeOrigin + performance.now(); });
  const shown = (sel, min) => [...document.querySelectorAll(sel)].some((el) => el.textContent.trim().length >= min
    && el.getClientRects().length > 0);
  const tick = () => {
    if (document.body) {
      if (!marks.text && shown("[data-lesson-text], .jp-RenderedMarkdown", 40)) stamp("text");
      if (!marks.notebook && document.querySelector(".jp-Notebook .jp-Cell .cm-editor")) stamp("notebook");
    }
    if (!(marks.text && marks.notebook)) setTimeout(tick, 50);
  };
  tick();
}

// The package a request was for: a Pyodide package file by its name, else what part of the site.
export function packageOf(path) {
  const m = /\/static\/pyodide\/([^/]+)$/.exec(path);
  if (m) return /\.(whl|zip)$/.test(m[1]) && m[1] !== "python_stdlib.zip" ? m[1].split("-")[0].toLowerCase() : m[1];
  const ext = /\/lite\/extensions\/((?:@[^/]+\/)?[^/]+)\//.exec(path);
  if (ext) return `lite extension ${ext[1]}`;
  if (path.startsWith("/lite/")) return /\.ipynb$/.test(path) ? "lesson notebook" : "lite app";
  if (/\.ipynb$/.test(path)) return "lesson notebook";
  return "course shell";
}

function bytesByPackage(rows) {
  const out = {};
  for (const r of rows) out[packageOf(r.path)] = (out[packageOf(r.path)] || 0) + r.bytes;
  return Object.fromEntries(Object.entries(out).sort((a, b) => b[1] - a[1]).map(([k, v]) => [k, +(v / 1e6).toFixed(3)]));
}

async function phasesOf(page, t0) {
  let best = {};
  for (const f of page.frames()) {
    const m = await f.evaluate(() => self.rlfPhases || null).catch(() => null);
    for (const [k, v] of Object.entries(m || {})) if (Number.isFinite(v) && !(best[k] <= v)) best[k] = v;
  }
  best = Object.fromEntries(Object.entries(best).map(([k, v]) => [k, +((v - t0) / 1000).toFixed(3)]));
  return { text: best.text ?? null, notebook: best.notebook ?? null };
}

// One profile: a proxy of that network, `repeats` fresh contexts, each a cold then a warm visit.
async function profileRun({ browser, upstream, network, lesson, repeats, openLesson, watchExternal, load }) {
  const proxy = await throttleProxy(upstream, network);
  const rows = [];
  try {
    for (let i = 0; i < repeats; i++) {
      const context = await browser.newContext();
      await context.addInitScript(phaseProbe);
      const external = watchExternal(context, proxy.url);
      const page = await context.newPage();
      try {
        for (const visit of ["cold", "warm"]) {
          const l0 = load();
          const from = proxy.log.length;
          const t0 = Date.now();
          const r = await openLesson(page, proxy.url, lesson, proxy.log, 900_000);
          if (external.length) throw new Error(`requests off the site: ${external.slice(0, 5).join(", ")}`);
          const tReady = t0 + r.interactive_seconds * 1000;
          const phases = await phasesOf(page, t0);
          const sent = proxy.log.slice(from).filter((x) => x.end <= tReady + 50);
          const row = { name: "lesson-start-network", network, link: NETWORKS[network], lesson, visit, repeat: i,
            text_seconds: phases.text, notebook_seconds: phases.notebook, kernel_idle_seconds: r.kernel_idle_seconds,
            interactive_seconds: r.interactive_seconds, mb_before_interactive: +(sent.reduce((s, x) => s + x.bytes, 0) / 1e6).toFixed(2),
            requests: sent.length, mb_by_package: bytesByPackage(sent), marks: r.marks, load_start: l0, load_end: load() };
          rows.push(row);
          console.log(`[bench]   ${network} ${visit}: text ${row.text_seconds} s, notebook ${row.notebook_seconds} s, `
            + `kernel idle ${row.kernel_idle_seconds.toFixed(1)} s, numpy ${row.interactive_seconds.toFixed(1)} s, `
            + `${row.mb_before_interactive} MB in ${row.requests} requests (load ${l0.join(" ")})`);
          if (visit === "cold") {
            // the offline copy (the rest of the course) fills at full speed: it is not what is
            // measured, and at 3g it would take minutes; the warm visit is throttled again
            proxy.setThrottle(false);
            await page.waitForFunction(() => JSON.parse(localStorage.getItem("rlf.offline/1") || "null")?.complete,
              null, { timeout: 300_000, polling: 250 });
            proxy.setThrottle(true);
          }
        }
      } finally {
        await context.close();
      }
    }
  } finally {
    proxy.server.close();
  }
  return rows;
}

// `networks`: e.g. ["10mbit", "3g"]; "localhost" (no throttle) is always measured first.
export async function lessonStartNetwork({ browser, upstream, networks, lesson, repeats, throttledRepeats = 1,
  openLesson, watchExternal, load }) {
  const rows = [];
  for (const network of ["localhost", ...networks.filter((n) => n !== "localhost")]) {
    if (!NETWORKS[network]) throw new Error(`--network ${network}: one of ${Object.keys(NETWORKS).join(", ")}`);
    console.log(`[bench] lesson start-up, ${NETWORKS[network].what}`);
    rows.push(...(await profileRun({ browser, upstream, network, lesson, openLesson, watchExternal, load,
      repeats: network === "localhost" ? repeats : throttledRepeats })));
  }
  const keys = ["text_seconds", "notebook_seconds", "kernel_idle_seconds", "interactive_seconds", "mb_before_interactive"];
  for (const network of [...new Set(rows.map((r) => r.network))]) {
    for (const visit of ["cold", "warm"]) {
      const mine = rows.filter((r) => r.network === network && r.visit === visit);
      rows.push({ name: "lesson-start-network-median", network, lesson, visit, repeats: mine.length,
        ...Object.fromEntries(keys.map((k) => [k, median(mine.map((r) => r[k]).filter((v) => v != null))])) });
    }
  }
  return rows;
}
