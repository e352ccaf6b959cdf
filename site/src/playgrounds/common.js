// Shared page glue for the playgrounds: the Python worker, the live status region, run
// buttons. The RL numbers all come from rlf.playground (Python, in the worker).
import { createClient } from "./rpc.js";
import "./playground.css";

export function startPython() {
  const worker = new Worker(new URL("./py-worker.js", import.meta.url), { type: "module" });
  const client = createClient(worker);
  globalThis.__rlfPlayground = client; // for tests and the curious: stats, call()
  const status = document.getElementById("py-status");
  client.ready.then(
    (stats) => {
      document.body.dataset.pythonReady = "true";
      document.body.dataset.workerReadyMs = String(stats.readyMs);
      if (status) status.textContent = `Python ready in ${(stats.readyMs / 1000).toFixed(1)} s (Pyodide ${stats.versions?.pyodide}, rlf ${stats.versions?.rlf}).`;
    },
    (err) => {
      document.body.dataset.pythonReady = "error";
      if (status) status.textContent = `Python could not start: ${err.message}`;
    },
  );
  return client;
}

// One polite live region per page: run status ("Running…", "Paused after 12 sweeps").
export function announcer() {
  const el = document.getElementById("live");
  return (msg) => {
    el.textContent = msg;
  };
}

export function numberFrom(id, fallback) {
  const el = document.getElementById(id);
  const v = Number(el?.value);
  return el && el.value !== "" && Number.isFinite(v) ? v : fallback;
}

// Enable/disable every control listed (while Python is starting or a run owns the state).
export function setDisabled(ids, disabled) {
  for (const id of ids) {
    const el = document.getElementById(id);
    if (el) el.disabled = disabled;
  }
}

// A Run/Pause toggle button bound to a runner.
export function bindRunButton(button, runner, { runLabel, pauseLabel }) {
  const sync = () => {
    button.textContent = runner.running ? pauseLabel : runLabel;
    button.setAttribute("aria-pressed", runner.running ? "true" : "false");
  };
  button.addEventListener("click", () => {
    if (runner.running) runner.pause();
    else runner.start();
    sync();
  });
  sync();
  return sync;
}

export function fmt(x, digits = 3) {
  if (x === null || x === undefined || !Number.isFinite(x)) return "n/a";
  const s = x.toFixed(digits).replace(/\.?0+$/, "");
  return s === "-0" || s === "" ? "0" : s;
}

// Serialise every call that changes a page's Python session (runs, edits, resets): each waits for
// the one before, and a failure does not block the next.
export function serialiser() {
  let busy = Promise.resolve();
  return (fn) => {
    const next = busy.then(fn, fn);
    busy = next.catch(() => {});
    return next;
  };
}

// Errors go to the page's live region (announced) and the console.
export function reporter(say) {
  return (err) => {
    say(`Error: ${err.message}`);
    console.error(err);
  };
}
