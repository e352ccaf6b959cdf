import { describe, expect, it } from "vitest";
import { buildQTableSpec, nextCell } from "../../../site/src/viz/q-table/q-table-spec.js";
import { renderQTable } from "../../../site/src/viz/q-table/q-table.js";
import { byTestId, findAll, textOf, toMarkup } from "../../../site/src/viz/shared/vnode.js";
import { CIVIDIS } from "../../../site/src/viz/shared/palette.js";
import { createDocument } from "./fake-dom.js";
import { fixture } from "./fixtures.js";

const P = fixture("q-table-frozenlake");
const D = fixture("q-table-diff");

describe("buildQTableSpec", () => {
  const spec = buildQTableSpec(P);

  it("draws one focusable, labelled cell per state carrying the kernel's numbers", () => {
    const cells = findAll(spec.svg, (n) => n.attrs.role === "gridcell");
    expect(cells).toHaveLength(16);
    cells.forEach((c, s) => {
      expect(c.attrs["data-state"]).toBe(String(s));
      expect(Number(c.attrs["data-value"])).toBe(P.value[s]);
      expect(c.attrs["data-q"]).toBe(P.q[s].join(","));
      expect(c.attrs.tabindex).toBe(s === 0 ? "0" : "-1"); // roving tabindex
      expect(c.attrs["aria-label"]).toMatch(new RegExp(`state ${s}`));
    });
    // heatmap text equals the payload value at the payload's digits
    expect(textOf(byTestId(spec.svg, "q-cell-text-14"))).toBe(P.value[14].toFixed(P.digits));
    expect(textOf(byTestId(spec.svg, "q-cell-text-14"))).toBe("0.64");
  });

  it("marks terminal cells and draws no arrows there; greedy arrows elsewhere (ties too)", () => {
    for (const s of [5, 7, 11, 12, 15]) {
      expect(byTestId(spec.svg, `q-cell-${s}`).attrs["data-terminal"]).toBe("true");
      expect(textOf(byTestId(spec.svg, `q-cell-text-${s}`))).toBe("terminal");
      expect(findAll(spec.svg, (n) => (n.attrs["data-testid"] ?? "").startsWith(`q-arrow-${s}-`))).toHaveLength(0);
    }
    expect(byTestId(spec.svg, "q-arrow-14-1")).not.toBeNull(); // down
    expect(P.greedy[6]).toEqual([0, 2]); // a true tie in Q*: both arrows drawn
    expect(byTestId(spec.svg, "q-arrow-6-0")).not.toBeNull();
    expect(byTestId(spec.svg, "q-arrow-6-2")).not.toBeNull();
  });

  it("colours with cividis over the payload domain and labels cells for screen readers", () => {
    const rect0 = byTestId(spec.svg, "q-cell-rect-0");
    expect(rect0.attrs.fill).toMatch(/^#[0-9A-F]{6}$/);
    expect(byTestId(spec.svg, "q-cell-rect-5").attrs.fill).toBe("#DDDDDD");
    expect(byTestId(spec.svg, "q-legend").children[0].attrs.fill).toBe(CIVIDIS[0]);
    expect(spec.cells[14].ariaLabel).toBe(
      "Row 4, column 3, state 14 (F): max Q 0.64, greedy down ↓. Q: left 0.40, down 0.64, right 0.61, up 0.54",
    );
    expect(spec.cells[14].tooltip).toContain("down ↓: 0.64 (greedy)");
    expect(spec.summary).toMatch(/Greedy policy by row: row 1: ← ↑ ← ↑; row 2: ← terminal ←\/→ terminal/);
    expect(Number(byTestId(spec.text, "q-sr-value-14").attrs["data-value"])).toBe(P.value[14]);
  });

  it("is deterministic (markup snapshot)", () => {
    expect(toMarkup(buildQTableSpec(P).svg)).toBe(toMarkup(spec.svg));
    expect(toMarkup(spec.svg)).toMatchSnapshot();
  });

  it("diff view shows max Q − max Q_ref with a diverging map and flags policy disagreements", () => {
    const d = buildQTableSpec(D, { view: "diff" });
    expect(d.view).toBe("diff");
    expect(textOf(byTestId(d.svg, "q-cell-text-14"))).toBe("-0.11");
    expect(Number(byTestId(d.svg, "q-cell-14").attrs["data-value"])).toBe(D.reference.value_diff[14]);
    expect(d.summary).toMatch(/greedy policy differs in 0 state/);
    // a disagreement gets a dashed outline and a ≠ glyph (not colour alone)
    const p2 = structuredClone(D);
    p2.reference.policy_agrees[0] = false;
    p2.reference.n_policy_disagreements = 1;
    const d2 = buildQTableSpec(p2, { view: "diff" });
    expect(textOf(byTestId(d2.svg, "q-disagree-0"))).toBe("≠");
    expect(byTestId(d2.svg, "q-cell-rect-0").attrs["stroke-dasharray"]).toBe("6 3");
    expect(d2.cells[0].ariaLabel).toMatch(/policies differ/);
    expect(toMarkup(d.svg)).toMatchSnapshot();
    // no reference -> values view even if diff is asked for
    expect(buildQTableSpec(P, { view: "diff" }).view).toBe("values");
  });

  it("a GridWorld wall ('#', kept by the model as a terminal index) is drawn as a wall, not 'terminal'", () => {
    const labels = P.cell_labels.slice();
    labels[5] = "#"; // state 5 is a hole (terminal) in the fixture; call it a wall
    const s = buildQTableSpec({ ...P, cell_labels: labels });
    expect(textOf(byTestId(s.svg, "q-cell-text-5"))).toBe("wall");
    expect(byTestId(s.svg, "q-cell-5").attrs["aria-label"]).toMatch(/wall, not a state/);
    expect(byTestId(s.svg, "q-cell-5").attrs["data-wall"]).toBe("true");
    expect(textOf(byTestId(s.text, "q-sr-value-5"))).toBe("wall");
    expect(s.summary).toMatch(/wall/);
    // real terminal cells (holes H, the goal G) still say terminal
    expect(textOf(byTestId(s.svg, "q-cell-text-15"))).toBe("terminal");
    expect(textOf(byTestId(s.svg, "q-cell-text-7"))).toBe("terminal");
    // a '#' label on a non-terminal cell is just a label
    const t = buildQTableSpec({ ...P, cell_labels: labels, terminal: P.terminal.map((v, i) => (i === 5 ? false : v)) });
    expect(textOf(byTestId(t.svg, "q-cell-text-5"))).not.toBe("wall");
  });

  it("non-grid actions print names instead of arrows", () => {
    const p = { ...P, shape: [1, 2], q: [[1, 2], [3, 0]], value: [2, 3], greedy: [[1], [0]], terminal: [false, false], cell_labels: null, actions: [{ name: "hit", arrow: null, dr: 0, dc: 0 }, { name: "stick", arrow: null, dr: 0, dc: 0 }], domain: [0, 3], reference: null };
    const s = buildQTableSpec(p);
    expect(textOf(s.svg)).toContain("stick");
    expect(s.cells[0].ariaLabel).toMatch(/greedy stick/);
  });

  it("nextCell moves within the grid and clamps at edges", () => {
    expect(nextCell(5, "ArrowRight", [4, 4])).toBe(6);
    expect(nextCell(3, "ArrowRight", [4, 4])).toBe(3);
    expect(nextCell(0, "ArrowUp", [4, 4])).toBe(0);
    expect(nextCell(1, "ArrowDown", [4, 4])).toBe(5);
    expect(nextCell(6, "Home", [4, 4])).toBe(4);
    expect(nextCell(6, "End", [4, 4])).toBe(7);
    expect(nextCell(6, "a", [4, 4])).toBeNull();
  });
});

describe("renderQTable (fake DOM)", () => {
  it("shows per-action values on keyboard focus and moves focus with arrow keys", () => {
    const doc = createDocument();
    const handle = renderQTable(doc.body, P);
    const cell0 = doc.body.byTestId("q-cell-0");
    const tip = doc.body.byTestId("q-table-tooltip");
    expect(tip.hasAttribute("hidden")).toBe(true);
    cell0.focus();
    expect(tip.hasAttribute("hidden")).toBe(false);
    expect(tip.textContent).toContain("left ←: 0.07 (greedy)");
    expect(cell0.getAttribute("aria-describedby")).toBe(tip.getAttribute("id"));
    const evt = cell0.key("ArrowRight");
    expect(evt.defaultPrevented).toBe(true);
    expect(doc.activeElement.getAttribute("data-state")).toBe("1");
    expect(doc.body.byTestId("q-cell-1").getAttribute("tabindex")).toBe("0");
    expect(cell0.getAttribute("tabindex")).toBe("-1");
    expect(tip.textContent).toMatch(/^State 1 \(F\)/);
    doc.activeElement.key("Escape");
    expect(tip.hasAttribute("hidden")).toBe(true);
    expect(doc.body.byTestId("q-table-view-toggle").hasAttribute("hidden")).toBe(true);
    expect(doc.body.byTestId("q-table-summary")).not.toBeNull();
    handle.destroy();
    expect(doc.body.children).toHaveLength(0);
  });

  it("toggles the diff view and validates updates before replacing", () => {
    const doc = createDocument();
    const handle = renderQTable(doc.body, D);
    const toggle = doc.body.byTestId("q-table-view-toggle");
    expect(toggle.getAttribute("aria-pressed")).toBe("false");
    toggle.click();
    expect(doc.body.byTestId("q-table").getAttribute("data-view")).toBe("diff");
    expect(doc.body.byTestId("q-table-view-toggle").getAttribute("aria-pressed")).toBe("true");
    expect(doc.body.byTestId("q-cell-text-14").textContent).toBe("-0.11");
    expect(() => handle.update({ ...P, q: [] })).toThrow(/payload.q must have length 16/);
    expect(doc.body.byTestId("q-cell-text-14").textContent).toBe("-0.11");
    handle.update(P);
    expect(doc.body.byTestId("q-cell-text-14").textContent).toBe("0.64");
  });
});
