// Where `npm test`'s time went, from its own run: each stage's wall time (measured by
// tools/cli.mjs) and, from Playwright's JSON report, the seconds of every spec file and the
// slowest tests. Written to reports/test-times.json and printed at the end of the run, so every
// CI log says which specs cost what on that day's machine.
import os from "node:os";

/**
 * Seconds per spec file (per project) and the slowest tests, from Playwright's JSON report.
 * `testSeconds` sums every test's own duration over both workers (retries included), so on a
 * saturated machine it is about cores x wall time.
 */
export function e2eTimes(report, { slowest = 10 } = {}) {
  const specs = new Map();
  const tests = [];
  const walk = (suite, file) => {
    const here = suite.file || file;
    for (const spec of suite.specs || []) {
      for (const t of spec.tests || []) {
        for (const r of t.results || []) {
          const seconds = (r.duration || 0) / 1000;
          const key = `${t.projectName || ""}\u0000${here}`;
          const s = specs.get(key) || { project: t.projectName || "", file: here, seconds: 0, tests: 0 };
          s.seconds += seconds;
          s.tests += 1;
          specs.set(key, s);
          tests.push({ file: here, title: spec.title, seconds, status: r.status });
        }
      }
    }
    for (const child of suite.suites || []) walk(child, here);
  };
  for (const suite of report.suites || []) walk(suite, suite.file);
  const round = (x) => Math.round(x * 10) / 10;
  const bySeconds = (a, b) => b.seconds - a.seconds;
  return {
    wallSeconds: report.stats && Number.isFinite(report.stats.duration) ? round(report.stats.duration / 1000) : null,
    testSeconds: round(tests.reduce((a, t) => a + t.seconds, 0)),
    specs: [...specs.values()].sort(bySeconds).map((s) => ({ ...s, seconds: round(s.seconds) })),
    slowest: tests.sort(bySeconds).slice(0, slowest).map((t) => ({ ...t, seconds: round(t.seconds) })),
  };
}

/** The machine (cores, CPU model, memory), as the bench report and npm test's time report record it. */
export function machine() {
  const cpus = os.cpus();
  return { cpus: cpus.length, cpu: cpus[0]?.model, memory_gb: +(os.totalmem() / 2 ** 30).toFixed(1) };
}

const minutes = (s) => `${(s / 60).toFixed(1)} min`;

/** The lines printed at the end of `npm test`. */
export function formatTimes({ stages, e2e }, { specs = 8 } = {}) {
  const lines = [`time: ${Object.entries(stages).map(([k, s]) => `${k} ${minutes(s)}`).join(", ")}`];
  if (e2e) {
    lines.push(`Playwright: ${e2e.testSeconds.toFixed(0)} test-seconds over both workers; by spec:`);
    for (const s of e2e.specs.slice(0, specs)) lines.push(`  ${s.seconds.toFixed(0).padStart(5)} s  ${s.file} [${s.project}] (${s.tests} tests)`);
  }
  return lines;
}
