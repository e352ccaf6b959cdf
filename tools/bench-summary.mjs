// The deep-RL summary of a bench report: one line per run (agent, runtime, torch threads, seed,
// steps and seconds to mean100 >= 475, load) and, for each PyTorch peer, the ratio of our agent's
// median seconds to the peer's native median in the same run. Pure functions over the report's
// `results`, so they are unit-tested without torch or a browser.
//
// Rules that keep the figures honest (issue #14):
// - a seed that never reached 475 counts as its whole budget (the steps and seconds it ran) in
//   the medians, and is listed under `failures`: a failure cannot vanish from a median;
// - rows on a seed the preset was tuned on (`tuning_seed: true`) are shown but kept out of the
//   medians and ratios;
// - ratios are made only between rows of one report (one run, interleaved, same load).

const isDeepRow = (r) => r && typeof r === "object" && "steps_to_475" in r && "agent" in r;
const solved = (r) => r.seconds_to_475 != null && r.steps_to_475 != null;

export function median(xs) {
  const v = xs.filter((x) => typeof x === "number" && Number.isFinite(x)).sort((a, b) => a - b);
  if (!v.length) return null;
  const m = v.length >> 1;
  return v.length % 2 ? v[m] : (v[m - 1] + v[m]) / 2;
}

/** Steps a run counts for: to the crossing, or the whole budget (the steps it ran) if it never got there. */
export const countedSteps = (r) => (solved(r) ? r.steps_to_475 : Math.max(r.total_steps ?? 0, r.budget ?? 0) || null);
/** Seconds a run counts for: to the crossing, or all the seconds it ran if it never got there. */
export const countedSeconds = (r) => (solved(r) ? r.seconds_to_475 : r.seconds ?? null);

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

const round = (x, d = 2) => (x == null ? null : Math.round(x * 10 ** d) / 10 ** d);

function stats(g) {
  const rows = g.rows.filter((r) => !r.tuning_seed);
  const ok = rows.filter(solved);
  const kept = rows.filter((r) => r.final_mean100 != null);
  return {
    agent: g.agent, runtime: g.runtime, threads: g.threads, ours: g.ours,
    seeds: rows.length, solved: ok.length,
    failures: rows.filter((r) => !solved(r)).map((r) => r.seed),
    tuning_seeds_left_out: g.rows.filter((r) => r.tuning_seed).map((r) => r.seed),
    median_steps_to_475: median(rows.map(countedSteps)),
    median_seconds_to_475: round(median(rows.map(countedSeconds))),
    // of the solved runs that trained on after the crossing: how many still had mean100 >= 475 at the end
    held: kept.length ? kept.filter((r) => r.final_mean100 >= 475).length : null,
    held_of: kept.length || null,
  };
}

/** The summary stored in reports/bench.json under `deep_summary`. */
export function deepSummary(results, machine = null) {
  const rows = (results || []).filter(isDeepRow);
  const groups = group(rows).map(stats);
  const ratios = [];
  for (const peer of groups.filter((g) => g.ours)) {
    const ratio = { peer: peer.agent, threads: peer.threads, ours: peer.ours, peer_median_seconds: peer.median_seconds_to_475 };
    for (const runtime of ["pyodide", "cpython"]) {
      const mine = groups.find((g) => g.agent === peer.ours && g.runtime === runtime);
      ratio[`${runtime}_median_seconds`] = mine ? mine.median_seconds_to_475 : null;
      ratio[`${runtime}_over_peer`] = mine && mine.median_seconds_to_475 != null && peer.solved > 0 && peer.median_seconds_to_475
        ? round(mine.median_seconds_to_475 / peer.median_seconds_to_475) : null;
    }
    ratio.note = peer.solved === 0 ? `${peer.agent} reached 475 on none of its ${peer.seeds} seeds: no ratio`
      : peer.failures.length ? `${peer.agent} failed on seed(s) ${peer.failures.join(", ")} (counted at its budget)` : null;
    ratios.push(ratio);
  }
  return {
    ...(machine ? { machine: { cpu: machine.cpu ?? null, cpus: machine.cpus ?? null, load_start: machine.load_start ?? null,
      load_end: machine.load_end ?? null } } : {}),
    runs: rows.map((r) => ({
      agent: r.agent, runtime: r.runtime, threads: threadsLabel(r), seed: r.seed,
      steps_to_475: r.steps_to_475, seconds_to_475: r.seconds_to_475, best_mean100: r.best_mean100 ?? null,
      final_mean100: r.final_mean100 ?? null, budget: r.budget ?? null, tuning_seed: Boolean(r.tuning_seed),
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
  const m = summary.machine;
  const head = m ? `machine: ${m.cpu ?? "?"}, ${m.cpus ?? "?"} cpus, load average ${(m.load_start || []).join(" ")} at start,`
    + ` ${(m.load_end || []).join(" ")} at end\n` : "";
  const runs = table(["agent", "runtime", "torch threads", "seed", "steps_to_475", "seconds_to_475", "best_mean100", "final_mean100", "load1"],
    summary.runs.map((r) => [r.agent, r.runtime, r.threads || null, r.tuning_seed ? `${r.seed} (tuning)` : r.seed,
      r.steps_to_475 ?? "FAILED", r.seconds_to_475, r.best_mean100, r.final_mean100, r.load1]));
  let out = `${head}deep RL on CartPole-v1 (mean of the last 100 training returns >= 475):\n${runs}`;
  const groups = table(["agent", "runtime", "torch threads", "seeds", "solved", "failed seeds", "median steps", "median s", "held 475"],
    summary.groups.map((g) => [g.agent, g.runtime, g.threads || null, g.seeds, g.solved, g.failures.join(",") || "none",
      g.median_steps_to_475, g.median_seconds_to_475, g.held_of ? `${g.held}/${g.held_of}` : null]));
  out += `\n\nper agent (held-out seeds; a failed seed counts as its whole budget):\n${groups}`;
  if (summary.ratios.length) {
    const ratios = table(["peer", "torch threads", "ours", "peer median s", "pyodide median s", "pyodide/peer", "cpython median s", "cpython/peer"],
      summary.ratios.map((r) => [r.peer, r.threads, r.ours, r.peer_median_seconds, r.pyodide_median_seconds, r.pyodide_over_peer,
        r.cpython_median_seconds, r.cpython_over_peer]));
    const notes = summary.ratios.filter((r) => r.note).map((r) => `  note: ${r.note}`);
    out += `\n\nours / PyTorch peer, this run (median seconds to 475, failures at their budget):\n${ratios}${notes.length ? "\n" + notes.join("\n") : ""}`;
  }
  return out;
}
