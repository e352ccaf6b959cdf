// The deep-RL summary of a bench report: one line per run (agent, runtime, torch threads, seed,
// steps and seconds to mean100 >= 475, load) and, for each PyTorch peer, the ratio of our agent's
// seconds to the peer's native seconds (medians over the seeds that reached 475). Pure functions
// over the report's `results`, so they are unit-tested without torch or a browser.

const isDeepRow = (r) => r && typeof r === "object" && "steps_to_475" in r && "agent" in r;

export function median(xs) {
  const v = xs.filter((x) => typeof x === "number" && Number.isFinite(x)).sort((a, b) => a - b);
  if (!v.length) return null;
  const m = v.length >> 1;
  return v.length % 2 ? v[m] : (v[m - 1] + v[m]) / 2;
}

// Peers run once with one torch thread and once with torch's default; keep them apart.
const threadsLabel = (r) => (r.peer ? (r.torch_threads_default ? `${r.torch_threads} (default)` : String(r.torch_threads)) : "");

function group(rows) {
  const out = new Map();
  for (const r of rows) {
    const key = `${r.agent}\u0000${r.runtime}\u0000${threadsLabel(r)}`;
    if (!out.has(key)) out.set(key, { agent: r.agent, runtime: r.runtime, threads: threadsLabel(r), ours: r.ours ?? null, rows: [] });
    out.get(key).rows.push(r);
  }
  return [...out.values()];
}

function stats(g) {
  const solved = g.rows.filter((r) => r.seconds_to_475 != null);
  return {
    agent: g.agent, runtime: g.runtime, threads: g.threads, ours: g.ours,
    seeds: g.rows.length, solved: solved.length,
    median_steps_to_475: median(solved.map((r) => r.steps_to_475)),
    median_seconds_to_475: median(solved.map((r) => r.seconds_to_475)),
  };
}

const round = (x, d = 2) => (x == null ? null : Math.round(x * 10 ** d) / 10 ** d);

/** The summary stored in reports/bench.json under `deep_summary`. */
export function deepSummary(results) {
  const rows = (results || []).filter(isDeepRow);
  const groups = group(rows).map(stats);
  const ratios = [];
  for (const peer of groups.filter((g) => g.ours)) {
    const ratio = { peer: peer.agent, threads: peer.threads, ours: peer.ours, peer_median_seconds: peer.median_seconds_to_475 };
    for (const runtime of ["pyodide", "cpython"]) {
      const mine = groups.find((g) => g.agent === peer.ours && g.runtime === runtime);
      ratio[`${runtime}_median_seconds`] = mine ? mine.median_seconds_to_475 : null;
      ratio[`${runtime}_over_peer`] = mine && mine.median_seconds_to_475 != null && peer.median_seconds_to_475
        ? round(mine.median_seconds_to_475 / peer.median_seconds_to_475) : null;
    }
    ratio.note = peer.solved === 0 ? `${peer.agent} reached 475 on none of its ${peer.seeds} seeds: no ratio` : null;
    ratios.push(ratio);
  }
  return {
    runs: rows.map((r) => ({
      agent: r.agent, runtime: r.runtime, threads: threadsLabel(r), seed: r.seed,
      steps_to_475: r.steps_to_475, seconds_to_475: r.seconds_to_475, best_mean100: r.best_mean100 ?? null,
      load1: Array.isArray(r.load_start) ? r.load_start[0] : null,
    })),
    groups,
    ratios,
  };
}

function table(header, lines) {
  const cells = [header, ...lines].map((l) => l.map((c) => (c == null ? "–" : String(c))));
  const widths = header.map((_, i) => Math.max(...cells.map((l) => l[i].length)));
  return cells.map((l) => l.map((c, i) => c.padEnd(widths[i])).join("  ").trimEnd()).join("\n");
}

/** The summary as text for the terminal. */
export function formatSummary(summary) {
  if (!summary.runs.length) return "";
  const runs = table(["agent", "runtime", "torch threads", "seed", "steps_to_475", "seconds_to_475", "best_mean100", "load1"],
    summary.runs.map((r) => [r.agent, r.runtime, r.threads || null, r.seed, r.steps_to_475, r.seconds_to_475, r.best_mean100, r.load1]));
  let out = `deep RL on CartPole-v1 (mean of the last 100 training returns >= 475):\n${runs}`;
  if (summary.ratios.length) {
    const ratios = table(["peer", "torch threads", "ours", "peer median s", "pyodide median s", "pyodide/peer", "cpython median s", "cpython/peer"],
      summary.ratios.map((r) => [r.peer, r.threads, r.ours, r.peer_median_seconds, r.pyodide_median_seconds, r.pyodide_over_peer,
        r.cpython_median_seconds, r.cpython_over_peer]));
    const notes = summary.ratios.filter((r) => r.note).map((r) => `  note: ${r.note}`);
    out += `\n\nours / PyTorch peer (median seconds to 475 over the seeds that reached it):\n${ratios}${notes.length ? "\n" + notes.join("\n") : ""}`;
  }
  return out;
}
