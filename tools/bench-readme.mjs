// The README's performance figures, generated from a committed bench report so that no figure is
// typed by hand: `npm run bench -- --readme` (or `node tools/bench-readme.mjs`) rewrites the
// generated blocks of README.md from bench/reports/bench.json; `--from reports/bench.json` first
// copies a fresh report there; `--check` only says whether README.md is up to date (exit 1 if not).
// tests/js/bench-readme.test.js fails when README.md and this script's output disagree.
//
// A block is everything between `<!-- bench:NAME -->` and `<!-- /bench:NAME -->`; NAME is one of
// BLOCKS. The deep-RL block states the machine, date and load of the one run it comes from, and
// every ratio in it is made inside that run (tools/bench-summary.mjs). Each block has its report:
// bench/reports/deep.json (a run of `--only deep`), widgets.json (`--only widget`), grade.json
// (`--only grade`), bench.json (the rest: the lesson start-up).
import { copyFileSync, existsSync, mkdirSync, readFileSync, writeFileSync } from "node:fs";
import { dirname, join, resolve } from "node:path";
import { fileURLToPath } from "node:url";
import { isMain, parseCommandLine, parseOrUsage } from "./args.mjs";
import { countedSeconds, countedSteps, deepSummary, median as med } from "./bench-summary.mjs";

const ROOT = dirname(dirname(fileURLToPath(import.meta.url)));
export const REPORT = join(ROOT, "bench", "reports", "bench.json");
export const README = join(ROOT, "README.md");

const int = (n) => (n == null ? "–" : Math.round(n).toLocaleString("en-US"));
const sec = (s) => (s == null ? "–" : Number(s).toFixed(1));
const RUNTIME = { pyodide: "Pyodide (Chromium)", cpython: "CPython", "cpython-torch": "native" };
const PEER_NAME = { "cleanrl-dqn": "CleanRL's", "sb3-ppo": "SB3's", "sb3-dqn": "SB3's" };

function seedRange(seeds) {
  const s = [...seeds].sort((a, b) => a - b);
  const contiguous = s.every((x, i) => i === 0 || x === s[i - 1] + 1);
  return s.length > 2 && contiguous ? `${s[0]}–${s[s.length - 1]}` : s.join(", ");
}

function machineLine(report) {
  const m = report.machine || {};
  const l0 = (m.load_start || [])[0];
  const l1 = (m.load_end || [])[0];
  return `${m.cpu ?? "unknown CPU"}, ${m.cpus ?? "?"} cores, ${String(report.date || "").slice(0, 10) || "undated"},`
    + ` load average ${l0 ?? "?"} at the start and ${l1 ?? "?"} at the end (1 min)`;
}

