// A minimal DOM for testing the thin renderers under vitest's "node" environment (no jsdom).
// Supports what the renderers use: elements/text nodes, attributes, children, bubbling events,
// focus, and attribute selectors ([a], [a=b], [a="b"], tag) in querySelector(All).

class FakeNode {
  constructor(doc, nodeType) {
    this.ownerDocument = doc;
    this.nodeType = nodeType;
    this.parentNode = null;
    this.childNodes = [];
  }
  get textContent() {
    return this.nodeType === 3 ? this.data : this.childNodes.map((c) => c.textContent).join("");
  }
  set textContent(v) {
    if (this.nodeType === 3) this.data = String(v);
    else this.replaceChildren(this.ownerDocument.createTextNode(String(v)));
  }
  remove() {
    if (this.parentNode) this.parentNode.removeChild(this);
  }
}

class FakeElement extends FakeNode {
  constructor(doc, tagName, namespaceURI = null) {
    super(doc, 1);
    this.tagName = tagName.toUpperCase();
    this.localName = tagName;
    this.namespaceURI = namespaceURI;
    this.attrs = new Map();
    this.listeners = {};
    this.value = "";
    this.offsetHeight = 0;
    this.style = {};
    this.dataset = {};
  }
  get id() {
    return this.getAttribute("id") ?? "";
  }
  set id(v) {
    this.setAttribute("id", v);
  }
  set className(v) {
    this.setAttribute("class", v);
  }
  get className() {
    return this.getAttribute("class") ?? "";
  }
  contains(n) {
    for (let x = n; x; x = x.parentNode) if (x === this) return true;
    return false;
  }
  get children() {
    return this.childNodes.filter((c) => c.nodeType === 1);
  }
  setAttribute(k, v) {
    this.attrs.set(k, String(v));
    if (k === "value") this.value = String(v);
  }
  getAttribute(k) {
    return this.attrs.has(k) ? this.attrs.get(k) : null;
  }
  hasAttribute(k) {
    return this.attrs.has(k);
  }
  removeAttribute(k) {
    this.attrs.delete(k);
  }
  appendChild(c) {
    if (c.parentNode) c.parentNode.removeChild(c);
    c.parentNode = this;
    this.childNodes.push(c);
    return c;
  }
  append(...cs) {
    for (const c of cs) this.appendChild(typeof c === "string" ? this.ownerDocument.createTextNode(c) : c);
  }
  insertBefore(c, ref) {
    if (c.parentNode) c.parentNode.removeChild(c);
    const i = ref ? this.childNodes.indexOf(ref) : -1;
    c.parentNode = this;
    if (i < 0) this.childNodes.push(c);
    else this.childNodes.splice(i, 0, c);
    return c;
  }
  removeChild(c) {
    this.childNodes = this.childNodes.filter((x) => x !== c);
    c.parentNode = null;
    return c;
  }
  replaceChildren(...cs) {
    for (const c of [...this.childNodes]) this.removeChild(c);
    this.append(...cs);
  }
  addEventListener(type, fn) {
    (this.listeners[type] ??= []).push(fn);
  }
  removeEventListener(type, fn) {
    this.listeners[type] = (this.listeners[type] ?? []).filter((f) => f !== fn);
  }
  dispatchEvent(evt) {
    try {
      if (!evt.target) Object.defineProperty(evt, "target", { value: this, configurable: true });
    } catch {
      /* native events keep their own target */
    }
    for (let n = this; n; n = evt.bubbles ? n.parentNode : null) {
      for (const fn of n.listeners?.[evt.type] ?? []) fn.call(n, evt);
    }
    return true;
  }
  click() {
    if (this.hasAttribute("disabled")) return;
    this.dispatchEvent({ type: "click", bubbles: true });
  }
  focus() {
    this.ownerDocument.activeElement = this;
    this.dispatchEvent({ type: "focusin", bubbles: true });
  }
  key(key) {
    const evt = { type: "keydown", key, bubbles: true, defaultPrevented: false, preventDefault() { this.defaultPrevented = true; } };
    this.dispatchEvent(evt);
    return evt;
  }
  *walk() {
    for (const c of this.children) {
      yield c;
      yield* c.walk();
    }
  }
  querySelectorAll(sel) {
    const m = /^(?:([a-z][\w-]*))?(?:\[([\w-]+)(?:=("?)([^\]"]*)\3)?\])?$/i.exec(sel.trim());
    if (!m) throw new Error(`fake-dom: unsupported selector ${sel}`);
    const [, tag, attr, , val] = m;
    return [...this.walk()].filter(
      (el) => (!tag || el.localName === tag) && (!attr || (el.hasAttribute(attr) && (val === undefined || el.getAttribute(attr) === val))),
    );
  }
  querySelector(sel) {
    return this.querySelectorAll(sel)[0] ?? null;
  }
  byTestId(id) {
    return this.querySelector(`[data-testid="${id}"]`);
  }
}

export function createDocument() {
  const doc = {
    activeElement: null,
    defaultView: { CustomEvent: globalThis.CustomEvent },
    createElement: (tag) => new FakeElement(doc, tag),
    createElementNS: (ns, tag) => new FakeElement(doc, tag, ns),
    createTextNode: (text) => {
      const n = new FakeNode(doc, 3);
      n.data = String(text);
      return n;
    },
  };
  doc.head = doc.createElement("head");
  doc.body = doc.createElement("body");
  doc.getElementById = (id) => [doc.head, doc.body].flatMap((r) => [...r.walk()]).find((el) => el.getAttribute("id") === id) ?? null;
  return doc;
}

// A Plotly stand-in that records calls; graph divs get .on() like real Plotly ones.
export function createFakePlotly() {
  const calls = [];
  const plotly = {
    calls,
    async newPlot(div, data, layout, config) {
      calls.push({ fn: "newPlot", div, data, layout, config });
      div.data = data.map((t) => ({ ...t, x: [...(t.x ?? [])], y: [...(t.y ?? [])] }));
      div.handlers = {};
      div.on = (ev, fn) => {
        div.handlers[ev] = fn;
      };
      return div;
    },
    async react(div, data, layout, config) {
      calls.push({ fn: "react", div, data, layout, config });
      div.data = data.map((t) => ({ ...t, x: [...(t.x ?? [])], y: [...(t.y ?? [])] }));
      return div;
    },
    async extendTraces(div, update, indices, maxPoints) {
      calls.push({ fn: "extendTraces", div, update, indices, maxPoints });
      indices.forEach((i, k) => {
        div.data[i].x.push(...update.x[k]);
        div.data[i].y.push(...update.y[k]);
      });
      return div;
    },
    purge(div) {
      calls.push({ fn: "purge", div });
    },
  };
  return plotly;
}
