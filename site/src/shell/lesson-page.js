// The lesson view: JupyterLite's notebook app in an iframe (same origin, so its
// window.jupyterapp is ours to drive), with previous / next / contents, a Stop control,
// one-click submission download, progress capture and the "your copy vs the course" panel.
import { findLesson, lessonFacts, lessonLabel, lessonPageUrl, lessonsOf, neighbours, notebookUrl, shippedNotebookUrl } from "./lessons.js";
import { compareNotebooks, hashNotebook, lessonState, lineDiff, summarizeChanges } from "./notebook-diff.js";
import { currentOfflinePlan, makeAvailableOffline, registerServiceWorker } from "./offline.js";
import { PROGRESS_CHANNEL, eventsFromIopub, eventsText } from "./progress-events.js";
import { EVENT_SCHEMA } from "./progress-store.js";
import { RESTART_MESSAGE, STOP_FILE, STOP_GRACE_MS, STOP_TITLE, stopRequestText } from "./stop-protocol.js";
import { applyRescue, rescueOf } from "./rescue.js";
import { startTextFirst } from "./lesson-loading.js";
import { clearRescue, deleteStoredFile, downloadText, getBase, getRescue, getStudentId, readJson, readStoredFile, recordEvents, setBase, setRescue, setStudentId, writeJson, writeStoredNotebook } from "./storage.js";
import { idInSource, identityCellIndex, normalizeStudentId, reconcileIds, submissionFileName, submissionNotebook, withStudentId, withoutFilledId } from "./submission.js";

const $ = (id) => document.getElementById(id);
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

const page = {
  lesson: null,
  shipped: null, // the notebook the course ships now
  shippedHash: null,
  frame: $("lesson-frame"),
  stopping: false,
  connected: null, // the sessionContext whose iopub we listen to
  lastStatus: "",
  // exposed to the tests and to the lead's benchmarks (no global otherwise)
  timings: { t0: performance.now() },
};

const app = () => page.frame.contentWindow && page.frame.contentWindow.jupyterapp;
const panel = () => {
  const a = app();
  const w = a && a.shell && a.shell.currentWidget;
  return w && w.sessionContext && w.context ? w : null;
};
const kernelStatus = () => {
  const p = panel();
  const k = p && p.sessionContext.session && p.sessionContext.session.kernel;
  return k ? k.status : "starting";
};

function say(text) {
  $("lesson-message").textContent = text;
}

function alertText(text) {
  const el = $("lesson-alert");
  el.textContent = text;
  el.hidden = !text;
}

function setNav(el, lesson) {
  if (!lesson) return;
  el.hidden = false;
  el.href = lessonPageUrl(lesson.id);
  el.querySelector("span").textContent = `${el.id === "nav-prev" ? "Previous" : "Next"}: ${lessonLabel(lesson)}`;
}

// ── the student's copy vs the course ──────────────────────────────────────────
async function liveNotebook() {
  const p = panel();
  if (p) {
    await p.context.ready;
    return p.context.model.toJSON();
  }
  const stored = await readStoredFile(page.lesson.path);
  return stored && stored.content ? stored.content : page.shipped;
}

// The panel about an edited copy is shown once per lesson (then the "Edited" badge opens
// it); a course update the student has not answered shows it every time.
const PANEL_SEEN_KEY = "rlf.copy-panel/1";

