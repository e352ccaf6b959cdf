// GridWorld editing for the gridworld playground (site/src/playgrounds/grid-edit.js).
import { describe, expect, it } from "vitest";
import { applyTool, cellLabel, gridSpec, moveFocus, resizeLayout, validateLayout } from "../../site/src/playgrounds/grid-edit.js";

const L = ["S...", ".#.X", "...G"];

describe("applyTool", () => {
  it("paints and toggles a cell back to free", () => {
    const a = applyTool(L, 0, 1, "wall");
    expect(a.layout).toEqual(["S#..", ".#.X", "...G"]);
    expect(a.changed).toBe(true);
    expect(a.message).toBe("row 1, column 2: wall");
    const b = applyTool(a.layout, 0, 1, "wall");
    expect(b.layout).toEqual(L);
    expect(applyTool(L, 1, 3, "hole").layout[1]).toBe(".#.H");
    expect(applyTool(L, 2, 3, "goal").layout[2]).toBe("....");
    expect(L).toEqual(["S...", ".#.X", "...G"]); // never mutated
  });

  it("moves the start, never removes it", () => {
    const moved = applyTool(L, 2, 0, "start");
    expect(moved.layout).toEqual(["....", ".#.X", "S..G"]);
    expect(validateLayout(moved.layout)).toEqual([]);
    const refused = applyTool(L, 0, 0, "wall");
    expect(refused.changed).toBe(false);
    expect(refused.layout).toBe(L);
    expect(refused.message).toMatch(/is the start/);
    expect(applyTool(L, 0, 0, "start").changed).toBe(false);
  });

  it("rejects unknown tools and cells outside the grid", () => {
    expect(() => applyTool(L, 0, 0, "lava")).toThrow(/unknown tool/);
    expect(() => applyTool(L, 3, 0, "wall")).toThrow(/outside/);
  });
});

describe("validateLayout / resizeLayout", () => {
  it("needs exactly one start, equal rows, known cells", () => {
    expect(validateLayout(L)).toEqual([]);
    expect(validateLayout(["....", "...G"])).toEqual(["exactly one start cell is needed (found 0)"]);
    expect(validateLayout(["S.", "S."])[0]).toMatch(/found 2/);
    expect(validateLayout(["S..", "."])).toContain("rows must have equal length");
    expect(validateLayout(["SQ"])[0]).toMatch(/unknown cells Q/);
    expect(validateLayout([])).toEqual(["the grid needs at least one row"]);
  });

  it("keeps the top-left part, pads with free cells, keeps a start", () => {
    expect(resizeLayout(L, 2, 5)).toEqual(["S....", ".#.X."]);
    expect(resizeLayout(["..S"], 1, 2)).toEqual(["S."]);
    expect(resizeLayout(L, 40, 0).length).toBe(10);
    expect(resizeLayout(L, 40, 0)[0]).toBe("S");
  });
});

describe("moveFocus", () => {
  it("moves with arrows inside the grid, Home/End along the row, Ctrl for corners", () => {
    expect(moveFocus(1, 1, "ArrowLeft", 3, 4)).toEqual([1, 0]);
    expect(moveFocus(1, 0, "ArrowLeft", 3, 4)).toBeNull();
    expect(moveFocus(1, 1, "ArrowDown", 3, 4)).toEqual([2, 1]);
    expect(moveFocus(2, 1, "ArrowDown", 3, 4)).toBeNull();
    expect(moveFocus(0, 3, "ArrowRight", 3, 4)).toBeNull();
    expect(moveFocus(0, 1, "ArrowUp", 3, 4)).toBeNull();
    expect(moveFocus(1, 2, "Home", 3, 4)).toEqual([1, 0]);
    expect(moveFocus(1, 2, "End", 3, 4)).toEqual([1, 3]);
    expect(moveFocus(1, 2, "Home", 3, 4, true)).toEqual([0, 0]);
    expect(moveFocus(1, 2, "End", 3, 4, true)).toEqual([2, 3]);
    expect(moveFocus(1, 2, "Enter", 3, 4)).toBeNull();
  });
});

describe("cellLabel / gridSpec", () => {
  it("labels cells for screen readers", () => {
    expect(cellLabel(L, 1, 3)).toBe("Row 2, column 4: penalty cell");
    expect(cellLabel(L, 2, 3)).toBe("Row 3, column 4: goal (ends the episode)");
  });

  it("builds the spec grid_new takes, clamping probabilities", () => {
    expect(gridSpec(L, { step_cost: "-0.5", goal_reward: "10", hole_reward: "", penalty_reward: "-5", slip: "1.5", gamma: "0.95", max_episode_steps: "99.6" })).toEqual({
      layout: L, step_cost: -0.5, goal_reward: 10, hole_reward: -1, penalty_reward: -5, slip: 1, gamma: 0.95, max_episode_steps: 100,
    });
  });
});
