// A stand-in for anywidget's model in the widget view tests: get/on/off/send like the real one,
// set(k, v) fires change:k, sent keeps the messages, listeners() counts handlers still attached.
export function fakeModel(state) {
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
