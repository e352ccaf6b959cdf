// The first seconds of a lesson on a slow link: the lesson's text at once (a reading copy drawn
// from the .ipynb the page has already fetched, lesson-text.js), over the notebook app while it
// loads, and a line under the header that says what is loading and how much is left (Python's
// start files, counted by the service worker as they arrive, site/sw.js "rlf-load/1"). The
// reading copy gives way to the real notebook as soon as the app has drawn its cells (at the
// paragraph the student had scrolled to); the line goes once Python is ready.
//
// Pure parts (tested in tests/js/shell-lesson-text.test.js): pythonStartFiles, loadingLine.
import { lessonTextSpec, showLessonText } from "./lesson-text.js";
import "./lesson-text.css";

// What the kernel's worker downloads before Python is up: the runtime, and the start packages
// of lite/jupyter-lite.json with their dependencies in the lock.
const CORE = ["pyodide.asm.wasm", "pyodide.asm.js", "python_stdlib.zip", "pyodide-lock.json"];
const KERNEL = "@jupyterlite/pyodide-kernel-extension:kernel";

export function pythonStartFiles(lock, liteConfig) {
  const packages = (lock && lock.packages) || {};
  const data = (liteConfig && liteConfig["jupyter-config-data"]) || {};
  const start = (((data.litePluginSettings || {})[KERNEL] || {}).loadPyodideOptions || {}).packages || [];
  const key = (name) => String(name).toLowerCase().replace(/[-_.]+/g, "-");
  const byKey = new Map(Object.entries(packages).map(([k, v]) => [key(k), v]));
  const seen = new Set();
  const stack = start.map(key);
  while (stack.length) {
    const k = stack.pop();
    if (seen.has(k) || !byKey.has(k)) continue;
    seen.add(k);
    stack.push(...(byKey.get(k).depends || []).map(key));
  }
  return [...CORE, ...[...seen].map((k) => byKey.get(k).file_name)];
}

const mb = (bytes) => (bytes / 1e6).toFixed(1);
const niceName = (file) => (/\.(whl|zip)$/.test(file) && file !== "python_stdlib.zip"
  ? file.split("-")[0] : { "pyodide.asm.wasm": "the Python runtime", "python_stdlib.zip": "the standard library" }[file] || file);

// The loading line: { text, fraction }. `files`: [{ name, size, arrived, done }] for Python's
// start files; `appBytes`: what else has arrived (the notebook app's scripts); `notebookShown`:
// the notebook app has drawn the lesson; `rate`: bytes/s over the link so far (all files).
export function loadingLine({ files, appBytes = 0, notebookShown, rate }) {
  const total = files.reduce((s, f) => s + f.size, 0);
  const got = files.reduce((s, f) => s + Math.min(f.size, f.done ? f.size : f.arrived), 0);
  const app = notebookShown ? "Notebook ready. " : `Loading the notebook app${appBytes >= 1e5 ? ` (${mb(appBytes)} MB so far)` : ""} and `;
  if (!total) return { text: notebookShown ? "Notebook ready. Loading Python…" : `${app}Python…`, fraction: null };
  if (got >= total) return { text: `${app}${notebookShown ? "S" : "s"}tarting Python (all ${mb(total)} MB loaded)…`, fraction: 1 };
  const now = files.filter((f) => !f.done && f.arrived > 0).sort((a, b) => b.size - a.size).slice(0, 2).map((f) => niceName(f.name));
  const left = rate > 0 ? Math.ceil((total - got) / rate) : null;
  const eta = left === null ? "" : left >= 90 ? `, about ${Math.round(left / 60)} min left` : `, about ${Math.max(1, left)} s left`;
  return {
    text: `${app}${notebookShown ? "Loading Python: " : "Python: "}${mb(got)} of ${mb(total)} MB${eta}${now.length ? ` (now: ${now.join(", ")})` : ""}`,
    fraction: got / total,
  };
}

// ── the page ────────────────────────────────────────────────────────────────
const POLL_MS = 250;

async function json(url) {
  const res = await fetch(url);
  if (!res.ok) throw new Error(`${url}: HTTP ${res.status}`);
  return res.json();
}

// Which cell the reading copy is scrolled to (the first one whose bottom is below the top).
function cellAtTop(box) {
  const top = box.getBoundingClientRect().top;
  for (const el of box.querySelectorAll("[data-cell]")) if (el.getBoundingClientRect().bottom > top + 8) return Number(el.dataset.cell);
  return 0;
}

