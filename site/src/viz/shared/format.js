// Number formatting shared by every spec builder: deterministic, no "-0", fixed decimals.

export function round(x, digits = 6) {
  if (!Number.isFinite(x)) return x;
  const f = 10 ** digits;
  const r = Math.round(x * f) / f;
  return Object.is(r, -0) || r === 0 ? 0 : r;
}

export function roundAll(xs, digits = 6) {
  return xs.map((x) => (Array.isArray(x) ? roundAll(x, digits) : round(x, digits)));
}

// Fixed decimals with an ASCII "-" (copy/paste and tests stay simple); never "-0.00".
export function formatNumber(x, digits = 2) {
  if (x === null || x === undefined) return "n/a";
  if (!Number.isFinite(x)) return String(x);
  const s = round(x, digits).toFixed(digits);
  return /^-0(\.0+)?$/.test(s) ? s.slice(1) : s;
}

// Like Python's rlf.viz._common.fmt: up to `digits` decimals, trailing zeros dropped.
export function formatCompact(x, digits = 3) {
  if (x === null || x === undefined) return "n/a";
  const s = formatNumber(x, digits).replace(/\.?0+$/, "");
  return s === "" || s === "-" || s === "-0" ? "0" : s;
}

export function formatSigned(x, digits = 2) {
  const s = formatNumber(x, digits);
  return s.startsWith("-") || Number(s) === 0 ? s : `+${s}`;
}
