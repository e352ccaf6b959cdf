// Front page: the table of contents, read from lessons.json (written by the build).
export function lessonUrl(lesson) {
  return `./lite/notebooks/index.html?path=${encodeURIComponent(lesson.path)}`;
}

export function renderContents(list, manifest) {
  list.replaceChildren();
  for (const lesson of manifest.lessons) {
    const li = document.createElement("li");
    li.dataset.lesson = lesson.id;
    const a = document.createElement("a");
    a.href = lessonUrl(lesson);
    a.textContent = `${lesson.section} · ${lesson.title}`;
    li.append(a);
    const facts = [lesson.minutes && `${lesson.minutes} min`, lesson.bloom].filter(Boolean).join(" · ");
    if (facts) {
      const span = document.createElement("span");
      span.className = "facts";
      span.textContent = facts;
      li.append(" ", span);
    }
    list.append(li);
  }
}

async function main() {
  const status = document.getElementById("lesson-status");
  try {
    const res = await fetch("./lessons.json");
    if (!res.ok) throw new Error(`lessons.json: HTTP ${res.status}`);
    const manifest = await res.json();
    renderContents(document.getElementById("lessons"), manifest);
    status.textContent = `${manifest.lessons.length} lessons`;
  } catch (err) {
    status.textContent = `Could not load the table of contents (${err.message}).`;
  }
}

if (typeof document !== "undefined") main();
