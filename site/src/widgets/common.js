// What every notebook widget view shares: element creation, redraws coalesced to one per
// animation frame, and the command channel to the kernel (one message per control; `ack`
// counts the messages the kernel has handled, so a view knows when nobody answers).
import { FONT } from "../viz/shared/dom.js";
import { validateWidgetSpec } from "../viz/shared/schema.js";

// JupyterLab's command-mode shortcuts (arrows, Enter, A, B, ...) match the focused element
// unless it carries data-lm-suppress-shortcuts: every control of a widget keeps its own keys.
const CONTROLS = new Set(["button", "input", "select"]);

export function make(doc, tag, attrs = {}, text = null) {
  const n = doc.createElement(tag);
  if (CONTROLS.has(tag)) n.setAttribute("data-lm-suppress-shortcuts", "true");
  for (const [k, v] of Object.entries(attrs)) if (v !== null && v !== undefined) n.setAttribute(k, v);
  if (text !== null) n.textContent = text;
  return n;
}

// Coalesces redraws: whatever arrives between two animation frames is drawn once.
export function frameQueue(win) {
  let pending = null;
  const raf = win?.requestAnimationFrame?.bind(win) ?? ((f) => setTimeout(f, 16));
  return (fn) => {
    const first = pending === null;
    pending = fn;
    if (first) {
      raf(() => {
        const f = pending;
        pending = null;
        f();
      });
    }
  };
}

let seq = 0;

// The widget's outer box: labelled, its own keys (JupyterLab's command registry skips elements
// under data-lm-suppress-shortcuts, so arrows and Enter in the widget stay the widget's).
export function widgetRoot(doc, { kind, testid, label }) {
  const root = make(doc, "div", { class: `rlf-viz rlf-${kind}-widget`, "data-testid": testid, role: "region", "aria-label": label });
  root.setAttribute("style", `font-family:${FONT};font-size:14px;color:#1A1A1A;max-width:100%`);
  root.setAttribute("data-lm-suppress-shortcuts", "true");
  return { root, id: `rlf-${kind}-${++seq}` };
}

export function button(doc, text, testid) {
  return make(doc, "button", { type: "button", "data-testid": testid, style: "padding:4px 10px;font:inherit" }, text);
}

// The status line (announced) and the alert line (refused commands, drawing errors) of a widget.
export function statusLines(doc, prefix) {
  return {
    status: make(doc, "div", { "data-testid": `${prefix}-status`, "aria-live": "polite", style: "margin:4px 0" }),
    error: make(doc, "div", { "data-testid": `${prefix}-error`, role: "alert", style: "color:#A0410D;margin:2px 0" }),
  };
}

// A toolbar of command buttons: items are [key, text, message]; a null message is the
// Play / Pause toggle (it sends "pause" while the model says it is running).
// -> { bar, buttons: {key: button} }
export function toolbar(doc, { label, prefix, items, send, model }) {
  const bar = make(doc, "div", { role: "toolbar", "aria-label": label, style: "display:flex;flex-wrap:wrap;gap:6px;margin:0 0 6px;align-items:center" });
  const buttons = {};
  for (const [key, text, msg] of items) {
    const b = button(doc, text, `${prefix}-${key}`);
    b.addEventListener("click", () => send(msg ?? { cmd: model.get("running") ? "pause" : "play" }));
    buttons[key] = b;
    bar.appendChild(b);
  }
  return { bar, buttons };
}

// Messages to the kernel. A view restored from a saved notebook has no Python object behind
// it until its cell runs again: a command nobody answers says so, instead of doing nothing.
export function channel(model, errorEl) {
  let sentAt = 0;
  let unanswered = null;
  const latencies = [];
  return {
    latencies,
    send(msg) {
      sentAt = performance.now();
      const before = model.get("ack");
      clearTimeout(unanswered);
      unanswered = setTimeout(() => {
        if (model.get("ack") === before) errorEl.textContent = "No answer from Python: this is the view saved with the notebook. Run the cell above to use it again.";
      }, 3000);
      model.send(msg);
    },
    // called after a redraw: the time from the last command to the view that answers it
    drawn() {
      if (!sentAt) return;
      latencies.push(performance.now() - sentAt);
      if (latencies.length > 2000) latencies.shift();
      sentAt = 0;
    },
    close() {
      clearTimeout(unanswered);
    },
  };
}

