import { describe, expect, test } from "vitest";
import { lessonUrl } from "../../site/src/shell/main.js";

describe("front page", () => {
  test("a lesson link opens the notebook view of JupyterLite with the path encoded", () => {
    expect(lessonUrl({ path: "lessons/06a-q-learning-frozenlake.ipynb" })).toBe(
      "./lite/notebooks/index.html?path=lessons%2F06a-q-learning-frozenlake.ipynb",
    );
  });
});
