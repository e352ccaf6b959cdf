// A notebook handed in under another lesson's file name (issue 32): `s1006__90-my-quiz.ipynb`
// holding lesson 02 is graded as lesson 02, as before, and now says so in its identity problems
// (the gradebook's errors column) without --lesson; a copy suffix or the right name says nothing.
import { describe, expect, test } from "vitest";
import { fileNamedLesson, identify } from "../../tools/grade.mjs";

const masters = new Map([["02-opening-hook", { lesson: "s2" }], ["90-my-quiz", { lesson: "s90" }]]);
const nb = (id, student = "s1006") => JSON.stringify({ nbformat: 4, metadata: { rlf: { id, lesson: "s2", student_id: student } }, cells: [] });

describe("a notebook named as another lesson", () => {
  test("is graded as the lesson it holds, and flagged", () => {
    const who = identify("subs/s1006__90-my-quiz.ipynb", nb("02-opening-hook"), masters, "metadata");
    expect(who.lesson).toBe("02-opening-hook");
    expect(who.identity.join("\n")).toContain("the file name names lesson 90-my-quiz but the notebook is lesson 02-opening-hook");
  });
  test("the right name, a browser's copy suffix or a name without a lesson flag nothing", () => {
    for (const f of ["s1006__02-opening-hook.ipynb", "s1006__02-opening-hook (1).ipynb", "s1006__sub.ipynb", "notebook.ipynb"]) {
      const who = identify(f, nb("02-opening-hook"), masters, "metadata");
      expect(who.identity.join("\n"), f).not.toContain("names lesson");
    }
    expect(fileNamedLesson("s1__02-opening-hook (1)")).toBe("02-opening-hook");
    expect(fileNamedLesson("s1__" + "9".repeat(1_000_000))).toBeNull(); // bounded
  });
});