/** The deep-RL block: one row per (agent, runtime, torch threads), each seed's steps and seconds. */
export function deepBlock(report) {
  const results = (report.results || []).filter((r) => r && "steps_to_475" in r && !r.tuning_seed);
  const s = deepSummary(results, report.machine);
  if (!s.groups.length) return "No deep-RL rows in the committed report.";
  const ours = [...new Set(results.filter((r) => !r.peer).map((r) => r.seed))];
  const peers = [...new Set(results.filter((r) => r.peer).map((r) => r.seed))];
  const lines = [
    `Measured on ${machineLine(report)}. Held-out seeds ${seedRange(ours)}`
      + (peers.length ? ` (peers: ${seedRange(peers)})` : "")
      + (results.some((r) => r.parallel) ? ", every run started at once (one Pyodide page per seed for ours, one process per seed for each peer), so all shared the same load, in one run"
        + (report.argv ? ` (\`npm run bench -- ${report.argv.join(" ")}\`)` : "") + "." : "")
      + (results.some((r) => r.parallel) ? "" : `, run seed by seed in turn (${[...new Set(results.filter((r) => !r.peer).map((r) => `ours in ${RUNTIME[r.runtime] ?? r.runtime}`))]
        .concat(peers.length ? ["then the peers"] : []).join(", ")}), in one run`
      + (report.argv ? ` (\`npm run bench -- ${report.argv.join(" ")}\`)` : "") + ".")
      + " Steps and seconds until the mean of the last 100 training returns first reaches 475;"
      + " a seed that never does counts as its whole budget and is named under *failed*.",
    "",
    "| agent | runtime | steps to 475, per seed | seconds, per seed | failed | median steps | median seconds |",
    "|---|---|---|---|---|---|---|",
  ];
  for (const g of s.groups) {
    const rows = results.filter((r) => r.agent === g.agent && r.runtime === g.runtime
      && (!r.peer || (r.torch_threads_default ? `${r.torch_threads} (default)` : String(r.torch_threads)) === g.threads))
      .sort((a, b) => a.seed - b.seed);
    const steps = rows.map((r) => (r.steps_to_475 == null ? `✗ ${int(countedSteps(r))}` : int(r.steps_to_475))).join(" / ");
    const secs = rows.map((r) => (r.steps_to_475 == null ? `✗ ${sec(countedSeconds(r))}` : sec(r.seconds_to_475))).join(" / ");
    const who = g.threads ? `\`${g.agent}\` (${g.threads} torch thread${g.threads === "1" ? "" : "s"})` : `\`${g.agent}\``;
    lines.push(`| ${who} | ${RUNTIME[g.runtime] ?? g.runtime} | ${steps} | ${secs} | ${g.failures.length ? g.failures.join(", ") : "none"}`
      + ` | ${int(g.median_steps_to_475)} | ${sec(g.median_seconds_to_475)} s |`);
  }
  const held = s.groups.filter((g) => !g.threads && g.held_of);
  if (held.length) {
    lines.push("", "Still at mean100 ≥ 475 twenty episodes after the crossing: "
      + held.map((g) => `\`${g.agent}\` ${RUNTIME[g.runtime] ?? g.runtime} ${g.held} of ${g.held_of}`).join(", ") + ".");
  }
  const ratios = s.ratios.filter((r) => r.pyodide_over_peer != null || r.cpython_over_peer != null);
  if (ratios.length) {
    lines.push("", "In this run, median seconds to 475, ours over the peer's native: "
      + ratios.map((r) => `\`${r.ours}\` over ${PEER_NAME[r.peer] ?? ""} \`${r.peer}\` (${r.threads} torch thread${r.threads === "1" ? "" : "s"})`
        + " " + [["pyodide", "Pyodide"], ["cpython", "CPython"]].filter(([k]) => r[`${k}_over_peer`] != null)
          .map(([k, label]) => `${r[`${k}_over_peer`]}× in ${label}`).join(", ")).join("; ") + ".");
  }
  for (const r of s.ratios.filter((x) => x.note)) lines.push("", `Note: ${r.note}.`);
  return lines.join("\n");
}

/** The start-up block: medians of the cold and warm visits of the report's lesson start-up. */
export function startupBlock(report) {
  const med = (visit) => (report.results || []).find((r) => r.name === "lesson-start-median" && r.visit === visit);
  const cold = med("cold");
  const warm = med("warm");
  if (!cold || !warm) return "No lesson start-up rows in the committed report.";
  return `In the committed report (${machineLine(report)}; medians of ${cold.repeats}):`
    + ` cold **${sec(cold.interactive_seconds)} s**, warm **${sec(warm.interactive_seconds)} s**,`
    + ` **${cold.mb_transferred} MB** before \`${cold.lesson}\` is interactive.`;
}

