import { describe, expect, it } from "vitest";
import { buildBackupDiagramSpec, buildValueIterationSweepSpec, layoutTree } from "../../../site/src/viz/backup-diagram/backup-diagram-spec.js";
import { renderBackupDiagram, renderValueIterationSweep } from "../../../site/src/viz/backup-diagram/backup-diagram.js";
import { byTestId, findAll, textOf, toMarkup } from "../../../site/src/viz/shared/vnode.js";
import { createDocument } from "./fake-dom.js";
import { fixture } from "./fixtures.js";

const TINY = fixture("backup-v-tiny");
const V = fixture("backup-v-frozenlake");
const Q = fixture("backup-q-frozenlake");
const SWEEP = fixture("value-iteration-sweep-frozenlake");

// Approximate boxes of the diagram's text (10-11 px system-ui: about 0.6 em per character).
function textBoxes(svg) {
  // every text below the heading row (title and γ sit at y = 18): edge labels, node names, values
  return findAll(svg, (n) => n.tag === "text" && Number(n.attrs.y) > 24)
    .map((n) => {
      const size = Number(n.attrs["font-size"] ?? 10);
      const parts = n.children.filter((c) => c && typeof c === "object" && c.tag === "tspan");
      const lines = parts.length ? parts.map((p) => textOf(p)) : [textOf(n)];
      const w = Math.max(...lines.map((l) => l.length)) * size * 0.6;
      const x = Number(n.attrs.x);
      const y = Number(n.attrs.y);
      const left = n.attrs["text-anchor"] === "middle" ? x - w / 2 : n.attrs["text-anchor"] === "end" ? x - w : x;
      return { id: n.attrs["data-testid"] ?? lines[0], left, right: left + w, top: y - size * 0.8, bottom: y + size * 0.25 + (lines.length - 1) * size * 1.1 };
    });
}

function overlaps(boxes) {
  const out = [];
  for (let i = 0; i < boxes.length; i++) {
    for (let j = i + 1; j < boxes.length; j++) {
      const a = boxes[i];
      const b = boxes[j];
      if (a.left < b.right && b.left < a.right && a.top < b.bottom && b.top < a.bottom) out.push(`${a.id} / ${b.id}`);
    }
  }
  return out;
}

describe("buildBackupDiagramSpec", () => {
  it("edge labels and node values do not overlap each other (FrozenLake, v and q, both modes)", () => {
    for (const p of [V, Q, TINY]) {
      for (const mode of ["expectation", "optimality"]) {
        const boxes = textBoxes(buildBackupDiagramSpec(p, { mode }).svg);
        expect(boxes.length).toBeGreaterThan(5);
        expect(overlaps(boxes)).toEqual([]);
      }
    }
    // and the check can fail: leaves squeezed together
    const crowded = textBoxes(buildBackupDiagramSpec(V, { mode: "expectation", leafGap: 48 }).svg);
    expect(overlaps(crowded).length).toBeGreaterThan(0);
  });

  it("shows the Python result for both variants, term by term", () => {
    for (const mode of ["expectation", "optimality"]) {
      const spec = buildBackupDiagramSpec(TINY, { mode });
      expect(spec.mode).toBe(mode);
      expect(Number(byTestId(spec.arithmetic, "backup-result").attrs["data-value"])).toBe(TINY.variants[mode].result);
      const lines = findAll(spec.arithmetic, (n) => /^backup-line-\d+$/.test(n.attrs["data-testid"] ?? ""));
      expect(lines).toHaveLength(TINY.variants[mode].lines.length);
      lines.forEach((li, i) => {
        const ln = TINY.variants[mode].lines[i];
        // the rendered line reads like Python's text: same lhs and terms, value to 4 decimals
        const cut = (t) => t.slice(0, t.lastIndexOf(" = "));
        expect(cut(textOf(li))).toBe(cut(ln.text));
        expect(Number(textOf(li).slice(textOf(li).lastIndexOf(" = ") + 3))).toBeCloseTo(ln.value, 4);
        expect(Number(li.attrs["data-value"])).toBe(ln.value);
      });
    }
    expect(textOf(byTestId(buildBackupDiagramSpec(TINY, { mode: "expectation" }).arithmetic, "backup-line-2"))).toBe("v(A) = 0.5·0 + 0.5·0.725 = 0.3625");
    expect(textOf(byTestId(buildBackupDiagramSpec(TINY, { mode: "optimality" }).arithmetic, "backup-line-2"))).toBe("v(A) = max(0, 0.725) = 0.725");
  });

  it("labels edges with π(a|s) (expectation only), p(s'|s,a) and r; shows γ", () => {
    const e = buildBackupDiagramSpec(V, { mode: "expectation" });
    const o = buildBackupDiagramSpec(V, { mode: "optimality" });
    const pol = V.edges.find((x) => x.kind === "policy");
    const tr = V.edges.find((x) => x.kind === "transition" && x.reward === 1);
    expect(textOf(byTestId(e.svg, `backup-edge-label-${pol.id}`))).toBe("π=0.25");
    expect(byTestId(o.svg, `backup-edge-label-${pol.id}`)).toBeNull();
    expect(byTestId(e.svg, `backup-edge-label-${tr.id}`).children.map(textOf)).toEqual(["p=0.333", "r=1"]);
    expect(byTestId(e.svg, `backup-edge-${tr.id}`).attrs["data-p"]).toBe(String(tr.p));
    expect(textOf(byTestId(e.svg, "backup-gamma"))).toBe("γ = 0.9");
    expect(byTestId(o.svg, "backup-max-arc-s14")).not.toBeNull();
    expect(byTestId(e.svg, "backup-max-arc-s14")).toBeNull();
    // the argmax branch is highlighted in the optimality view (width, not just colour)
    const best = V.variants.optimality.highlight_edges[0];
    expect(byTestId(o.svg, `backup-edge-${best}`).attrs["data-highlight"]).toBe("true");
    expect(byTestId(o.svg, `backup-edge-${best}`).children[0].attrs["stroke-width"]).toBe("3");
  });

  it("root and action nodes carry the values of the chosen variant", () => {
    const o = buildBackupDiagramSpec(V, { mode: "optimality" });
    expect(Number(byTestId(o.svg, "backup-node-s14").attrs["data-value"])).toBe(V.variants.optimality.result);
    expect(Number(byTestId(o.svg, "backup-node-s14/a1").attrs["data-value"])).toBe(V.variants.optimality.node_values["s14/a1"]);
    expect(o.summary).toMatch(/the expectation backup gives 0\.4263/);
    const terminalLeaf = V.nodes.find((n) => n.terminal);
    expect(byTestId(o.svg, `backup-node-${terminalLeaf.id}`).attrs["aria-label"]).toMatch(/terminal/);
  });

  it("draws q backups: action root, next states, next actions", () => {
    const s = buildBackupDiagramSpec(Q);
    expect(s.mode).toBe("optimality"); // payload default
    expect(byTestId(s.svg, "backup-node-s10/a1").attrs["data-kind"]).toBe("action");
    expect(Number(byTestId(s.arithmetic, "backup-result").attrs["data-value"])).toBe(Q.variants.optimality.result);
    expect(textOf(byTestId(s.arithmetic, "backup-result"))).toBe("0.1849");
    expect(findAll(s.svg, (n) => n.attrs["data-kind"] === "action")).toHaveLength(1 + 4 * 2);
    expect(toMarkup(s.svg)).toMatchSnapshot();
  });

  it("lays out a tidy tree deterministically", () => {
    const { pos, width } = layoutTree(TINY);
    expect(pos.s0.y).toBeLessThan(pos["s0/a0"].y);
    expect(pos["s0/a1"].x).toBe((pos["s0/a1/t0"].x + pos["s0/a1/t1"].x) / 2);
    expect(width).toBe(2 * 36 + 3 * 84); // margins + 3 leaves * leafGap
    expect(toMarkup(buildBackupDiagramSpec(TINY).svg)).toMatchSnapshot();
    expect(toMarkup(buildBackupDiagramSpec(TINY, { mode: "optimality" }).arithmetic)).toMatchSnapshot();
  });
});