function showBadge(state, atOpen = false) {
  const badge = $("lesson-badge");
  const panelEl = $("update-panel");
  const text = {
    modified: ["Edited", "You have edited this lesson. Your version is kept; you can compare it with the course's or reset it."],
    "update-available": ["Update available", "The course has a newer version of this lesson, and you have edited yours. Your version is kept until you choose."],
  }[state];
  badge.hidden = !text;
  if (!text) {
    panelEl.hidden = true;
    return;
  }
  badge.textContent = text[0];
  badge.dataset.state = state;
  $("update-text").textContent = text[1];
  $("update-keep").hidden = state !== "update-available";
  const seen = readJson(PANEL_SEEN_KEY, {});
  if (atOpen && (state === "update-available" || !seen[page.lesson.id])) {
    panelEl.hidden = false;
    writeJson(PANEL_SEEN_KEY, { ...seen, [page.lesson.id]: true });
  } else if (atOpen) {
    panelEl.hidden = true; // the badge opens it
  } // while the student works, the panel stays as it is (no jump under the cursor)
  if (!badge.dataset.toggles) {
    badge.dataset.toggles = "1";
    badge.setAttribute("role", "button");
    badge.tabIndex = 0;
    badge.setAttribute("aria-controls", "update-panel");
    const toggle = () => {
      panelEl.hidden = !panelEl.hidden;
      badge.setAttribute("aria-expanded", String(!panelEl.hidden));
    };
    badge.addEventListener("click", toggle);
    badge.addEventListener("keydown", (e) => {
      if (e.key === "Enter" || e.key === " ") {
        e.preventDefault();
        toggle();
      }
    });
  }
  badge.setAttribute("aria-expanded", String(!panelEl.hidden));
  badge.title = panelEl.hidden ? "Show the choices for your copy" : "";
}

async function checkCopy({ beforeOpen = false } = {}) {
  const { lesson } = page;
  let stored = null;
  let storedHash = null;
  if (beforeOpen) {
    const file = await readStoredFile(lesson.path);
    stored = file && file.content;
  } else {
    stored = await liveNotebook();
  }
  // the student id the page filled in is not an edit
  if (stored) storedHash = await hashNotebook(page.shipped ? withoutFilledId(stored, page.shipped) : stored);
  const base = getBase(lesson.id) || (stored && stored.metadata && stored.metadata.rlf && stored.metadata.rlf.content_hash) || null;
  const state = lessonState({ shipped: page.shippedHash, stored: storedHash, base });
  if (state === "pristine") setBase(lesson.id, page.shippedHash);
  if (state === "stale-unedited" && beforeOpen) {
    await deleteStoredFile(lesson.path); // never edited: take the course's new version
    setBase(lesson.id, page.shippedHash);
    say("This lesson was updated by the course since you last opened it.");
  }
  showBadge(state, beforeOpen);
  return state;
}

async function renderDiff() {
  const box = $("diff");
  const rows = compareNotebooks(page.shipped, withoutFilledId(await liveNotebook(), page.shipped)).filter((r) => r.status !== "same");
  box.replaceChildren();
  const c = summarizeChanges(rows);
  const head = document.createElement("p");
  head.textContent = rows.length
    ? `${c.modified} cell${c.modified === 1 ? "" : "s"} changed, ${c.added} added, ${c.removed} removed. Lines marked − are the course's, + are yours.`
    : "No differences in the cells' text (only outputs differ).";
  box.append(head);
  for (const row of rows) {
    const item = document.createElement("section");
    item.className = `diff-cell diff-${row.status}`;
    const h = document.createElement("h3");
    const where = row.studentIndex !== null ? `Cell ${row.studentIndex + 1}` : `Course cell ${row.originalIndex + 1}`;
    h.textContent = `${where} (${(row.student || row.original).cell_type}): ${{ modified: "changed", added: "added by you", removed: "removed by you" }[row.status]}`;
    item.append(h);
    const pre = document.createElement("pre");
    const lines = lineDiff(row.original ? row.original.source : "", row.student ? row.student.source : "");
    for (const l of lines) {
      const span = document.createElement("span");
      span.className = l.op === "+" ? "add" : l.op === "-" ? "del" : "ctx";
      span.textContent = `${l.op === " " ? " " : l.op === "-" ? "−" : "+"} ${l.text}\n`;
      pre.append(span);
    }
    item.append(pre);
    if (row.status !== "added") {
      const btn = document.createElement("button");
      btn.type = "button";
      btn.textContent = row.status === "removed" ? "Restore this cell" : "Reset this cell to the course's";
      btn.addEventListener("click", () => resetCell(row));
      item.append(btn);
    }
    box.append(item);
  }
}