/** The grading block: submissions per minute for each (jobs, contexts opened ahead), run by run. */
export function gradeBlock(report) {
  const rows = (report.results || []).filter((r) => r.bench === "grade-throughput");
  if (!rows.length) return "No grading rows in the committed report.";
  const groups = new Map();
  for (const r of rows) {
    const k = `${r.jobs}|${r.ahead ?? r.jobs}`;
    if (!groups.has(k)) groups.set(k, []);
    groups.get(k).push(r);
  }
  const lines = [
    `Measured on ${machineLine(report)}`
      + (report.argv ? ` (\`npm run bench -- ${report.argv.join(" ")}\`)` : "")
      + `, the settings interleaved run by run. Each run grades ${rows[0].submissions} submissions (honest, blank and`
      + " partial copies of the example lesson, references and untouched copies of 09-gate-corner), each in a fresh"
      + " browser context with a fresh kernel, judged outside it; a submission that is not graded counts as a failure.",
    "",
    "| jobs | contexts opened ahead | submissions a minute, per run | median a minute | median seconds per submission | not graded | load at the start of each run |",
    "|---|---|---|---|---|---|---|",
  ];
  for (const [k, rs] of [...groups].sort()) {
    const [jobs, ahead] = k.split("|");
    lines.push(`| ${jobs} | ${ahead} | ${rs.map((r) => r.per_minute.toFixed(2)).join(" / ")} | ${med(rs.map((r) => r.per_minute)).toFixed(2)}`
      + ` | ${med(rs.map((r) => r.median_seconds)).toFixed(1)} | ${rs.reduce((a, r) => a + r.not_graded + (r.exit_status ? 1 : 0), 0)}`
      + ` | ${rs.map((r) => (r.load_start || [])[0] ?? "?").join(" / ")} |`);
  }
  return lines.join("\n");
}

/** The widgets block: each widget's interaction-to-redraw latency and its redraw rate while playing. */
export function widgetsBlock(report) {
  const rows = (report.results || []).filter((r) => String(r.name || "").startsWith("widget-"));
  if (!rows.length) return "No widget rows in the committed report.";
  const lines = [
    `Measured on ${machineLine(report)}`
      + (report.argv ? ` (\`npm run bench -- ${report.argv.join(" ")}\`)` : "")
      + ", in one lesson notebook in headless Chromium: the time from the event to the frame that drew the kernel's answer,"
      + " and the redraws a second that showed new data while *Play* ran.",
    "",
    "| widget row | what is timed | n | median | p95 | goal | met |",
    "|---|---|---|---|---|---|---|",
  ];
  for (const r of rows) {
    const latency = r.median_ms != null;
    const median = latency ? `${r.median_ms.toFixed(1)} ms` : `${r.updates_per_s.toFixed(1)} redraws/s (${int(r.episodes_per_s)} episodes/s)`;
    const goal = latency ? (r.goal_median_ms != null ? `median ≤ ${r.goal_median_ms} ms` : "–") : (r.goal_updates_per_s != null ? `≥ ${r.goal_updates_per_s} redraws/s` : "–");
    const met = latency ? (r.goal_median_ms == null ? "–" : r.median_ms <= r.goal_median_ms ? "yes" : "**no**")
      : (r.goal_updates_per_s == null ? "–" : r.updates_per_s >= r.goal_updates_per_s ? "yes" : "**no**");
    lines.push(`| \`${r.name}\` | ${r.what} | ${r.n ?? "5 s"} | ${median} | ${latency ? `${r.p95_ms.toFixed(1)} ms` : "–"} | ${goal} | ${met} |`);
  }
  return lines.join("\n");
}

/**
 * The test-suite block: where one `npm test` run's time went, from its reports/test-times.json
 * (tools/test-times.mjs), copied to bench/reports/test-times.json: stage minutes and the specs that
 * cost the most test-seconds.
 */
export function testTimesBlock(report, { specs = 6 } = {}) {
  const st = report.stages;
  if (!st || st.total == null) return "No test-suite times in the committed report.";
  const m = report.machine || {};
  const min = (s) => (s == null ? "–" : (s / 60).toFixed(1));
  const stages = Object.entries(st).filter(([k]) => k !== "total").map(([k, s]) => `${k} ${min(s)}`).join(", ");
  const lines = [
    `One run of \`npm test\` on ${m.cpu ?? "unknown CPU"}, ${m.cpus ?? "?"} cores, ${String(report.when || "").slice(0, 10) || "undated"}`
      + ` (load average ${m.load1 ?? "?"} at its end): **${min(st.total)} min** in all (${stages}; minutes).`,
  ];
  const e = report.e2e;
  if (e && e.specs && e.specs.length) {
    lines.push("", `Playwright's ${Math.round(e.testSeconds).toLocaleString("en-US")} test-seconds over both workers, the largest specs: `
      + e.specs.slice(0, specs).map((s) => `${s.file.replace(/\.spec\.mjs$/, "")} ${Math.round(s.seconds)} s`).join(", ") + ".");
  }
  return lines.join("\n");
}

