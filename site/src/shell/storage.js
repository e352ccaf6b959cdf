// The browser-side stores of the course (localStorage and JupyterLite's IndexedDB). Thin glue.
import { applyEvent, emptyProgress, parseProgress } from "./progress-store.js";

// Must equal contentsStorageName in site/lite/jupyter-lite.json (stable across releases).
export const CONTENTS_DB = "rl-foundations";
const PROGRESS_KEY = "rlf.progress/1";
const STUDENT_KEY = "rlf.student/1";
const BASES_KEY = "rlf.bases/1";

export function readJson(key, fallback) {
  try {
    const v = localStorage.getItem(key);
    return v === null ? fallback : JSON.parse(v);
  } catch {
    return fallback;
  }
}

export function writeJson(key, value) {
  localStorage.setItem(key, JSON.stringify(value));
}

export function loadProgress() {
  const raw = localStorage.getItem(PROGRESS_KEY);
  if (!raw) return emptyProgress();
  try {
    return { ...parseProgress(raw).state, seen: JSON.parse(raw).seen || [] };
  } catch {
    return emptyProgress();
  }
}

export function saveProgress(state) {
  localStorage.setItem(PROGRESS_KEY, JSON.stringify(state));
}

export function recordEvents(events) {
  let state = loadProgress();
  for (const e of events) state = applyEvent(state, e);
  saveProgress(state);
  return state;
}

export function onProgressChange(fn) {
  addEventListener("storage", (e) => {
    if (e.key === PROGRESS_KEY) fn(loadProgress());
  });
}

export function getStudentId() {
  return localStorage.getItem(STUDENT_KEY);
}

export function setStudentId(id) {
  localStorage.setItem(STUDENT_KEY, id);
}

// The shipped version (content hash) each stored lesson copy started from.
export function getBase(lessonId) {
  return readJson(BASES_KEY, {})[lessonId] || null;
}

export function setBase(lessonId, hash) {
  const all = readJson(BASES_KEY, {});
  all[lessonId] = hash;
  writeJson(BASES_KEY, all);
}

// JupyterLite's stored copy of a file (localforage over IndexedDB: database CONTENTS_DB,
// store "files", key = path), or null. Never creates the database.
export function readStoredFile(path) {
  return new Promise((resolve) => {
    if (!("indexedDB" in self)) return resolve(null);
    const req = indexedDB.open(CONTENTS_DB);
    req.onupgradeneeded = () => req.transaction.abort(); // no database yet: leave it to JupyterLite
    req.onerror = () => resolve(null);
    req.onsuccess = () => {
      const db = req.result;
      if (!db.objectStoreNames.contains("files")) {
        db.close();
        return resolve(null);
      }
      const get = db.transaction("files", "readonly").objectStore("files").get(path);
      get.onsuccess = () => {
        db.close();
        resolve(get.result ?? null);
      };
      get.onerror = () => {
        db.close();
        resolve(null);
      };
    };
  });
}

export function deleteStoredFile(path) {
  return new Promise((resolve) => {
    const req = indexedDB.open(CONTENTS_DB);
    req.onupgradeneeded = () => req.transaction.abort();
    req.onerror = () => resolve(false);
    req.onsuccess = () => {
      const db = req.result;
      if (!db.objectStoreNames.contains("files")) {
        db.close();
        return resolve(false);
      }
      const tx = db.transaction("files", "readwrite");
      tx.objectStore("files").delete(path);
      tx.oncomplete = () => {
        db.close();
        resolve(true);
      };
      tx.onerror = () => {
        db.close();
        resolve(false);
      };
    };
  });
}

export function downloadText(filename, text, type = "application/json") {
  const url = URL.createObjectURL(new Blob([text], { type }));
  const a = document.createElement("a");
  a.href = url;
  a.download = filename;
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 1000);
}