// A save the page needs now (download, reset), in line with the autosave below: one save at a
// time. JupyterLab's save compares the file's time on disk with the time it last read or wrote;
// a save started while another is still writing sees the first one's newer time and asks "File
// Changed ... overwrite or revert?", and the download waited behind that dialog for ever
// (shell-identity.spec, once in a few loaded runs: the download came straight after the page had
// filled in the student id, whose autosave was still in flight).
async function saveLive() {
  const p = panel();
  clearTimeout(saver.timer);
  saver.firstPending = null;
  while (saver.saving) await saver.saving; // the autosave's promise never rejects
  const run = p.context.save();
  saver.saving = run.catch(() => {});
  try {
    await run;
  } finally {
    saver.saving = null;
    if (saver.again) {
      saver.again = false;
      scheduleSave(); // a change that came while this save ran
    }
  }
}

async function resetCell(row) {
  const p = panel();
  if (!p) return say("The notebook is still loading; try again in a moment.");
  const model = p.content.model;
  const source = [].concat(row.original.source).join("");
  if (row.status === "removed") {
    const cell = { cell_type: row.original.cell_type, source, metadata: row.original.metadata || {} };
    if (row.original.cell_type === "code") Object.assign(cell, { outputs: [], execution_count: null });
    model.sharedModel.insertCell(Math.min(row.originalIndex, model.cells.length), cell);
  } else {
    for (let i = 0; i < model.cells.length; i++) {
      const cell = model.cells.get(i);
      if (i === row.studentIndex) cell.sharedModel.setSource(source);
    }
  }
  syncIdentity(p); // a reset set_student cell gets the course's id again
  await saveLive();
  say(row.status === "removed" ? "Cell restored." : "Cell reset to the course's version.");
  await afterChange();
}

async function resetLesson() {
  const p = panel();
  if (!p) return say("The notebook is still loading; try again in a moment.");
  p.context.model.fromJSON(page.shipped);
  syncIdentity(p);
  await saveLive();
  setBase(page.lesson.id, page.shippedHash);
  say("The lesson was reset to the course's version.");
  await afterChange();
}

async function afterChange() {
  const state = await checkCopy();
  if (!$("diff").hidden && state !== "pristine") await renderDiff();
  if (state === "pristine") {
    $("diff").hidden = true;
    $("update-diff").setAttribute("aria-expanded", "false");
  }
}

// ── saving continuously ───────────────────────────────────────────────────────
// Every change is saved (JupyterLite's contents manager, IndexedDB) SAVE_DEBOUNCE_MS after
// the last keystroke; when the page is hidden or closed, the text of every cell is also kept
// synchronously in localStorage (the rescue copy), in case that asynchronous save cannot
// finish, and laid over the stored copy at the next open. No "Leave site?" prompt: the
// notebook app's own one is disabled in lite/jupyter-lite.json.
export const SAVE_DEBOUNCE_MS = 600;
const saver = { timer: null, saving: null, again: false, panel: null, firstPending: null };

// Outputs that stream (a training's live chart) change the notebook many times a second and
// would postpone the debounced save for ever: a change waits at most SAVE_MAX_WAIT_MS.
const SAVE_MAX_WAIT_MS = 3000;

function scheduleSave() {
  clearTimeout(saver.timer);
  saver.firstPending ??= performance.now();
  const waited = performance.now() - saver.firstPending;
  saver.timer = setTimeout(saveNow, Math.max(0, Math.min(SAVE_DEBOUNCE_MS, SAVE_MAX_WAIT_MS - waited)));
}

async function saveNow() {
  clearTimeout(saver.timer);
  saver.firstPending = null;
  const p = saver.panel;
  if (!p || !p.context.isReady) return;
  if (saver.saving) {
    saver.again = true;
    return saver.saving;
  }
  if (!p.context.model.dirty) return;
  saver.saving = p.context.save().catch((err) => say(`Could not save your work (${err.message}); it is kept in this page until it can.`));
  try {
    await saver.saving;
  } finally {
    saver.saving = null;
  }
  if (saver.again) {
    saver.again = false;
    await saveNow();
  } else if (!p.context.model.dirty) {
    clearRescue(page.lesson.id);
  }
}

