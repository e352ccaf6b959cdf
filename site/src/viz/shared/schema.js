// Payload-schema validators: the JS half of the versioned Python <-> JS contract.
// Every payload carries `schema: "rlf.viz.<kind>/<version>"`; Python's rlf.viz builds it
// (py/rlf/viz), these validators check it before any renderer touches it and throw a
// SchemaError whose message names the field, what was expected and what arrived.

export const SCHEMAS = Object.freeze({
  "q-table": "rlf.viz.q-table/1",
  backup: "rlf.viz.backup/1",
  "value-iteration-sweep": "rlf.viz.value-iteration-sweep/1",
  bandit: "rlf.viz.bandit/1",
  "learning-curve": "rlf.viz.learning-curve/1",
  "learning-curve-delta": "rlf.viz.learning-curve-delta/1",
});

export const MIME_TYPE = "application/vnd.rlf.viz+json";

export class SchemaError extends Error {
  constructor(message, { schema = null, path = null } = {}) {
    super(message);
    this.name = "SchemaError";
    this.schema = schema;
    this.path = path;
  }
}

const describe = (v) =>
  v === null ? "null" : Array.isArray(v) ? `an array of length ${v.length}` : typeof v === "string" ? `"${v}"` : typeof v;

const isNum = (v) => typeof v === "number" && Number.isFinite(v);
const isInt = (v) => Number.isInteger(v);

// A small checker bound to one schema id, so every message starts with it.
function checker(schema) {
  const fail = (path, msg) => {
    throw new SchemaError(`${schema}: ${path} ${msg}`, { schema, path });
  };
  const c = {
    fail,
    field(obj, path, key) {
      if (obj === null || typeof obj !== "object" || !(key in obj)) fail(`${path}.${key}`, "is missing");
      return obj[key];
    },
    num(v, path) {
      if (!isNum(v)) fail(path, `must be a finite number, got ${describe(v)}`);
      return v;
    },
    int(v, path, lo = -Infinity, hi = Infinity) {
      if (!isInt(v) || v < lo || v > hi) fail(path, `must be an integer in ${lo}..${hi}, got ${describe(v)}`);
      return v;
    },
    str(v, path) {
      if (typeof v !== "string") fail(path, `must be a string, got ${describe(v)}`);
      return v;
    },
    bool(v, path) {
      if (typeof v !== "boolean") fail(path, `must be true or false, got ${describe(v)}`);
      return v;
    },
    oneOf(v, path, options) {
      if (!options.includes(v)) fail(path, `must be one of ${options.map((o) => `"${o}"`).join(", ")}, got ${describe(v)}`);
      return v;
    },
    arr(v, path, len = null) {
      if (!Array.isArray(v)) fail(path, `must be an array, got ${describe(v)}`);
      if (len !== null && v.length !== len) fail(path, `must have length ${len}, got ${v.length}`);
      return v;
    },
    nums(v, path, len = null) {
      c.arr(v, path, len).forEach((x, i) => c.num(x, `${path}[${i}]`));
      return v;
    },
    obj(v, path) {
      if (v === null || typeof v !== "object" || Array.isArray(v)) fail(path, `must be an object, got ${describe(v)}`);
      return v;
    },
  };
  return c;
}