/**
 * The first-visit block: lesson start through a throttled link, the build before issue 31 and
 * after, benched back to back (bench/reports/lesson-start-network.json: pairs of runs
 * {before, after}, each a `--only lesson-start --network ...` report). One row per link and visit:
 * seconds to the lesson's text, the notebook drawn, kernel idle and `import numpy` done, and MB.
 */
export function networkBlock(report) {
  const pairs = Object.entries(report || {}).filter(([k, v]) => k.startsWith("runs") && v && v.before && v.after);
  if (!pairs.length) return "No throttled lesson-start runs in the committed report.";
  const rows = new Map(); // network|visit -> {before, after, loads}
  const loadOf = (r) => (r.machine?.load_start || [])[0];
  let machine = null;
  for (const [, pair] of pairs) {
    for (const side of ["before", "after"]) {
      machine ??= pair[side].machine;
      for (const r of pair[side].results || []) {
        if (r.name !== "lesson-start-network") continue;
        const key = `${r.network}|${r.visit}`;
        // a link measured in several pairs: keep the pair where it was the point of the run
        const own = (pair[side].argv || []).join(" ").includes(r.network);
        const cur = rows.get(key) || {};
        if (!cur[side] || own) cur[side] = { ...r, load: loadOf(pair[side]) };
        rows.set(key, cur);
      }
    }
  }
  const LINK = { localhost: "localhost", "10mbit": "10 Mbit/s, 40 ms", "3g": "1.6 Mbit/s, 150 ms (3g)" };
  const f = (x) => (x == null ? "–" : Number(x).toFixed(1));
  const lines = [
    `Measured on ${machine?.cpu ?? "unknown CPU"}, ${machine?.cpus ?? "?"} cores, ${machine?.browser ?? "unknown browser"},`
      + ` 2026-12-25, lesson \`04c-q-learning\`, the build before the first-visit work and after, benched back to back`
      + " (one visit each: a rough figure where the machine was loaded; the load at the start of each run is given).",
    "",
    "| link | visit | lesson text, s | notebook drawn, s | kernel idle, s | `import numpy` done, s | MB before interactive | load at the start (old build / new) |",
    "|---|---|---|---|---|---|---|---|",
  ];
  const order = ["localhost", "10mbit", "3g"];
  for (const key of [...rows.keys()].sort((a, b) => order.indexOf(a.split("|")[0]) - order.indexOf(b.split("|")[0]) || a.localeCompare(b))) {
    const { before: b, after: a } = rows.get(key);
    if (!b || !a) continue;
    const [net, visit] = key.split("|");
    const pair = (k) => `${f(b[k])} → **${f(a[k])}**`;
    lines.push(`| ${LINK[net] ?? net} | ${visit} | ${pair("text_seconds")} | ${pair("notebook_seconds")} | ${pair("kernel_idle_seconds")}`
      + ` | ${pair("interactive_seconds")} | ${b.mb_before_interactive} → ${a.mb_before_interactive} | ${b.load ?? "?"} / ${a.load ?? "?"} |`);
  }
  return lines.join("\n");
}

// Which committed report each block is generated from (bench/reports/NAME.json).
export const BLOCKS = { "deep-rl": deepBlock, startup: startupBlock, grade: gradeBlock, widgets: widgetsBlock, "test-times": testTimesBlock,
  network: networkBlock };
const SOURCE = { "deep-rl": "deep", startup: "bench", grade: "grade", widgets: "widgets", "test-times": "testTimes",
  network: "network" };
export const REPORTS = {
  bench: REPORT,
  deep: join(ROOT, "bench", "reports", "deep.json"),
  grade: join(ROOT, "bench", "reports", "grade.json"),
  widgets: join(ROOT, "bench", "reports", "widgets.json"),
  testTimes: join(ROOT, "bench", "reports", "test-times.json"),
  network: join(ROOT, "bench", "reports", "lesson-start-network.json"),
};
// A block's report, from {bench, grade} (the committed reports by name).
const reportFor = (reports, name) => reports[SOURCE[name]] || {};