function keepRescue() {
  const p = saver.panel;
  if (!p || !p.context.isReady || (!p.context.model.dirty && !saver.saving)) return;
  setRescue(page.lesson.id, rescueOf(p.context.model.toJSON()));
  saveNow();
}

function watchSaving(p) {
  saver.panel = p;
  p.context.ready.then(() => {
    p.context.model.contentChanged.connect(scheduleSave);
    p.context.model.stateChanged.connect((_, change) => {
      if (change.name === "dirty" && change.newValue) scheduleSave();
    });
  }).catch(() => {});
}

// A rescue copy left by a page that closed before its save finished: put it in the store
// before the notebook app opens the lesson.
async function restoreRescue() {
  const rescue = getRescue(page.lesson.id);
  if (!rescue) return false;
  const stored = await readStoredFile(page.lesson.path);
  const base = (stored && stored.content) || page.shipped;
  if (!base) return false; // keep the rescue copy for a later open
  const merged = applyRescue(base, rescue);
  if (merged && !(await writeStoredNotebook(page.lesson.path, merged, stored))) return false;
  clearRescue(page.lesson.id);
  if (merged) say("Your last edits were restored.");
  return Boolean(merged);
}

// ── Stop ──────────────────────────────────────────────────────────────────────
async function writeStopFlag(text) {
  const a = app();
  if (!a) return false;
  await a.serviceManager.contents.save(STOP_FILE, { type: "file", format: "text", content: text });
  return true;
}

async function stop() {
  const p = panel();
  if (!p || page.stopping) return;
  if (kernelStatus() !== "busy") {
    say("Nothing is running.");
    return;
  }
  page.stopping = true;
  alertText("");
  const t0 = performance.now();
  say("Stopping…");
  try {
    await writeStopFlag(stopRequestText(crypto.randomUUID()));
    while (performance.now() - t0 < STOP_GRACE_MS && kernelStatus() === "busy") await sleep(50);
    if (kernelStatus() !== "busy") {
      page.timings.lastStop = { cooperative: true, ms: performance.now() - t0 };
      say(`Stopped (${((performance.now() - t0) / 1000).toFixed(1)} s).`);
    } else {
      say("The cell did not stop by itself: restarting Python…");
      await p.sessionContext.restartKernel();
      page.timings.lastStop = { cooperative: false, ms: performance.now() - t0 };
      say(""); // "restarting Python…" is over: the alert says what happened
      alertText(RESTART_MESSAGE);
    }
  } finally {
    await writeStopFlag("").catch(() => {});
    page.stopping = false;
  }
}

// ── submission, and the one student id ────────────────────────────────────────
// The id is entered once per course (front page, or the first download) and the page writes it
// into the notebook's set_student cell, so the notebook, the download and the grader use the
// same one (helpers and rules: submission.js).
function identityCell(p) {
  const model = p.content.model;
  const light = []; // type and metadata only: toJSON() would copy every output of the lesson
  for (let i = 0; i < model.cells.length; i++) {
    const c = model.cells.get(i);
    light.push({ cell_type: c.type, metadata: c.sharedModel.getMetadata() });
  }
  const i = identityCellIndex(light);
  return i < 0 ? null : model.cells.get(i);
}

function fillIdentity(cell, id) {
  const src = cell.sharedModel.getSource();
  const next = withStudentId(src, id);
  if (next !== src) cell.sharedModel.setSource(next);
  return next !== src;
}

// When a notebook opens: write the course's id into a blank set_student cell, or take the
// notebook's id as the course's when the course has none; a disagreement is shown (the
// download then asks which id is right).
function syncIdentity(p) {
  const cell = identityCell(p);
  if (!cell) return;
  const inNb = idInSource(cell.sharedModel.getSource());
  const r = reconcileIds(getStudentId(), inNb);
  if (r.fillCell && fillIdentity(cell, r.id)) say(`Your student id ${r.id} is filled in (set_student cell).`);
  else if (r.keepCourse) setStudentId(r.id);
  else if (r.conflict) alertText(`This notebook is set up for student ${inNb}, but your course id is ${getStudentId()}. Download submission will ask which one is yours.`);
}