function validateQTable(p, c) {
  c.str(c.field(p, "payload", "title"), "payload.title");
  const shape = c.arr(c.field(p, "payload", "shape"), "payload.shape", 2);
  const [rows, cols] = [c.int(shape[0], "payload.shape[0]", 1), c.int(shape[1], "payload.shape[1]", 1)];
  const n = rows * cols;
  const actions = c.arr(c.field(p, "payload", "actions"), "payload.actions");
  if (!actions.length) c.fail("payload.actions", "must list at least one action");
  actions.forEach((a, i) => {
    c.str(c.field(a, `payload.actions[${i}]`, "name"), `payload.actions[${i}].name`);
    const arrow = c.field(a, `payload.actions[${i}]`, "arrow");
    if (arrow !== null) c.str(arrow, `payload.actions[${i}].arrow`);
  });
  const nA = actions.length;
  const q = c.arr(c.field(p, "payload", "q"), "payload.q", n);
  q.forEach((row, s) => c.nums(row, `payload.q[${s}]`, nA));
  c.nums(c.field(p, "payload", "value"), "payload.value", n);
  const greedy = c.arr(c.field(p, "payload", "greedy"), "payload.greedy", n);
  greedy.forEach((g, s) => c.arr(g, `payload.greedy[${s}]`).forEach((a, k) => c.int(a, `payload.greedy[${s}][${k}]`, 0, nA - 1)));
  c.arr(c.field(p, "payload", "terminal"), "payload.terminal", n).forEach((t, s) => c.bool(t, `payload.terminal[${s}]`));
  const labels = c.field(p, "payload", "cell_labels");
  if (labels !== null) c.arr(labels, "payload.cell_labels", n).forEach((l, s) => c.str(l, `payload.cell_labels[${s}]`));
  c.int(c.field(p, "payload", "digits"), "payload.digits", 0, 12);
  c.nums(c.field(p, "payload", "domain"), "payload.domain", 2);
  const ref = c.field(p, "payload", "reference");
  if (ref !== null) {
    c.obj(ref, "payload.reference");
    c.arr(c.field(ref, "payload.reference", "q"), "payload.reference.q", n).forEach((row, s) => c.nums(row, `payload.reference.q[${s}]`, nA));
    c.arr(c.field(ref, "payload.reference", "diff"), "payload.reference.diff", n).forEach((row, s) => c.nums(row, `payload.reference.diff[${s}]`, nA));
    c.nums(c.field(ref, "payload.reference", "value"), "payload.reference.value", n);
    c.nums(c.field(ref, "payload.reference", "value_diff"), "payload.reference.value_diff", n);
    c.arr(c.field(ref, "payload.reference", "greedy"), "payload.reference.greedy", n);
    c.arr(c.field(ref, "payload.reference", "policy_agrees"), "payload.reference.policy_agrees", n);
    c.num(c.field(ref, "payload.reference", "max_abs_diff"), "payload.reference.max_abs_diff");
    c.int(c.field(ref, "payload.reference", "n_policy_disagreements"), "payload.reference.n_policy_disagreements", 0);
  }
}

function validateLine(line, path, c) {
  c.str(c.field(line, path, "lhs"), `${path}.lhs`);
  c.oneOf(c.field(line, path, "op"), `${path}.op`, ["sum", "max"]);
  c.num(c.field(line, path, "value"), `${path}.value`);
  c.str(c.field(line, path, "text"), `${path}.text`);
  c.arr(c.field(line, path, "terms"), `${path}.terms`).forEach((t, i) => {
    c.str(c.field(t, `${path}.terms[${i}]`, "expr"), `${path}.terms[${i}].expr`);
    c.num(c.field(t, `${path}.terms[${i}]`, "value"), `${path}.terms[${i}].value`);
  });
}

function validateBackup(p, c, path = "payload") {
  c.oneOf(c.field(p, path, "kind"), `${path}.kind`, ["v", "q"]);
  c.oneOf(c.field(p, path, "mode"), `${path}.mode`, ["expectation", "optimality"]);
  c.num(c.field(p, path, "gamma"), `${path}.gamma`);
  c.num(c.field(p, path, "old_value"), `${path}.old_value`);
  const nodes = c.arr(c.field(p, path, "nodes"), `${path}.nodes`);
  if (!nodes.length) c.fail(`${path}.nodes`, "must contain at least the root node");
  const ids = new Set();
  nodes.forEach((n, i) => {
    const np = `${path}.nodes[${i}]`;
    ids.add(c.str(c.field(n, np, "id"), `${np}.id`));
    c.oneOf(c.field(n, np, "kind"), `${np}.kind`, ["state", "action"]);
    c.str(c.field(n, np, "label"), `${np}.label`);
    c.int(c.field(n, np, "depth"), `${np}.depth`, 0);
    const v = c.field(n, np, "value");
    if (v !== null) c.num(v, `${np}.value`);
  });
  const root = c.str(c.field(p, path, "root"), `${path}.root`);
  if (!ids.has(root)) c.fail(`${path}.root`, `names node "${root}", which is not in nodes`);
  c.arr(c.field(p, path, "edges"), `${path}.edges`).forEach((e, i) => {
    const ep = `${path}.edges[${i}]`;
    c.str(c.field(e, ep, "id"), `${ep}.id`);
    for (const end of ["source", "target"]) {
      const id = c.field(e, ep, end);
      if (!ids.has(id)) c.fail(`${ep}.${end}`, `names node ${describe(id)}, which is not in nodes`);
    }
    const kind = c.oneOf(c.field(e, ep, "kind"), `${ep}.kind`, ["policy", "transition"]);
    if (kind === "policy") c.num(c.field(e, ep, "pi"), `${ep}.pi`);
    else {
      c.num(c.field(e, ep, "p"), `${ep}.p`);
      c.num(c.field(e, ep, "reward"), `${ep}.reward`);
    }
  });
  const variants = c.obj(c.field(p, path, "variants"), `${path}.variants`);
  for (const m of ["expectation", "optimality"]) {
    const vp = `${path}.variants.${m}`;
    const v = c.obj(c.field(variants, `${path}.variants`, m), vp);
    c.num(c.field(v, vp, "result"), `${vp}.result`);
    c.str(c.field(v, vp, "formula"), `${vp}.formula`);
    c.obj(c.field(v, vp, "node_values"), `${vp}.node_values`);
    c.arr(c.field(v, vp, "highlight_edges"), `${vp}.highlight_edges`);
    const lines = c.arr(c.field(v, vp, "lines"), `${vp}.lines`);
    if (!lines.length) c.fail(`${vp}.lines`, "must contain the term-by-term arithmetic");
    lines.forEach((ln, i) => validateLine(ln, `${vp}.lines[${i}]`, c));
  }
}

