import { readFileSync } from "node:fs";
import { dirname, join } from "node:path";
import { fileURLToPath } from "node:url";

// Every view's spec (rlf.viz.widget/1) as Python's rlf.viz.widget_spec writes it; checked
// byte-for-byte against the Python table by tests/py/test_viz_widget_spec.py.
export const WIDGET_SPECS = JSON.parse(readFileSync(join(dirname(fileURLToPath(import.meta.url)), "..", "fixtures", "widget-spec.json"), "utf8"));

// A stand-in for anywidget's model in the widget view tests: get/on/off/send like the real one,
// set(k, v) fires change:k, sent keeps the messages, listeners() counts handlers still attached.
// With a view name, the model carries that view's spec, as the kernel's widget does.
export function fakeModel(state, view = null) {
  if (view) state = { _rlf_view: view, _rlf_spec: JSON.stringify(WIDGET_SPECS[view]), ...state };
  const handlers = {};
  const sent = [];
  return {
    sent,
    get: (k) => state[k],
    on: (ev, fn) => (handlers[ev] ??= []).push(fn),
    off: (ev, fn) => (handlers[ev] = (handlers[ev] ?? []).filter((f) => f !== fn)),
    send: (msg) => sent.push(msg),
    set(k, v) {
      state[k] = v;
      for (const fn of handlers[`change:${k}`] ?? []) fn();
    },
    listeners: () => Object.values(handlers).reduce((n, fs) => n + fs.length, 0),
  };
}
