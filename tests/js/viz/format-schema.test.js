import { describe, expect, it } from "vitest";
import { formatCompact, formatNumber, formatSigned, round, roundAll } from "../../../site/src/viz/shared/format.js";
import { SCHEMAS, SchemaError, schemaKind, validatePayload } from "../../../site/src/viz/shared/schema.js";
import { FIXTURE_NAMES, fixture } from "./fixtures.js";

describe("format", () => {
  it("rounds deterministically and never prints -0", () => {
    expect(round(0.1 + 0.2)).toBe(0.3);
    expect(Object.is(round(-1e-9), 0)).toBe(true);
    expect(roundAll([[1 / 3], 2 / 3], 2)).toEqual([[0.33], 0.67]);
    expect(formatNumber(-0.0001, 2)).toBe("0.00");
    expect(formatNumber(1.005, 2)).toBe("1.00"); // 1.005 is 1.00499... in binary, as in Python
    expect(formatNumber(null)).toBe("n/a");
    expect(formatSigned(0.5)).toBe("+0.50");
    expect(formatSigned(-0.5)).toBe("-0.50");
    expect(formatSigned(0)).toBe("0.00");
  });

  it("formatCompact matches Python's rlf.viz._common.fmt", () => {
    // Python: fmt(0.3333333), fmt(2.0), fmt(-0.0), fmt(1e-9) -> '0.333', '2', '0', '0'
    expect([0.3333333, 2.0, -0.0, 1e-9].map((x) => formatCompact(x))).toEqual(["0.333", "2", "0", "0"]);
    expect(formatCompact(-0.25)).toBe("-0.25");
  });
});

describe("schema validation", () => {
  it("knows the same schema ids as Python (SCHEMAS in py/rlf/viz/_common.py)", () => {
    expect(Object.values(SCHEMAS).sort()).toEqual([
      "rlf.viz.backup/1", "rlf.viz.bandit/1", "rlf.viz.learning-curve-delta/1", "rlf.viz.learning-curve/1", "rlf.viz.q-table/1", "rlf.viz.value-iteration-sweep/1",
    ]);
  });

  it.each(FIXTURE_NAMES)("fixture %s validates", (name) => {
    const p = fixture(name);
    expect(validatePayload(p)).toBe(schemaKind(p));
  });

  const bad = [
    ["not an object", null, /not an rlf\.viz payload: expected an object, got null/],
    ["missing schema", { title: "x" }, /"schema" field is missing/],
    ["unknown visual", { schema: "rlf.viz.pie/1" }, /unknown payload schema "rlf\.viz\.pie\/1"; known: rlf\.viz\.q-table\/1/],
    ["future version", { schema: "rlf.viz.q-table/2" }, /unsupported version "rlf\.viz\.q-table\/2": this site renders rlf\.viz\.q-table\/1/],
  ];
  it.each(bad)("rejects %s with a clear message", (_, payload, msg) => {
    expect(() => validatePayload(payload)).toThrow(SchemaError);
    expect(() => validatePayload(payload)).toThrow(msg);
  });

  const mutate = (name, fn) => {
    const p = fixture(name);
    fn(p);
    return p;
  };
  const broken = [
    ["q row too short", mutate("q-table-frozenlake", (p) => p.q[3].pop()), "rlf.viz.q-table/1: payload.q[3] must have length 4, got 3"],
    ["q value NaN-ish", mutate("q-table-frozenlake", (p) => (p.q[0][1] = "0.5")), 'rlf.viz.q-table/1: payload.q[0][1] must be a finite number, got "0.5"'],
    ["shape mismatch", mutate("q-table-frozenlake", (p) => (p.shape = [4, 5])), "rlf.viz.q-table/1: payload.q must have length 20, got 16"],
    ["greedy out of range", mutate("q-table-frozenlake", (p) => (p.greedy[0] = [7])), "rlf.viz.q-table/1: payload.greedy[0][0] must be an integer in 0..3, got number"],
    ["missing reference field", mutate("q-table-diff", (p) => delete p.reference.diff), "rlf.viz.q-table/1: payload.reference.diff is missing"],
    ["backup edge to nowhere", mutate("backup-v-tiny", (p) => (p.edges[0].target = "zz")), 'rlf.viz.backup/1: payload.edges[0].target names node "zz", which is not in nodes'],
    ["backup without optimality", mutate("backup-v-tiny", (p) => delete p.variants.optimality), "rlf.viz.backup/1: payload.variants.optimality is missing"],
    ["backup bad mode", mutate("backup-v-tiny", (p) => (p.mode = "mean")), 'rlf.viz.backup/1: payload.mode must be one of "expectation", "optimality", got "mean"'],
    ["sweep step backup", mutate("value-iteration-sweep-frozenlake", (p) => (p.steps[2].backup.schema = "rlf.viz.backup/7")), 'rlf.viz.value-iteration-sweep/1: payload.steps[2].backup.schema must be "rlf.viz.backup/1", got "rlf.viz.backup/7"'],
    ["bandit counts", mutate("bandit-ucb", (p) => (p.counts[1] = -2)), "rlf.viz.bandit/1: payload.counts[1] must be an integer in 0..Infinity, got number"],
    ["bandit density", mutate("bandit-thompson", (p) => p.posterior.density[2].pop()), "rlf.viz.bandit/1: payload.posterior.density[2] must have length 51, got 50"],
    ["curve lengths", mutate("learning-curve", (p) => p.streams[0].y.pop()), "rlf.viz.learning-curve/1: payload.streams[0].y must have length 200, got 199"],
    ["panel name", mutate("learning-curve", (p) => (p.streams[1].panel = "nope")), 'rlf.viz.learning-curve/1: payload.streams[1].panel names panel "nope", which is not in panels'],
    ["delta running mean", mutate("learning-curve-delta", (p) => p.streams.return.running_mean.pop()), "rlf.viz.learning-curve-delta/1: payload.streams.return.running_mean must have length 10, got 9"],
  ];
  it.each(broken)("reports %s with schema, path and expectation", (_, payload, msg) => {
    let err;
    try {
      validatePayload(payload);
    } catch (e) {
      err = e;
    }
    expect(err).toBeInstanceOf(SchemaError);
    expect(err.message).toBe(msg);
    expect(err.schema).toBe(payload.schema);
    expect(err.path).toBe(msg.split(": ")[1].split(" ")[0]);
  });

  it("insists on the expected kind", () => {
    expect(() => validatePayload(fixture("bandit-ucb"), "q-table")).toThrow('expected a rlf.viz.q-table/1 payload, got "rlf.viz.bandit/1"');
  });
});