let defaultDialogNote = null; // lesson.html's own text, kept for the plain question

function askStudentId(note = null, value = getStudentId() || "") {
  const dialog = $("student-dialog");
  const input = $("student-dialog-id");
  const box = $("student-dialog-note");
  defaultDialogNote ??= box.textContent;
  box.textContent = note ?? defaultDialogNote;
  input.value = value;
  return new Promise((resolve) => {
    dialog.addEventListener("close", () => {
      resolve(dialog.returnValue === "ok" ? normalizeStudentId(input.value) : null);
    }, { once: true });
    dialog.showModal();
  });
}

async function downloadSubmission() {
  const p = panel();
  if (!p) return say("The notebook is still loading; try again in a moment.");
  await p.context.ready;
  const cell = identityCell(p);
  const inNb = cell ? idInSource(cell.sharedModel.getSource()) : null;
  const r = reconcileIds(getStudentId(), inNb);
  let studentId = r.id;
  if (r.conflict) {
    studentId = await askStudentId(`This notebook's set_student cell says ${inNb}, but your course id is ${getStudentId()}. `
      + "Which id did your instructor give you? It becomes the course's id and goes into the notebook and the submission.", inNb);
  } else if (!studentId) {
    studentId = await askStudentId();
  }
  if (!studentId) return say("No submission without a student id.");
  setStudentId(studentId);
  const rewritten = cell ? fillIdentity(cell, studentId) : false;
  alertText("");
  await saveLive().catch(() => {});
  const nb = submissionNotebook(p.context.model.toJSON(), { studentId, lessonId: page.lesson.id, contentHash: page.shippedHash });
  const name = submissionFileName(page.lesson.id, studentId);
  downloadText(name, JSON.stringify(nb, null, 1) + "\n", "application/x-ipynb+json");
  say(rewritten
    ? `Downloaded ${name}. Your id ${studentId} is now in the set_student cell: run the notebook again from the top, so that personalised exercises use it, and download again.`
    : `Downloaded ${name}: hand this file in.`);
}

// ── watching the notebook ─────────────────────────────────────────────────────
const STATUS_TEXT = { idle: "Python: ready", busy: "Python: running…", starting: "Python: starting…",
  restarting: "Python: restarting…", autorestarting: "Python: restarting…", dead: "Python: stopped", unknown: "Python: starting…" };

function watch() {
  const p = panel();
  if (p && page.connected !== p.sessionContext) {
    page.connected = p.sessionContext;
    p.sessionContext.iopubMessage.connect((_, msg) => {
      const events = eventsFromIopub(msg, page.lesson.id);
      if (events.length) {
        recordEvents(events);
        say(eventsText(events));
      }
    });
    watchSaving(p);
    p.context.saveState.connect((_, s) => {
      if (s === "completed") checkCopy().catch(() => {});
    });
    p.context.ready.then(() => writeStopFlag("")).catch(() => {});
    p.context.ready.then(() => syncIdentity(p)).catch(() => {});
  }
  const status = kernelStatus();
  if (status !== page.lastStatus) {
    if (status === "idle" && !page.timings.kernelIdle) {
      page.timings.kernelIdle = performance.now() - page.timings.t0;
      // the lesson is up: keep the rest of the course (~35 MB) for offline use, but not while
      // the student's first cell (usually `import numpy`) needs the network and the CPU
      page.offlineTimer = setTimeout(startOfflineCopy, OFFLINE_DELAY_MS);
    } else if (status === "idle" && page.lastStatus === "busy") {
      startOfflineCopy(); // the first execution is done
    }
    page.lastStatus = status;
    $("kernel-status").textContent = STATUS_TEXT[status] || `Python: ${status}`;
    $("kernel-status").dataset.status = status;
  }
}

// After the kernel is first idle, the offline copy waits for the first execution or this long.
const OFFLINE_DELAY_MS = 8000;

function startOfflineCopy() {
  clearTimeout(page.offlineTimer);
  if (currentOfflinePlan() !== "auto") return; // declined, or mobile data: the front page asks
  if (!page.offline) page.offline = makeAvailableOffline().catch((err) => ({ ok: false, error: String(err) }));
}

