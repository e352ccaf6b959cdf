// The cooperative stop flag ("rlf.stop/1"), shared by the lesson page and py/rlf/runtime.py.
//
// The flag is the file `.rlf-stop` at the root of JupyterLite's drive (the Pyodide worker sees
// it as /drive/.rlf-stop, read synchronously through DriveFS and the service worker). Its
// content is empty (no stop requested) or one JSON object {"schema":"rlf.stop/1","token":...}.
// A new token is a new request; Python's clear_stop() acknowledges the current token. The file
// is only ever rewritten, never deleted: DriveFS caches a file's node, and reading a deleted
// file through the service worker would never answer.

export const STOP_SCHEMA = "rlf.stop/1";
export const STOP_FILE = ".rlf-stop";
// How long a cooperative stop may take before the kernel is restarted (runtime.py checks at
// most every 0.25 s, each check ~15 ms). Typically under a second; on a busy machine (a modest
// laptop, a loaded CI runner) it took 4.5-5.9 s, and a restart there would have thrown away a
// training that was about to stop by itself, so the page waits longer before it restarts.
export const STOP_GRACE_MS = 8000;

// The Stop button's tooltip, from the same constant the page waits (lesson.html's static title
// says the same; the page sets this one when it starts).
export const STOP_TITLE = `Stop the running cell (restarts Python if it does not stop within ${STOP_GRACE_MS / 1000} s)`;

export function stopRequestText(token, now = Date.now()) {
  return JSON.stringify({ schema: STOP_SCHEMA, token, requested: now });
}

export function parseStopText(text) {
  if (!text || !String(text).trim()) return null;
  try {
    const v = JSON.parse(text);
    return v && v.schema === STOP_SCHEMA && typeof v.token === "string" ? v : null;
  } catch {
    return null;
  }
}

export const RESTART_MESSAGE = "The running cell did not stop by itself, so Python was restarted. "
  + "Lost: every variable, import and trained model in memory. Kept: your code and the outputs on the page. "
  + "Run the cells again from the top (Run → Run All Cells) before continuing.";