describe("buildValueIterationSweepSpec", () => {
  it("steps through per-state backups with the grid after each one", () => {
    const s0 = buildValueIterationSweepSpec(SWEEP, { step: 0 });
    expect(s0.nSteps).toBe(SWEEP.steps.length);
    expect(s0.state).toBe(0);
    const s1 = buildValueIterationSweepSpec(SWEEP, { step: 1 });
    expect(s1.label).toBe("Backup 2 of 11: state 1, 0 → 0.6561");
    expect(byTestId(s1.grid, "sweep-cell-1").attrs["data-current"]).toBe("true");
    expect(Number(byTestId(s1.grid, "sweep-cell-1").attrs["data-value"])).toBe(0.6561);
    expect(Number(byTestId(s1.backup.arithmetic, "backup-result").attrs["data-value"])).toBe(SWEEP.steps[1].new);
    expect(buildValueIterationSweepSpec(SWEEP, { step: 99 }).step).toBe(10);
    expect(buildValueIterationSweepSpec(SWEEP, { step: -3 }).step).toBe(0);
    expect(toMarkup(s1.grid)).toMatchSnapshot();
  });
});

describe("renderers (fake DOM)", () => {
  it("backup diagram toggles expectation/optimality and announces the mode", () => {
    const doc = createDocument();
    const modes = [];
    doc.body.addEventListener("rlf-viz-mode", (e) => modes.push(e.detail.mode));
    renderBackupDiagram(doc.body, TINY);
    const result = () => Number(doc.body.byTestId("backup-result").getAttribute("data-value"));
    expect(result()).toBe(0.3625);
    expect(doc.body.byTestId("backup-mode-expectation").getAttribute("aria-pressed")).toBe("true");
    doc.body.byTestId("backup-mode-optimality").click();
    expect(result()).toBe(0.725);
    expect(doc.body.byTestId("backup-diagram").getAttribute("data-mode")).toBe("optimality");
    expect(doc.body.byTestId("backup-mode-optimality").getAttribute("aria-pressed")).toBe("true");
    expect(modes).toEqual(["optimality"]);
  });

  it("sweep renderer steps with buttons and the slider", () => {
    const doc = createDocument();
    const steps = [];
    doc.body.addEventListener("rlf-viz-step", (e) => steps.push(e.detail));
    const h = renderValueIterationSweep(doc.body, SWEEP);
    expect(doc.body.byTestId("sweep-prev").hasAttribute("disabled")).toBe(true);
    doc.body.byTestId("sweep-next").click();
    expect(doc.body.byTestId("sweep-status").textContent).toBe("Backup 2 of 11: state 1, 0 → 0.6561");
    const slider = doc.body.byTestId("sweep-slider");
    slider.value = "10";
    slider.dispatchEvent({ type: "input", bubbles: true });
    expect(doc.body.byTestId("sweep-next").hasAttribute("disabled")).toBe(true);
    expect(Number(doc.body.byTestId("backup-result").getAttribute("data-value"))).toBe(SWEEP.steps[10].new);
    expect(steps).toEqual([{ step: 1, state: 1 }, { step: 10, state: 14 }]);
    h.goTo(0);
    expect(h.spec.step).toBe(0);
  });
});
