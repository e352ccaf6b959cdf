// Front page: the table of contents (lessons.json, written by the build), search, progress
// (export / import / reset), the student id, playground slots and offline caching.
import { lessonFacts, lessonLabel, lessonPageUrl, lessonsOf, notebookUrl } from "./lessons.js";
import { formatMegabytes } from "./offline-list.js";
import { currentOfflinePlan, makeAvailableOffline, offlineBytes, offlineStatus, registerServiceWorker, setOfflineChoice } from "./offline.js";
import { PROGRESS_CHANNEL } from "./progress-events.js";
import { emptyProgress, exportProgress, lessonSummary, mergeProgress, overallSummary, parseProgress, summaryText } from "./progress-store.js";
import { buildIndex, parseSearchIndex, searchLessons } from "./search.js";
import { hashNotebook } from "./notebook-diff.js";
import { allBases, downloadText, getStudentId, loadProgress, onProgressChange, readStoredLessons, recordEvents, saveProgress, setBase, setStudentId, writeStoredNotebook } from "./storage.js";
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
      + (o.total ? ` of ${o.total}` : "") + (o.recorded ? `, ${o.recorded} answer${o.recorded === 1 ? "" : "s"} recorded for grading` : "")
      + (o.attempted - o.passed - o.recorded > 0 ? ` (${o.attempted - o.passed - o.recorded} more tried)` : "") + "."
    : "No lesson opened yet.";
}

async function showPlaygrounds() {
  const section = document.getElementById("playgrounds");
  let any = false;
  await Promise.all([...section.querySelectorAll("[data-playground]")].map(async (li) => {
    try {
      // a GET, not a HEAD: offline, the service worker answers GETs from its copy (a HEAD hid
      // the playgrounds though they work offline)
      const res = await fetch(li.dataset.playground);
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

  document.getElementById("progress-export").addEventListener("click", async () => {
    const day = new Date().toISOString().slice(0, 10);
    const stored = await readStoredLessons();
    const notebooks = Object.fromEntries(Object.entries(stored).map(([path, rec]) => [path, rec.content]));
    downloadText(`rlf-progress-${day}.json`, exportProgress(progress, { studentId: getStudentId(), notebooks, bases: allBases() }));
    const n = Object.keys(notebooks).length;
    message.textContent = `Progress exported, with your copy of ${n} lesson${n === 1 ? "" : "s"}.`;
  });
  document.getElementById("progress-import").addEventListener("change", async (e) => {
    const file = e.target.files[0];
    if (!file) return;
    try {
      const { state, studentId, notebooks, bases } = parseProgress(await file.text());
      const said = [`Imported ${Object.keys(state.exercises).length} exercise records from ${file.name}`];
      // the work the progress describes: a lesson this browser holds no copy of takes the
      // imported one; a copy the student has here already is never overwritten
      const local = await readStoredLessons();
      const kept = [];
      let added = 0;
      for (const [path, nb] of Object.entries(notebooks)) {
        const here = local[path];
        const shipped = (lessons.find((l) => l.path === path) || {}).content_hash;
        if (here && here.content) {
          const hereHash = await hashNotebook(here.content);
          const unedited = shipped && hereHash === shipped; // opened here, never edited: take the file's
          if (hereHash === (await hashNotebook(nb))) continue;
          if (!unedited) {
            kept.push(path.replace(/^lessons\/|\.ipynb$/g, ""));
            continue;
          }
        }
        if (await writeStoredNotebook(path, nb, here || null)) {
          added += 1;
          const id = path.replace(/^lessons\/|\.ipynb$/g, "");
          if (bases[id]) setBase(id, bases[id]);
        }
      }
      if (added) said.push(`your copy of ${added} lesson${added === 1 ? "" : "s"}`);
      if (studentId && !getStudentId()) {
        setStudentId(studentId);
        idInput.value = studentId;
        document.getElementById("student-current").textContent = studentId;
        said.push(`student id ${studentId}`);
      } else if (studentId && studentId !== getStudentId()) {
        said.push(`(the file's student id ${studentId} differs from this browser's ${getStudentId()}; this browser's is kept)`);
      }
      progress = mergeProgress(progress, state);
      saveProgress(progress);
      refresh();
      message.textContent = said.join(", ") + "."
        + (kept.length ? ` Kept this browser's own, different copy of ${kept.join(", ")} (the file's copy was not applied).` : "");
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
  const shownId = () => {
    document.getElementById("student-current").textContent = getStudentId() || "not set yet";
  };
  shownId();
  form.addEventListener("submit", (e) => {
    e.preventDefault();
    const id = normalizeStudentId(idInput.value);
    if (!id) {
      message.textContent = "A student id is letters, digits and . _ @ - (up to 64).";
      return;
    }
    setStudentId(id);
    shownId();
    message.textContent = `Student id saved: ${id}.`;
  });

  showPlaygrounds();
  const offline = document.getElementById("offline-status");
  if (await registerServiceWorker()) offerOfflineCopy(offline);
}

// The offline copy: its size said up front; started by itself on an ordinary connection
// (with "Not now" to stop it), only on request with data saver on or on mobile data.
async function offerOfflineCopy(status) {
  const actions = document.createElement("p");
  actions.className = "offline-actions";
  status.after(actions);
  const size = formatMegabytes(await offlineBytes());
  const sized = size ? ` (${size})` : "";
  const button = (text, onClick) => {
    const b = document.createElement("button");
    b.type = "button";
    b.textContent = text;
    b.addEventListener("click", onClick);
    return b;
  };
  let stop = false;
  const start = () => {
    stop = false;
    status.textContent = `Saving the course for offline use${sized}…`;
    actions.replaceChildren(button("Not now", () => {
      stop = true;
      setOfflineChoice("no");
    }));
    makeAvailableOffline({
      cancelled: () => stop,
      onProgress: (d, t) => { status.textContent = `Saving the course for offline use${sized}… ${Math.round((100 * d) / t)}%`; },
    })
      .then((r) => {
        if (r.cancelled) return offer("Offline copy stopped; what was saved is kept.");
        actions.replaceChildren();
        status.textContent = r.ok ? "Available offline." : `Offline copy incomplete (${(r.failed || []).length} files missing); it retries on the next visit.`;
      })
      .catch(() => {
        actions.replaceChildren();
        status.textContent = navigator.onLine ? "Offline copy not made." : "You are offline: lessons opened before work from the saved copy.";
      });
  };
  const offer = (text) => {
    status.textContent = text;
    actions.replaceChildren(button(`Save the course for offline use${sized}`, () => {
      setOfflineChoice("yes");
      start();
    }));
  };
  const was = offlineStatus();
  const plan = currentOfflinePlan();
  if (plan === "auto") return start();
  if (plan === "declined") return offer(`Not saved for offline use${was && was.complete ? " (an older copy is kept)" : ""}.`);
  offer(`You seem to be on mobile data or saving data: the offline copy${sized} waits until you ask for it.`);
}

if (typeof document !== "undefined") main();
