import { describe, expect, it } from "vitest";
import { applyRescue, rescueOf, sameSources, validRescue } from "../../site/src/shell/rescue.js";

const stored = {
  nbformat: 4, metadata: { rlf: { lesson: "x" } },
  cells: [
    { id: "a", cell_type: "markdown", source: "# Title", metadata: {} },
    { id: "b", cell_type: "code", source: ["x = 1\n", "print(x)"], metadata: { tags: ["t"] }, outputs: [{ output_type: "stream", text: "1\n" }], execution_count: 3 },
    { id: "c", cell_type: "code", source: "y = 2", metadata: {}, outputs: [{ output_type: "stream", text: "old\n" }], execution_count: 4 },
  ],
};

describe("the rescue copy of a lesson", () => {
  it("keeps ids, types and sources only", () => {
    const r = rescueOf(stored, 5);
    expect(r).toEqual({ schema: "rlf.rescue/1", time: 5, cells: [
      { id: "a", cell_type: "markdown", source: "# Title" },
      { id: "b", cell_type: "code", source: "x = 1\nprint(x)" },
      { id: "c", cell_type: "code", source: "y = 2" },
    ] });
    expect(validRescue(r)).toBe(true);
    expect(sameSources(stored, r)).toBe(true);
  });

  it("gives nothing to write when the stored copy already holds the text", () => {
    expect(applyRescue(stored, rescueOf(stored))).toBeNull();
  });

  it("lays edited text over the stored copy, keeping unchanged cells' outputs and metadata", () => {
    const r = rescueOf(stored);
    r.cells[2].source = "y = 3  # my answer";
    r.cells.push({ id: null, cell_type: "code", source: "print('new')" });
    const nb = applyRescue(stored, r);
    expect(nb.metadata).toEqual(stored.metadata);
    expect(nb.cells.map((c) => c.source)).toEqual(["# Title", "x = 1\nprint(x)", "y = 3  # my answer", "print('new')"]);
    expect(nb.cells[1]).toMatchObject({ outputs: stored.cells[1].outputs, execution_count: 3, metadata: { tags: ["t"] } });
    expect(nb.cells[2]).toMatchObject({ id: "c", outputs: [], execution_count: null });
    expect(nb.cells[3]).toMatchObject({ cell_type: "code", outputs: [], execution_count: null, metadata: {} });
    expect(nb.cells[0].outputs).toBeUndefined();
  });

  it("ignores a damaged rescue copy", () => {
    expect(applyRescue(stored, { schema: "rlf.rescue/1", cells: [{ cell_type: "code", source: 5 }] })).toBeNull();
    expect(applyRescue(stored, { schema: "other", cells: [] })).toBeNull();
    expect(validRescue(null)).toBe(false);
  });
});