function validateSweep(p, c) {
  c.num(c.field(p, "payload", "gamma"), "payload.gamma");
  c.bool(c.field(p, "payload", "in_place"), "payload.in_place");
  const vb = c.nums(c.field(p, "payload", "v_before"), "payload.v_before");
  const n = vb.length;
  c.nums(c.field(p, "payload", "v_after"), "payload.v_after", n);
  c.arr(c.field(p, "payload", "terminal"), "payload.terminal", n);
  const shape = c.field(p, "payload", "shape");
  if (shape !== null) {
    c.arr(shape, "payload.shape", 2);
    if (shape[0] * shape[1] !== n) c.fail("payload.shape", `is ${shape[0]}x${shape[1]} but there are ${n} states`);
  }
  c.num(c.field(p, "payload", "delta"), "payload.delta");
  c.arr(c.field(p, "payload", "steps"), "payload.steps").forEach((st, i) => {
    const sp = `payload.steps[${i}]`;
    c.int(c.field(st, sp, "state"), `${sp}.state`, 0, n - 1);
    c.num(c.field(st, sp, "old"), `${sp}.old`);
    c.num(c.field(st, sp, "new"), `${sp}.new`);
    c.nums(c.field(st, sp, "values_after"), `${sp}.values_after`, n);
    const b = c.obj(c.field(st, sp, "backup"), `${sp}.backup`);
    if (b.schema !== SCHEMAS.backup) c.fail(`${sp}.backup.schema`, `must be "${SCHEMAS.backup}", got ${describe(b.schema)}`);
    validateBackup(b, c, `${sp}.backup`);
  });
}

function validateBandit(p, c) {
  c.str(c.field(p, "payload", "title"), "payload.title");
  const n = c.int(c.field(p, "payload", "n_arms"), "payload.n_arms", 1);
  c.arr(c.field(p, "payload", "arm_names"), "payload.arm_names", n).forEach((s, i) => c.str(s, `payload.arm_names[${i}]`));
  c.arr(c.field(p, "payload", "counts"), "payload.counts", n).forEach((x, i) => c.int(x, `payload.counts[${i}]`, 0));
  c.nums(c.field(p, "payload", "estimates"), "payload.estimates", n);
  for (const k of ["ucb_bonus", "true_means"]) {
    const v = c.field(p, "payload", k);
    if (v !== null) c.nums(v, `payload.${k}`, n);
  }
  const opt = c.field(p, "payload", "optimal_arm");
  if (opt !== null) c.int(opt, "payload.optimal_arm", 0, n - 1);
  const last = c.field(p, "payload", "last_arm");
  if (last !== null) c.int(last, "payload.last_arm", 0, n - 1);
  c.bool(c.field(p, "payload", "interactive"), "payload.interactive");
  const post = c.field(p, "payload", "posterior");
  if (post !== null) {
    c.oneOf(c.field(post, "payload.posterior", "family"), "payload.posterior.family", ["beta", "gaussian"]);
    c.nums(c.field(post, "payload.posterior", "mean"), "payload.posterior.mean", n);
    c.nums(c.field(post, "payload.posterior", "std"), "payload.posterior.std", n);
    const x = c.nums(c.field(post, "payload.posterior", "x"), "payload.posterior.x");
    c.arr(c.field(post, "payload.posterior", "density"), "payload.posterior.density", n).forEach((d, i) =>
      c.nums(d, `payload.posterior.density[${i}]`, x.length),
    );
  }
  const curves = c.obj(c.field(p, "payload", "curves"), "payload.curves");
  const x = c.arr(c.field(curves, "payload.curves", "x"), "payload.curves.x");
  for (const k of ["regret", "pct_optimal"]) {
    const v = c.field(curves, "payload.curves", k);
    if (v !== null) c.nums(v, `payload.curves.${k}`, x.length);
  }
}

function validateStreamData(s, path, c, named) {
  if (named) c.str(c.field(s, path, "name"), `${path}.name`);
  const x = c.nums(c.field(s, path, "x"), `${path}.x`);
  c.nums(c.field(s, path, "y"), `${path}.y`, x.length);
  const rm = c.field(s, path, "running_mean");
  if (rm !== null) c.nums(rm, `${path}.running_mean`, x.length);
}