async function main() {
  const id = new URLSearchParams(location.search).get("id") || "";
  // progress from pages that are not notebooks (playgrounds) or from JavaScript outputs
  if ("BroadcastChannel" in self) {
    new BroadcastChannel(PROGRESS_CHANNEL).addEventListener("message", (e) => recordEvents([].concat(e.data)));
  }
  const swReady = registerServiceWorker();
  let lessons;
  try {
    const res = await fetch("./lessons.json");
    lessons = lessonsOf(await res.json());
  } catch (err) {
    $("lesson-title").textContent = "The course's lesson list could not be loaded";
    say(err.message);
    return;
  }
  const lesson = findLesson(lessons, id);
  if (!lesson) {
    $("lesson-title").textContent = "No such lesson";
    say(`There is no lesson “${id}”. Choose one from the contents.`);
    return;
  }
  page.lesson = lesson;
  document.title = `${lessonLabel(lesson)} — RL Foundations`;
  $("lesson-title").textContent = lessonLabel(lesson);
  $("lesson-facts").textContent = lessonFacts(lesson);
  page.frame.title = `Lesson notebook: ${lesson.title}`;
  const { prev, next } = neighbours(lessons, id);
  setNav($("nav-prev"), prev);
  setNav($("nav-next"), next);
  // keyboard: Alt+Shift+←/→ previous/next lesson (the links are in the tab order too).
  // Bound as soon as the links are shown, not after the notebook's fetches: a key
  // pressed while those are in flight must not be lost.
  addEventListener("keydown", (e) => {
    if (!e.altKey || !e.shiftKey) return;
    const link = e.key === "ArrowLeft" ? $("nav-prev") : e.key === "ArrowRight" ? $("nav-next") : null;
    if (link && !link.hidden) location.href = link.href;
  });
  recordEvents([{ schema: EVENT_SCHEMA, type: "visit", lesson: lesson.id }]);

  addEventListener("pagehide", keepRescue);
  document.addEventListener("visibilitychange", () => {
    if (document.visibilityState === "hidden") keepRescue();
  });
  try {
    const res = await fetch(shippedNotebookUrl(lesson), { cache: "no-cache" });
    page.shipped = await res.json();
    page.shippedHash = await hashNotebook(page.shipped);
    await restoreRescue().catch(() => false);
    await checkCopy({ beforeOpen: true });
  } catch (err) {
    say(`Could not compare with the course's version (${err.message}).`);
  }
  // text first: the student's copy (or the course's) to read while the notebook app loads
  try {
    const stored = await readStoredFile(lesson.path).catch(() => null);
    const text = (stored && stored.content) || page.shipped;
    if (text) startTextFirst({ notebook: text, frame: page.frame, status: $("kernel-status") });
  } catch (err) {
    console.warn("rlf: no reading copy", err); // the notebook still opens as before
  }
  await swReady; // the lesson's pages must be controlled by our worker (offline, DriveFS)
  page.frame.src = notebookUrl(lesson);
  setInterval(watch, 250);

  $("stop").title = STOP_TITLE;
  $("stop").addEventListener("click", stop);
  $("download").addEventListener("click", downloadSubmission);
  $("update-keep").addEventListener("click", () => {
    setBase(lesson.id, page.shippedHash);
    checkCopy().then(() => say("Keeping your version."));
  });
  $("update-diff").addEventListener("click", async () => {
    const box = $("diff");
    const open = box.hidden;
    if (open) await renderDiff();
    box.hidden = !open;
    $("update-diff").setAttribute("aria-expanded", String(open));
  });
  const confirm = $("confirm-lesson-reset");
  $("update-reset").addEventListener("click", () => confirm.showModal());
  confirm.addEventListener("close", () => {
    if (confirm.returnValue === "reset") resetLesson();
  });
}

// Tests and benchmarks read timings here (performance marks would do too).
export function lessonPageState() {
  return { lesson: page.lesson && page.lesson.id, status: kernelStatus(), timings: page.timings };
}

if (typeof document !== "undefined") main();
