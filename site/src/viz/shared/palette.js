// Colour-blind-safe palettes for every visual.
// - Okabe & Ito (2008) for categories (arms, streams, highlights).
// - cividis (Nuñez, Anderton & Renslow 2018) for sequential heatmaps: perceptually uniform and
//   designed to look the same to viewers with deuteranopia/protanopia.
// - PuOr (ColorBrewer, marked colour-blind safe) for diverging maps such as Q - Q_ref.
// Meaning is never carried by colour alone: renderers also print the number, draw arrows or
// markers, and use dash patterns.

export const OKABE_ITO = Object.freeze([
  "#E69F00", // orange
  "#56B4E9", // sky blue
  "#009E73", // bluish green
  "#F0E442", // yellow
  "#0072B2", // blue
  "#D55E00", // vermillion
  "#CC79A7", // reddish purple
  "#000000", // black
]);

// Named roles used across visuals (all Okabe–Ito).
export const ROLE_COLORS = Object.freeze({
  primary: "#0072B2",
  accent: "#E69F00",
  highlight: "#D55E00",
  secondary: "#56B4E9",
  positive: "#009E73",
  muted: "#999999",
  ink: "#1A1A1A",
  terminal: "#DDDDDD",
  wall: "#4D4D4D",
});

// Dash patterns to pair with category colours (second channel for CVD and greyscale print).
export const DASHES = Object.freeze(["solid", "dash", "dot", "dashdot", "longdash", "longdashdot"]);

// cividis, 11 evenly spaced stops sampled from matplotlib's cividis (t = 0, 0.1, ..., 1).
export const CIVIDIS = Object.freeze([
  "#00224E", "#083370", "#35456C", "#4F576C", "#666970", "#7D7C78",
  "#948E77", "#AEA371", "#C8B866", "#E5CF52", "#FEE838",
]);

// ColorBrewer PuOr sampled like matplotlib's "PuOr": negative = orange, 0 = near white,
// positive = purple (the Python fallback uses the same map).
export const PUOR = Object.freeze([
  "#7F3B08", "#B25706", "#E08214", "#FCB761", "#FEE0B6", "#F6F6F7",
  "#D8DAEB", "#B1AAD1", "#8073AC", "#532687", "#2D004B",
]);

export function categoryColor(i) {
  return OKABE_ITO[((i % OKABE_ITO.length) + OKABE_ITO.length) % OKABE_ITO.length];
}

export function categoryDash(i) {
  return DASHES[((i % DASHES.length) + DASHES.length) % DASHES.length];
}

function hexToRgb(hex) {
  const m = /^#([0-9a-f]{6})$/i.exec(hex);
  if (!m) throw new Error(`not a #rrggbb colour: ${hex}`);
  const n = parseInt(m[1], 16);
  return [(n >> 16) & 255, (n >> 8) & 255, n & 255];
}

function rgbToHex([r, g, b]) {
  return `#${[r, g, b].map((c) => Math.round(c).toString(16).padStart(2, "0")).join("").toUpperCase()}`;
}

// Piecewise-linear interpolation through evenly spaced stops; t is clamped to [0, 1].
export function interpolateStops(stops, t) {
  const x = Number.isFinite(t) ? Math.min(1, Math.max(0, t)) : 0;
  const pos = x * (stops.length - 1);
  const i = Math.min(stops.length - 2, Math.floor(pos));
  const f = pos - i;
  const a = hexToRgb(stops[i]);
  const b = hexToRgb(stops[i + 1]);
  return rgbToHex(a.map((c, k) => c + (b[k] - c) * f));
}

export function cividis(t) {
  return interpolateStops(CIVIDIS, t);
}

export function diverging(t) {
  return interpolateStops(PUOR, t);
}

// Map a value to a colour: sequential over [lo, hi], or diverging symmetric around 0.
export function colorScale({ domain, scheme = "sequential" }) {
  const [lo, hi] = domain;
  if (scheme === "diverging") {
    const m = Math.max(Math.abs(lo), Math.abs(hi)) || 1;
    return (v) => diverging((v / m + 1) / 2);
  }
  const span = hi - lo || 1;
  return (v) => cividis((v - lo) / span);
}

// WCAG 2.x relative luminance and contrast ratio.
export function relativeLuminance(hex) {
  const lin = hexToRgb(hex).map((c) => {
    const s = c / 255;
    return s <= 0.03928 ? s / 12.92 : ((s + 0.055) / 1.055) ** 2.4;
  });
  return 0.2126 * lin[0] + 0.7152 * lin[1] + 0.0722 * lin[2];
}

export function contrastRatio(a, b) {
  const [l1, l2] = [relativeLuminance(a), relativeLuminance(b)].sort((x, y) => y - x);
  return (l1 + 0.05) / (l2 + 0.05);
}

// Black or white text, whichever contrasts more with the background.
export function textColorOn(bg) {
  return contrastRatio(bg, "#000000") >= contrastRatio(bg, "#FFFFFF") ? "#000000" : "#FFFFFF";
}
