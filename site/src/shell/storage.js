// The browser-side stores of the course (localStorage and JupyterLite's IndexedDB). Thin glue.
import { applyEvent, emptyProgress, parseProgress } from "./progress-store.js";

// Must equal contentsStorageName in site/lite/jupyter-lite.json (stable across releases).
export const CONTENTS_DB = "rl-foundations";
const PROGRESS_KEY = "rlf.progress/1";
const STUDENT_KEY = "rlf.student/1";
const BASES_KEY = "rlf.bases/1";
const RESCUE_KEY = "rlf.rescue/1";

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

// Write a notebook as JupyterLite's contents manager stores it (the same record shape), for the
// rescue copy: done before the notebook app opens, so nothing else writes at the same time.
export function writeStoredNotebook(path, content, existing = null) {
  const now = new Date().toISOString();
  const record = {
    name: path.split("/").pop(), path, created: now, writable: true, mimetype: "application/x-ipynb+json",
    ...(existing || {}),
    type: "notebook", format: "json", content, last_modified: now,
    size: new TextEncoder().encode(JSON.stringify(content)).length,
  };
  // a browser that never opened a lesson (an import): make the stores as localforage does
  return changeStoredFiles((files) => files.put(record, path), { create: true });
}

// One readwrite transaction on JupyterLite's "files" store; resolves true when it committed,
// false when the store is missing or the write failed. `create` makes the stores of a browser
// that never opened a lesson; without it opening never upgrades (nor creates) the database.
function changeStoredFiles(change, { create = false } = {}) {
  return new Promise((resolve) => {
    const req = indexedDB.open(CONTENTS_DB);
    req.onupgradeneeded = () => {
      if (!create) return req.transaction.abort();
      for (const store of ["files", "counters", "checkpoints"]) {
        if (!req.result.objectStoreNames.contains(store)) req.result.createObjectStore(store);
      }
    };
    req.onerror = () => resolve(false);
    req.onsuccess = () => {
      const db = req.result;
      if (!db.objectStoreNames.contains("files")) {
        db.close();
        return resolve(false);
      }
      const tx = db.transaction("files", "readwrite");
      change(tx.objectStore("files"));
      tx.oncomplete = () => {
        db.close();
        resolve(true);
      };
      tx.onerror = tx.onabort = () => {
        db.close();
        resolve(false);
      };
    };
  });
}

// Every stored lesson notebook ({path: record}); {} when there is no store yet.
export function readStoredLessons() {
  return new Promise((resolve) => {
    if (!("indexedDB" in self)) return resolve({});
    const req = indexedDB.open(CONTENTS_DB);
    req.onupgradeneeded = () => req.transaction.abort();
    req.onerror = () => resolve({});
    req.onsuccess = () => {
      const db = req.result;
      if (!db.objectStoreNames.contains("files")) {
        db.close();
        return resolve({});
      }
      const out = {};
      const cursor = db.transaction("files", "readonly").objectStore("files").openCursor();
      cursor.onsuccess = () => {
        const c = cursor.result;
        if (!c) {
          db.close();
          return resolve(out);
        }
        const key = String(c.key);
        if (key.startsWith("lessons/") && key.endsWith(".ipynb") && c.value && c.value.content) out[key] = c.value;
        c.continue();
      };
      cursor.onerror = () => {
        db.close();
        resolve(out);
      };
    };
  });
}

export function allBases() {
  return readJson(BASES_KEY, {});
}

// The rescue copies (rescue.js): synchronous, so they are written even while the page closes.
export function getRescue(lessonId) {
  return readJson(RESCUE_KEY, {})[lessonId] || null;
}

export function setRescue(lessonId, rescue) {
  const all = readJson(RESCUE_KEY, {});
  all[lessonId] = rescue;
  try {
    writeJson(RESCUE_KEY, all);
    return true;
  } catch {
    return false; // storage full: the asynchronous save is all there is
  }
}

export function clearRescue(lessonId) {
  const all = readJson(RESCUE_KEY, {});
  if (!(lessonId in all)) return;
  delete all[lessonId];
  writeJson(RESCUE_KEY, all);
}

export function deleteStoredFile(path) {
  return changeStoredFiles((files) => files.delete(path));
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