// A redraw scheduler over the model's change events: mark(part) on each listed trait, one
// flush per frame. Returns { flush, dispose }.
export function redraws(model, doc, parts, flushPart, after) {
  const queue = frameQueue(doc.defaultView);
  const dirty = new Set(Object.keys(parts));
  function flush() {
    for (const part of Object.keys(parts)) if (dirty.has(part)) flushPart(part);
    dirty.clear();
    after();
  }
  const handlers = [];
  for (const [part, traits] of Object.entries(parts)) {
    for (const t of traits) {
      const fn = () => {
        dirty.add(part);
        queue(flush);
      };
      handlers.push([`change:${t}`, fn]);
      model.on(`change:${t}`, fn);
    }
  }
  return { flush, dispose: () => handlers.forEach(([ev, fn]) => model.off(ev, fn)) };
}

// An async draw (Plotly's are) that runs one at a time: calls that arrive while one runs are
// coalesced into one more run, which reads the model's newest state. onError(err) reports.
// The returned function schedules; its .settled() resolves when the last scheduled run is done.
export function latestDraw(fn, onError) {
  let chain = Promise.resolve();
  let queued = false;
  const schedule = () => {
    if (queued) return;
    queued = true;
    chain = chain.then(() => {
      queued = false;
      return fn();
    }).catch((err) => {
      queued = false;
      onError(err);
    });
  };
  schedule.settled = () => chain;
  return schedule;
}

// The view's spec from the kernel (rlf.viz.widget/1 in the _rlf_spec trait, declared once in
// py/rlf/viz/widget_spec.py): { parts: {part: [traits]}, limits: {setting: {min, max, step}} }.
// Throws a SchemaError that says what is wrong when it is missing or is another view's.
export function viewSpec(model, view) {
  return validateWidgetSpec(parseJSON(model.get("_rlf_spec"), null), view);
}

// The range of a setting, from the spec: a view has no limits of its own.
export function limitOf(spec, name) {
  const lim = spec.limits[name];
  if (!lim) throw new Error(`the widget spec of "${spec.view}" has no limits for "${name}"`);
  return lim;
}

// Wires a view to its model: one redraw per frame for the traits of each part (draw[part]()),
// the counters tests and the bench read (data-updates, __rlfLatencies), and one teardown.
// settled() (optional) resolves once async draws have finished. Returns the view's cleanup.
export function wireView({ model, root, link, parts, draw, settled = null, teardown = () => {} }) {
  for (const part of Object.keys(parts)) if (!draw[part]) throw new Error(`the widget spec names a part "${part}" this view does not draw`);
  const counted = () => {
    link.drawn();
    root.setAttribute("data-updates", String(Number(root.getAttribute("data-updates") || 0) + 1));
  };
  const view = redraws(model, root.ownerDocument, parts, (part) => draw[part](), () => (settled ? settled().then(counted) : counted()));
  view.flush();
  root.__rlfLatencies = link.latencies;
  return () => {
    link.close();
    view.dispose();
    teardown();
  };
}

// The "Not done: ..." status the kernel sets for a refused command goes to the alert line.
export function showStatus(text, statusEl, errorEl) {
  const refused = (text || "").startsWith("Not done");
  statusEl.textContent = refused ? "" : text || "";
  errorEl.textContent = refused ? text : "";
}

export function parseJSON(text, fallback) {
  if (!text) return fallback;
  return JSON.parse(text);
}

// Plotly for the chart widgets. The wheel's widget module does not carry Plotly (1.2 MB, and
// the module is saved inside every notebook that shows a widget): on the course site it is the
// site's own copy (<site>/viz/rlf-viz.js, self-hosted like everything else); a page that has
// window.Plotly lends that. Elsewhere: null, and the view shows its numbers as a table.
export async function findPlotly(win) {
  if (win?.Plotly?.newPlot) return win.Plotly;
  const href = String(win?.location?.href ?? "");
  if (!href.includes("/lite/")) return null;
  try {
    const viz = await import(/* @vite-ignore */ `${href.split("/lite/")[0]}/viz/rlf-viz.js`);
    return viz.plotly ? await viz.plotly() : null;
  } catch (err) {
    console.warn("rlf widgets: the site's Plotly did not load", err);
    return null;
  }
}
