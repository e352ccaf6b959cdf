// Front page: the table of contents (lessons.json, written by the build), search, progress
// (export / import / reset), the student id, playground slots and offline caching.
import { lessonFacts, lessonLabel, lessonPageUrl, lessonsOf, notebookUrl } from "./lessons.js";
import { makeAvailableOffline, offlineStatus, registerServiceWorker } from "./offline.js";
import { PROGRESS_CHANNEL } from "./progress-events.js";
import { emptyProgress, exportProgress, lessonSummary, mergeProgress, overallSummary, parseProgress, summaryText } from "./progress-store.js";
import { buildIndex, parseSearchIndex, searchLessons } from "./search.js";
import { downloadText, getStudentId, loadProgress, onProgressChange, recordEvents, saveProgress, setStudentId } from "./storage.js";
import { normalizeStudentId } from "./submission.js";

// Kept for older links and tests: the bare notebook view of a lesson.
export function lessonUrl(lesson) {
  return notebookUrl(lesson);
}

export function renderContents(list, lessons, progress) {
  list.replaceChildren();
  for (const lesson of lessons) {
    const li = document.createElement("li");
    li.dataset.lesson = lesson.id;
    const a = document.createElement("a");
    a.href = lessonPageUrl(lesson.id);
    a.textContent = lessonLabel(lesson);
    li.append(a);
    const facts = lessonFacts(lesson);
    if (facts) {
      const span = document.createElement("span");
      span.className = "facts";
      span.textContent = facts;
      li.append(" ", span);
    }
    const state = document.createElement("span");
    state.className = "lesson-progress";
    li.append(" ", state);
    list.append(li);
  }
  updateLessonProgress(list, lessons, progress);
}

function updateLessonProgress(list, lessons, progress) {
  for (const lesson of lessons) {
    const el = list.querySelector(`li[data-lesson="${CSS.escape(lesson.id)}"] .lesson-progress`);
    if (!el) continue;
    const s = lessonSummary(progress, lesson.id, lesson.exercises || []);
    const text = summaryText(s);
    el.textContent = text ? `— ${text}` : "";
    el.dataset.state = s.total && s.passed === s.total ? "done" : s.attempted || s.visited ? "started" : "new";
  }
}

function renderSummary(el, lessons, progress) {
  const o = overallSummary(progress, lessons);
  el.textContent = o.attempted || o.visited
    ? `${o.visited} of ${o.lessons} lessons opened; ${o.passed} exercise${o.passed === 1 ? "" : "s"} passed`
      + (o.total ? ` of ${o.total}` : "") + (o.attempted > o.passed ? ` (${o.attempted - o.passed} more tried)` : "") + "."
    : "No lesson opened yet.";
}

async function showPlaygrounds() {
  const section = document.getElementById("playgrounds");
  let any = false;
  await Promise.all([...section.querySelectorAll("[data-playground]")].map(async (li) => {
    try {
      const res = await fetch(li.dataset.playground, { method: "HEAD" });
      if (res.ok) {
        li.hidden = false;
        any = true;
      }
    } catch {
      // not built yet
    }
  }));
  section.hidden = !any;
}

async function main() {
  const status = document.getElementById("lesson-status");
  const list = document.getElementById("lessons");
  const summary = document.getElementById("progress-summary");
  const message = document.getElementById("progress-message");
  let lessons = [];
  let index = [];
  let progress = loadProgress();
  const refresh = () => {
    updateLessonProgress(list, lessons, progress);
    renderSummary(summary, lessons, progress);
  };

  try {
    const res = await fetch("./lessons.json");
    if (!res.ok) throw new Error(`lessons.json: HTTP ${res.status}`);
    lessons = lessonsOf(await res.json());
    renderContents(list, lessons, progress);
    status.textContent = `${lessons.length} lesson${lessons.length === 1 ? "" : "s"}`;
    index = buildIndex(lessons);
    fetch("./search-index.json").then((r) => (r.ok ? r.json() : null)).then((data) => {
      if (data) index = buildIndex(lessons, parseSearchIndex(data));
    }).catch(() => {});
  } catch (err) {
    status.textContent = `Could not load the table of contents (${err.message}).`;
  }
  renderSummary(summary, lessons, progress);

  const input = document.getElementById("search-input");
  input.addEventListener("input", () => {
    const ids = searchLessons(index, input.value);
    const shown = new Set(ids);
    for (const li of list.children) li.hidden = !shown.has(li.dataset.lesson);
    // keep the best match first
    for (const id of ids) list.append(list.querySelector(`li[data-lesson="${CSS.escape(id)}"]`));
    for (const li of [...list.children].filter((li) => li.hidden)) list.append(li);
    status.textContent = input.value.trim()
      ? `${ids.length} of ${lessons.length} lessons match “${input.value.trim()}”`
      : `${lessons.length} lessons`;
  });

  onProgressChange((p) => {
    progress = p;
    refresh();
  });
  if ("BroadcastChannel" in self) {
    new BroadcastChannel(PROGRESS_CHANNEL).addEventListener("message", (e) => {
      progress = recordEvents([].concat(e.data));
      refresh();
    });
  }

  document.getElementById("progress-export").addEventListener("click", () => {
    const day = new Date().toISOString().slice(0, 10);
    downloadText(`rlf-progress-${day}.json`, exportProgress(progress, { studentId: getStudentId() }));
    message.textContent = "Progress exported.";
  });
  document.getElementById("progress-import").addEventListener("change", async (e) => {
    const file = e.target.files[0];
    if (!file) return;
    try {
      const { state } = parseProgress(await file.text());
      progress = mergeProgress(progress, state);
      saveProgress(progress);
      refresh();
      message.textContent = `Imported ${Object.keys(state.exercises).length} exercise records from ${file.name}.`;
    } catch (err) {
      message.textContent = `Could not import ${file.name}: ${err.message}.`;
    }
    e.target.value = "";
  });
  const dialog = document.getElementById("confirm-reset");
  document.getElementById("progress-reset").addEventListener("click", () => dialog.showModal());
  dialog.addEventListener("close", () => {
    if (dialog.returnValue !== "reset") return;
    progress = emptyProgress();
    saveProgress(progress);
    refresh();
    message.textContent = "Progress reset.";
  });

  const form = document.getElementById("student-form");
  const idInput = document.getElementById("student-id");
  idInput.value = getStudentId() || "";
  form.addEventListener("submit", (e) => {
    e.preventDefault();
    const id = normalizeStudentId(idInput.value);
    if (!id) {
      message.textContent = "A student id is letters, digits and . _ @ - (up to 64).";
      return;
    }
    setStudentId(id);
    message.textContent = `Student id saved: ${id}.`;
  });

  showPlaygrounds();
  const offline = document.getElementById("offline-status");
  if (await registerServiceWorker()) {
    const was = offlineStatus();
    offline.textContent = was && was.complete ? "Available offline." : "Saving the course for offline use…";
    makeAvailableOffline({ onProgress: (d, t) => { offline.textContent = `Saving the course for offline use… ${Math.round((100 * d) / t)}%`; } })
      .then((r) => { offline.textContent = r.ok ? "Available offline." : `Offline copy incomplete (${(r.failed || []).length} files missing); it retries on the next visit.`; })
      .catch(() => { offline.textContent = navigator.onLine ? "Offline copy not made." : "You are offline: lessons opened before work from the saved copy."; });
  }
}

if (typeof document !== "undefined") main();