// Start the text-first view for `notebook` in the lesson page; `frame` is the notebook's iframe,
// `status` the page's "Python: …" element (its data-status says when Python is idle).
export function startTextFirst({ notebook, frame, status }) {
  const main = frame.parentElement;
  const box = document.createElement("article");
  box.id = "lesson-text";
  box.className = "lesson-text";
  box.tabIndex = 0;
  box.setAttribute("data-lesson-text", "");
  box.setAttribute("aria-label", "Lesson text (a reading copy while the notebook loads)");
  showLessonText(box, notebook);
  // the spec's parts are in cell order: tag each drawn part with its cell index
  const cells = (notebook.cells || []).map((c, i) => [c, i]).filter(([c]) => [].concat(c.source ?? "").join("").trim()
    && (c.cell_type === "markdown" || c.cell_type === "code"));
  [...box.children].forEach((el, k) => { if (cells[k]) el.dataset.cell = String(cells[k][1]); });
  if (!lessonTextSpec(notebook).length) return null;
  main.classList.add("text-first");
  main.prepend(box);

  const bar = document.createElement("div");
  bar.className = "lesson-loading";
  const line = document.createElement("span");
  line.id = "lesson-loading-text";
  const meter = document.createElement("progress");
  meter.setAttribute("aria-labelledby", line.id);
  meter.max = 1;
  // the visible line changes four times a second: screen readers hear only the phases
  const phase = document.createElement("span");
  phase.className = "visually-hidden";
  phase.setAttribute("role", "status");
  phase.textContent = "The lesson's text is shown; the notebook and Python are loading.";
  line.textContent = "Loading the notebook app and Python…";
  bar.append(line, meter, phase);
  main.before(bar);

  const files = new Map(); // start file name -> { name, size, arrived, done }
  let first = null;
  const arrived = new Map(); // file name -> [bytes, done] (messages may come before the list)
  const other = new Map(); // url -> bytes, for what is not Python's (the notebook app's files)
  const feed = (name) => {
    const f = files.get(name);
    const a = arrived.get(name);
    if (f && a) [f.arrived, f.done] = [a[0] ?? f.size, a[1]];
  };
  if ("BroadcastChannel" in self) {
    new BroadcastChannel("rlf-load/1").addEventListener("message", (e) => {
      const { url, bytes, done, cached } = e.data || {};
      if (typeof url !== "string") return;
      if (!cached) first ??= performance.now();
      if (!url.includes("/static/pyodide/")) {
        if (!cached && Number.isFinite(bytes)) other.set(url, bytes);
        return;
      }
      const name = decodeURIComponent(new URL(url).pathname.split("/").pop());
      arrived.set(name, [bytes, Boolean(done)]);
      feed(name);
    });
  }
  Promise.all([json("./lite/static/pyodide/pyodide-lock.json"), json("./lite/jupyter-lite.json"), json("./precache.json")])
    .then(([lock, config, precache]) => {
      const size = new Map((precache.files || []).map((f) => [f.path.split("/").pop(), f.bytes]));
      for (const name of pythonStartFiles(lock, config)) {
        files.set(name, { name, size: size.get(name) || 0, arrived: 0, done: false });
        feed(name);
      }
    })
    .catch(() => {}); // no numbers then: the line still says what is loading

  let notebookShown = false;
  const shown = () => {
    try {
      const doc = frame.contentDocument;
      return Boolean(doc && doc.querySelector(".jp-Notebook .jp-Cell .cm-editor"));
    } catch {
      return false;
    }
  };
  const swap = () => {
    notebookShown = true;
    const at = box.scrollTop > 0 ? cellAtTop(box) : 0;
    const hadFocus = box.contains(document.activeElement);
    box.remove();
    main.classList.remove("text-first");
    phase.textContent = "The notebook is ready; Python is still loading.";
    if (hadFocus) frame.focus();
    if (at > 0) {
      try {
        const nb = frame.contentWindow.jupyterapp.shell.currentWidget.content;
        nb.scrollToItem(at, "start");
      } catch {
        // an older notebook app: the notebook opens at its top
      }
    }
  };
  const timer = setInterval(() => {
    if (!notebookShown && shown()) swap();
    if (status.dataset.status === "idle" || status.dataset.status === "busy") {
      clearInterval(timer);
      if (!notebookShown) swap();
      bar.remove();
      return;
    }
    const list = [...files.values()];
    const appBytes = [...other.values()].reduce((s, b) => s + b, 0);
    const got = list.reduce((s, f) => s + (f.done ? f.size : f.arrived), 0) + appBytes;
    const rate = first !== null && performance.now() - first > 1000 ? got / ((performance.now() - first) / 1000) : 0;
    const { text, fraction } = loadingLine({ files: list, appBytes, notebookShown, rate });
    line.textContent = text;
    if (fraction === null) meter.removeAttribute("value");
    else meter.value = fraction;
  }, POLL_MS);
  return { box, bar };
}
