import { describe, expect, test } from "vitest";
import { lessonUrl } from "../../site/src/shell/main.js";

describe("front page", () => {
  test("a lesson link opens the notebook view of JupyterLite with the path encoded", () => {
    expect(lessonUrl({ path: "lessons/06a-q-learning-frozenlake.ipynb" })).toBe(
      "./lite/notebooks/index.html?path=lessons%2F06a-q-learning-frozenlake.ipynb",
    );
  });
});

describe("the lesson page says what it does (issue 33)", () => {
  test("the Stop tooltip states the grace the page waits before it restarts Python", async () => {
    const { readFileSync } = await import("node:fs");
    const { STOP_GRACE_MS, STOP_TITLE } = await import("../../site/src/shell/stop-protocol.js");
    expect(STOP_TITLE).toContain(`within ${STOP_GRACE_MS / 1000} s`);
    const html = readFileSync(new URL("../../site/lesson.html", import.meta.url), "utf8");
    expect(html).toContain(`id="stop" title="${STOP_TITLE}"`); // the title before the script runs
  });
});