function validateLearningCurve(p, c) {
  c.str(c.field(p, "payload", "title"), "payload.title");
  c.int(c.field(p, "payload", "window"), "payload.window", 1);
  const panels = c.arr(c.field(p, "payload", "panels"), "payload.panels");
  const ids = panels.map((pn, i) => c.str(c.field(pn, `payload.panels[${i}]`, "id"), `payload.panels[${i}].id`));
  const streams = c.arr(c.field(p, "payload", "streams"), "payload.streams");
  if (!streams.length) c.fail("payload.streams", "must contain at least one stream");
  streams.forEach((s, i) => {
    validateStreamData(s, `payload.streams[${i}]`, c, true);
    const panel = c.field(s, `payload.streams[${i}]`, "panel");
    if (!ids.includes(panel)) c.fail(`payload.streams[${i}].panel`, `names panel ${describe(panel)}, which is not in panels`);
  });
}

function validateDelta(p, c) {
  const streams = c.obj(c.field(p, "payload", "streams"), "payload.streams");
  for (const [name, s] of Object.entries(streams)) validateStreamData(s, `payload.streams.${name}`, c, false);
}

const VALIDATORS = {
  "q-table": validateQTable,
  backup: validateBackup,
  "value-iteration-sweep": validateSweep,
  bandit: validateBandit,
  "learning-curve": validateLearningCurve,
  "learning-curve-delta": validateDelta,
};

// Which visual a schema id belongs to; throws a SchemaError for unknown ids or versions.
export function schemaKind(payload) {
  if (payload === null || typeof payload !== "object" || Array.isArray(payload)) {
    throw new SchemaError(`not an rlf.viz payload: expected an object, got ${describe(payload)}`);
  }
  const id = payload.schema;
  if (typeof id !== "string") {
    throw new SchemaError('not an rlf.viz payload: the "schema" field is missing (expected e.g. "rlf.viz.q-table/1")');
  }
  for (const [kind, sid] of Object.entries(SCHEMAS)) if (sid === id) return kind;
  const m = /^rlf\.viz\.([a-z-]+)\/(\d+)$/.exec(id);
  if (m && SCHEMAS[m[1]]) {
    throw new SchemaError(
      `unsupported version "${id}": this site renders ${SCHEMAS[m[1]]}; rebuild the payload with the rlf package shipped with this site`,
      { schema: id },
    );
  }
  throw new SchemaError(`unknown payload schema "${id}"; known: ${Object.values(SCHEMAS).join(", ")}`, { schema: id });
}

// Validate a payload (optionally insisting on one kind); returns the kind.
export function validatePayload(payload, expectedKind = null) {
  const kind = schemaKind(payload);
  if (expectedKind && kind !== expectedKind) {
    throw new SchemaError(`expected a ${SCHEMAS[expectedKind]} payload, got "${payload.schema}"`, { schema: payload.schema });
  }
  VALIDATORS[kind](payload, checker(payload.schema));
  return kind;
}

// The notebook widgets' spec (py/rlf/viz/widget_spec.py): which traits redraw which part of a
// view, and the range of every setting. A widget sends it in its _rlf_spec trait; the view
// takes its redraw parts and slider ranges from it and from nowhere else.
export const WIDGET_SCHEMA = "rlf.viz.widget/1";

export function validateWidgetSpec(spec, view = null) {
  const c = checker(WIDGET_SCHEMA);
  c.obj(spec, "spec");
  if (spec.schema !== WIDGET_SCHEMA) {
    c.fail("spec.schema", `must be "${WIDGET_SCHEMA}" (a course package and widget script of the same build), got ${describe(spec.schema)}`);
  }
  c.str(c.field(spec, "spec", "view"), "spec.view");
  if (view !== null && spec.view !== view) c.fail("spec.view", `must be "${view}", got ${describe(spec.view)}`);
  const parts = c.obj(c.field(spec, "spec", "parts"), "spec.parts");
  for (const [part, traits] of Object.entries(parts)) c.arr(traits, `spec.parts.${part}`).forEach((t, i) => c.str(t, `spec.parts.${part}[${i}]`));
  const limits = c.obj(c.field(spec, "spec", "limits"), "spec.limits");
  for (const [name, lim] of Object.entries(limits)) {
    const lp = `spec.limits.${name}`;
    const lo = c.num(c.field(lim, lp, "min"), `${lp}.min`);
    const hi = c.num(c.field(lim, lp, "max"), `${lp}.max`);
    const step = c.num(c.field(lim, lp, "step"), `${lp}.step`);
    if (!(lo <= hi) || !(step > 0)) c.fail(lp, `must have min <= max and step > 0, got ${lo}..${hi} step ${step}`);
  }
  return spec;
}
