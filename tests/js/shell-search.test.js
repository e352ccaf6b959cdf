import { describe, expect, test } from "vitest";
import { buildIndex, parseSearchIndex, searchLessons, tokens } from "../../site/src/shell/search.js";

const lessons = [
  { id: "04a", title: "19.1 The agent–environment interaction loop", section: "19.1" },
  { id: "04c", title: "19.3 Q-learning: learning Q* without a model", section: "19.3" },
  { id: "06a", title: "Implementation 1: tabular Q-learning on FrozenLake", section: "6.1" },
  { id: "10", title: "Interview prep", section: "10" },
];

describe("search", () => {
  test("tokens: lower case, accents and punctuation gone, section numbers kept", () => {
    expect(tokens("Q-learning — Café 19.3!")).toEqual(["q", "learning", "cafe", "19.3"]);
  });
  test("every term must match a word start; title matches rank first, ties keep course order", () => {
    const index = buildIndex(lessons);
    expect(searchLessons(index, "q-learn")).toEqual(["04c", "06a"]);
    expect(searchLessons(index, "frozen")).toEqual(["06a"]);
    expect(searchLessons(index, "frozen loop")).toEqual([]);
    expect(searchLessons(index, "")).toEqual(["04a", "04c", "06a", "10"]);
  });
  test("a section number finds its lesson", () => {
    expect(searchLessons(buildIndex(lessons), "6.1")[0]).toBe("06a");
    expect(searchLessons(buildIndex(lessons), "19")).toEqual(["04a", "04c"]);
  });
  test("the build's text index (rlf.search/1) makes body words findable", () => {
    const texts = parseSearchIndex({ schema: "rlf.search/1", lessons: { 10: { headings: ["UCB1 challenge"], text: "regret bounds for bandits" } } });
    const index = buildIndex(lessons, texts);
    expect(searchLessons(index, "bandit")).toEqual(["10"]);
    expect(searchLessons(index, "ucb1")).toEqual(["10"]);
    expect(parseSearchIndex({ schema: "other" })).toEqual({});
  });
});
