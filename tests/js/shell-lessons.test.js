import { describe, expect, test } from "vitest";
import { findLesson, lessonFacts, lessonLabel, lessonPageUrl, lessonsOf, neighbours, notebookUrl, shippedNotebookUrl } from "../../site/src/shell/lessons.js";
import { lessonUrl } from "../../site/src/shell/main.js";

const manifest = {
  schema: "rlf.lessons/1",
  lessons: [
    { id: "04a-loop", path: "lessons/04a-loop.ipynb", title: "19.1 The loop", section: "19.1", minutes: 20, bloom: "remember" },
    { id: "04b-mdp", path: "lessons/04b-mdp.ipynb", title: "MDPs", section: "19.2" },
    { id: "06a-q", path: "lessons/06a-q.ipynb", title: "Q-learning", section: "6.1", minutes: 25, bloom: "apply" },
  ],
};

describe("lessons", () => {
  test("a manifest gives its lessons in order; anything else is refused", () => {
    expect(lessonsOf(manifest).map((l) => l.id)).toEqual(["04a-loop", "04b-mdp", "06a-q"]);
    expect(() => lessonsOf({ lessons: [] })).toThrow(/rlf.lessons\/1/);
  });
  test("previous and next follow the course order and stop at the ends", () => {
    const ls = lessonsOf(manifest);
    expect(neighbours(ls, "04b-mdp")).toMatchObject({ index: 1, prev: { id: "04a-loop" }, next: { id: "06a-q" } });
    expect(neighbours(ls, "04a-loop").prev).toBeNull();
    expect(neighbours(ls, "06a-q").next).toBeNull();
    expect(neighbours(ls, "nope")).toEqual({ index: -1, prev: null, next: null });
    expect(findLesson(ls, "06a-q").title).toBe("Q-learning");
  });
  test("URLs: the wrapper page, the notebook view, the shipped file", () => {
    expect(lessonPageUrl("06a-q")).toBe("./lesson.html?id=06a-q");
    expect(notebookUrl(manifest.lessons[2])).toBe("./lite/notebooks/index.html?path=lessons%2F06a-q.ipynb");
    expect(lessonUrl(manifest.lessons[2])).toBe(notebookUrl(manifest.lessons[2]));
    expect(shippedNotebookUrl(manifest.lessons[2])).toBe("./lite/files/lessons/06a-q.ipynb");
  });
  test("labels do not repeat a section number the title already has; facts name time and Bloom level", () => {
    expect(lessonLabel(manifest.lessons[0])).toBe("19.1 The loop");
    expect(lessonLabel(manifest.lessons[1])).toBe("19.2 MDPs");
    expect(lessonFacts(manifest.lessons[2])).toBe("25 min · Bloom: apply");
    expect(lessonFacts(manifest.lessons[1])).toBe("");
  });
});
