import { describe, expect, it } from "vitest";
import { armTicks, buildBanditSpec } from "../../../site/src/viz/bandit-arms/bandit-arms-spec.js";
import { renderBanditArms } from "../../../site/src/viz/bandit-arms/bandit-arms.js";
import { byTestId, textOf } from "../../../site/src/viz/shared/vnode.js";
import { OKABE_ITO } from "../../../site/src/viz/shared/palette.js";
import { createDocument, createFakePlotly } from "./fake-dom.js";
import { fixture } from "./fixtures.js";

const UCB = fixture("bandit-ucb");
const TS = fixture("bandit-thompson");

describe("buildBanditSpec", () => {
  it("UCB: estimate bars with one-sided bonus error bars, counts, q* markers, regret and % optimal", () => {
    const s = buildBanditSpec(UCB);
    expect(s.panels.map((p) => p.id)).toEqual(["arms", "counts", "curves"]);
    const [est, truth] = s.panels[0].data;
    expect(est.y).toEqual(UCB.estimates);
    expect(est.error_y.array).toEqual(UCB.ucb_bonus);
    expect(est.error_y.arrayminus).toEqual([0, 0, 0, 0, 0]);
    expect(est.text).toEqual(UCB.counts.map((c) => `N=${c}`));
    expect(est.x[2]).toBe("arm 2 ★"); // optimal arm marked by a glyph, not by colour
    expect(truth.y).toEqual(UCB.true_means);
    expect(truth.marker.symbol).toBe("diamond");
    expect(s.panels[0].title).toMatch(/UCB bonus \(c = 2\)/);
    expect(s.panels[1].data[0].y).toEqual(UCB.counts);
    const [regret, pct] = s.panels[2].data;
    expect(regret.x).toBe(UCB.curves.x);
    expect(regret.y).toEqual(UCB.curves.regret);
    expect(pct.yaxis).toBe("y2");
    expect(s.panels[2].layout.yaxis2.range).toEqual([0, 100]);
    expect(s.panels[0].layout.colorway).toEqual([...OKABE_ITO]);
    expect(s.buttons).toEqual([]); // not interactive
    expect(s.summary).toMatch(/Cumulative regret at step 1000: 43\.527/);
    expect(Number(byTestId(s.text, "bandit-estimate-2").attrs["data-value"])).toBe(1.487);
    expect(Number(byTestId(s.text, "bandit-bonus-1").attrs["data-value"])).toBe(UCB.ucb_bonus[1]);
  });

  it("Thompson: posterior densities with colour + dash per arm and pull buttons", () => {
    const s = buildBanditSpec(TS);
    expect(s.panels.map((p) => p.id)).toEqual(["arms", "counts", "posterior"]);
    const post = s.panels[2].data;
    expect(post).toHaveLength(3);
    expect(post.map((t) => t.line.dash)).toEqual(["solid", "dash", "dot"]);
    expect(post[1].y).toEqual(TS.posterior.density[1]);
    expect(s.panels[0].data[0].error_y.array).toEqual(TS.posterior.std);
    expect(s.panels[0].data[0].marker.line.width).toEqual([0, 3, 0]); // last pulled arm outlined
    expect(s.buttons.map((b) => b.label)).toEqual(["Pull red door", "Pull blue door", "Pull green door"]);
    expect(s.buttons[1].ariaLabel).toBe("Pull blue door (pulled 11 times, estimate 0.727)");
    expect(textOf(s.text)).toMatch(/Last pulled: blue door/);
  });

  it("fits: every arm has its own tick, no Plotly title (the heading is HTML), legend above the plot", () => {
    for (const p of [UCB, TS]) {
      for (const panel of buildBanditSpec(p).panels) {
        expect(panel.layout.title).toBeUndefined();
        expect(panel.title.length).toBeGreaterThan(3);
        expect(panel.layout.autosize).toBe(true);
        expect(panel.layout.width).toBeUndefined(); // the box decides
        expect(panel.layout.legend.yanchor).toBe("bottom");
        expect(panel.layout.legend.y).toBeGreaterThanOrEqual(1);
        if (panel.id === "arms" || panel.id === "counts") {
          expect(panel.layout.xaxis).toMatchObject({ type: "category", tickmode: "array", tickvals: panel.data[0].x });
          expect(panel.data[0].x).toHaveLength(p.n_arms);
        }
      }
    }
  });

  it("breaks arm labels into lines when they would not fit side by side", () => {
    const five = ["arm 0", "arm 1", "arm 2 ★", "arm 3", "arm 4"];
    expect(armTicks(600, five).ticktext).toEqual(five);
    expect(armTicks(300, five)).toEqual({ tickmode: "array", tickvals: five, ticktext: ["arm<br>0", "arm<br>1", "arm<br>2<br>★", "arm<br>3", "arm<br>4"] });
    expect(armTicks(300, ["a", "b"]).ticktext).toEqual(["a", "b"]);
  });

  it("is deterministic (snapshot of the Plotly specs)", () => {
    expect(JSON.stringify(buildBanditSpec(TS))).toBe(JSON.stringify(buildBanditSpec(TS)));
    expect(buildBanditSpec(TS).panels).toMatchSnapshot();
  });
});

describe("renderBanditArms (fake DOM + fake Plotly)", () => {
  it("emits 'pull' with the arm index from buttons (Enter/Space act as click) and bar clicks", async () => {
    const doc = createDocument();
    const plotly = createFakePlotly();
    const pulls = [];
    doc.body.addEventListener("pull", (e) => pulls.push(e.detail.arm));
    const h = await renderBanditArms(doc.body, TS, { plotly });
    expect(plotly.calls.filter((c) => c.fn === "newPlot")).toHaveLength(3);
    const btn = doc.body.byTestId("bandit-pull-2");
    expect(btn.localName).toBe("button"); // native keyboard activation
    btn.click();
    doc.body.byTestId("bandit-panel-arms").handlers.plotly_click({ points: [{ customdata: 0 }] });
    expect(pulls).toEqual([2, 0]);
    // an update after the kernel processed the pull redraws in place with Plotly.react
    const next = structuredClone(TS);
    next.counts[2] += 1;
    next.t += 1;
    next.last_arm = 2;
    await h.update(next);
    expect(plotly.calls.filter((c) => c.fn === "react")).toHaveLength(3);
    expect(doc.body.byTestId("bandit-count-2").getAttribute("data-value")).toBe("3");
    expect(doc.body.byTestId("bandit-arms").getAttribute("data-t")).toBe("20");
    h.destroy();
    expect(plotly.calls.filter((c) => c.fn === "purge")).toHaveLength(3);
  });

  it("hides pull buttons and ignores bar clicks when not interactive", async () => {
    const doc = createDocument();
    const pulls = [];
    doc.body.addEventListener("pull", (e) => pulls.push(e.detail.arm));
    await renderBanditArms(doc.body, UCB, { plotly: createFakePlotly() });
    expect(doc.body.byTestId("bandit-pull-buttons").hasAttribute("hidden")).toBe(true);
    doc.body.byTestId("bandit-panel-arms").handlers.plotly_click({ points: [{ customdata: 1 }] });
    expect(pulls).toEqual([]);
  });
});