const blockRe = (name) => new RegExp(`(<!-- bench:${name} -->\\n)([\\s\\S]*?)\\n?(<!-- /bench:${name} -->)`);

/** README text with every generated block present in it rewritten from `reports` ({bench, grade}). */
export function renderReadme(readme, reports) {
  let out = readme;
  for (const [name, fn] of Object.entries(BLOCKS)) out = out.replace(blockRe(name), (_, a, _b, c) => `${a}${fn(reportFor(reports, name))}\n${c}`);
  return out;
}

/** Names of the blocks whose text in `readme` is not what `reports` generate (and of missing ones). */
export function staleBlocks(readme, reports, required = ["deep-rl", "widgets"]) {
  const bad = [];
  for (const [name, fn] of Object.entries(BLOCKS)) {
    const m = readme.match(blockRe(name));
    if (!m) {
      if (required.includes(name)) bad.push(`${name} (missing)`);
    } else if (m[2] !== fn(reportFor(reports, name))) bad.push(name);
  }
  return bad;
}

export const README_USAGE = `usage: npm run bench -- --readme [--from REPORT] [--check]   (or node tools/bench-readme.mjs …)
  (README.md's generated blocks rewritten from bench/reports/)
  --from REPORT          first copy a fresh report (e.g. reports/bench.json) into bench/reports/
  --check                only say whether README.md is up to date (exit 1 if not)
  --help                 this text
Exit status: 0, 1 when README.md is stale (--check) or there is no report, 2 on bad arguments.`;

// --readme is how `npm run bench` comes here (tools/cli.mjs); it means nothing more.
export function parseReadmeArgs(argv) {
  const { values: v } = parseCommandLine(argv, { options: { readme: { type: "boolean" }, from: { type: "string" }, check: { type: "boolean" } } });
  return { help: v.help, from: v.from ? resolve(v.from) : null, check: Boolean(v.check) };
}

export function runReadmeCli(argv) {
  const { opts, exit } = parseOrUsage(() => parseReadmeArgs(argv), README_USAGE);
  if (exit !== undefined) return exit;
  const { from } = opts;
  if (from) {
    const fresh = JSON.parse(readFileSync(from, "utf8")); // a broken report is refused before it replaces a committed one
    // a run of one bench alone becomes its block's report (grading, widgets, deep RL); any
    // other, the rest's
    const results = fresh.results || [];
    const kind = fresh.stages ? "testTimes" : !results.length ? "bench" : results.every((r) => r.bench === "grade-throughput") ? "grade"
      : results.every((r) => String(r.name || "").startsWith("widget-")) ? "widgets"
        : results.every((r) => "steps_to_475" in r) ? "deep" : "bench";
    mkdirSync(dirname(REPORTS[kind]), { recursive: true });
    copyFileSync(from, REPORTS[kind]);
    console.log(`[bench] ${from} -> ${REPORTS[kind]}`);
  }
  if (!existsSync(REPORT)) {
    console.error(`[bench] no ${REPORT}: run the bench, then \`npm run bench -- --readme --from reports/bench.json\``);
    return 1;
  }
  const reports = Object.fromEntries(Object.entries(REPORTS).filter(([, f]) => existsSync(f))
    .map(([k, f]) => [k, JSON.parse(readFileSync(f, "utf8"))]));
  const readme = readFileSync(README, "utf8");
  if (opts.check) {
    const bad = staleBlocks(readme, reports);
    console.log(bad.length ? `[bench] README.md is not what bench/reports/ generates: ${bad.join(", ")}` : "[bench] README.md is up to date");
    return bad.length ? 1 : 0;
  }
  const next = renderReadme(readme, reports);
  if (next !== readme) writeFileSync(README, next);
  console.log(`[bench] README.md ${next === readme ? "already up to date" : "rewritten"} from bench/reports/`);
  return 0;
}

if (isMain(import.meta.url)) process.exit(runReadmeCli(process.argv.slice(2)));
