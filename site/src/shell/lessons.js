// The course's lessons as the build lists them in lessons.json ({"schema":"rlf.lessons/1"}),
// and the URLs that open them. Pure: no DOM, unit-tested in tests/js/shell-lessons.test.js.

export const LESSONS_SCHEMA = "rlf.lessons/1";

// Validate a manifest and return its lessons in course order (the build writes them in order).
export function lessonsOf(manifest) {
  if (!manifest || manifest.schema !== LESSONS_SCHEMA || !Array.isArray(manifest.lessons)) {
    throw new Error(`lessons.json is not an ${LESSONS_SCHEMA} manifest`);
  }
  return manifest.lessons.filter((l) => l && typeof l.id === "string" && typeof l.path === "string");
}

// The course wrapper page for a lesson (previous / next / contents, stop, submission).
export function lessonPageUrl(id) {
  return `./lesson.html?id=${encodeURIComponent(id)}`;
}

// JupyterLite's simple notebook view of a lesson (relative to the site root).
export function notebookUrl(lesson) {
  return `./lite/notebooks/index.html?path=${encodeURIComponent(lesson.path)}`;
}

// The notebook exactly as the course ships it (what "reset to the original" restores).
export function shippedNotebookUrl(lesson) {
  return `./lite/files/${lesson.path.split("/").map(encodeURIComponent).join("/")}`;
}

export function findLesson(lessons, id) {
  return lessons.find((l) => l.id === id) || null;
}

// Previous and next lesson in course order (null at either end or for an unknown id).
export function neighbours(lessons, id) {
  const index = lessons.findIndex((l) => l.id === id);
  if (index < 0) return { index, prev: null, next: null };
  return { index, prev: lessons[index - 1] || null, next: lessons[index + 1] || null };
}

// "25 min · apply" — the facts shown next to a lesson.
export function lessonFacts(lesson) {
  return [lesson.minutes ? `${lesson.minutes} min` : "", lesson.bloom ? `Bloom: ${lesson.bloom}` : ""]
    .filter(Boolean)
    .join(" · ");
}

// "6.1 Implementation 1: …" (titles that already start with their section number stay as they are).
export function lessonLabel(lesson) {
  const title = String(lesson.title || lesson.id);
  const section = String(lesson.section || "");
  return section && !title.startsWith(section) ? `${section} ${title}` : title;
}
