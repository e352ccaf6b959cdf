// Gallery: renders every shared fixture with the real renderers (Vite resolves the JSON glob).
// <body data-gallery-ready="true"> and #rlf-viz-gallery[aria-busy=false] once everything drew.
import { render, renderError } from "./index.js";

const modules = import.meta.glob("../../../tests/fixtures/viz/*.json", { eager: true, import: "default" });

export const GALLERY_FIXTURES = Object.fromEntries(
  Object.entries(modules)
    .map(([path, payload]) => [path.split("/").pop().replace(/\.json$/, ""), payload])
    .sort(([a], [b]) => a.localeCompare(b)),
);

function section(doc, name, payload) {
  const s = doc.createElement("section");
  s.setAttribute("data-testid", `gallery-${name}`);
  s.setAttribute("aria-labelledby", `gallery-h-${name}`);
  const h2 = doc.createElement("h2");
  h2.id = `gallery-h-${name}`;
  h2.textContent = payload.title ?? name;
  const meta = doc.createElement("p");
  const file = doc.createElement("code");
  file.textContent = `${name}.json`;
  const schema = doc.createElement("code");
  schema.textContent = payload.schema;
  meta.append(file, " · ", schema);
  const host = doc.createElement("div");
  host.setAttribute("data-testid", `gallery-host-${name}`);
  s.append(h2, meta, host);
  return { s, host };
}

export async function mountGallery(root, fixtures = GALLERY_FIXTURES, options = {}) {
  const doc = root.ownerDocument;
  const handles = {};
  const delta = fixtures["learning-curve-delta"];
  for (const [name, payload] of Object.entries(fixtures)) {
    if (name === "learning-curve-delta") continue; // streamed into learning-curve below
    const { s, host } = section(doc, name, payload);
    root.appendChild(s);
    try {
      handles[name] = await render(host, payload, options);
    } catch (err) {
      renderError(host, err);
      continue;
    }
    if (payload.schema === "rlf.viz.bandit/1" && payload.interactive) {
      const log = doc.createElement("p");
      log.className = "log";
      log.setAttribute("aria-live", "polite");
      log.setAttribute("data-testid", `gallery-pull-log-${name}`);
      log.textContent = "Pull an arm: the page receives a 'pull' event (a lesson forwards it to the kernel).";
      host.addEventListener("pull", (e) => {
        log.textContent = `pull event: arm ${e.detail.arm} (${payload.arm_names[e.detail.arm]})`;
        log.setAttribute("data-arm", String(e.detail.arm));
      });
      s.appendChild(log);
    }
    if (name === "learning-curve" && delta) {
      const b = doc.createElement("button");
      b.type = "button";
      b.textContent = "Stream 10 more episodes (learning-curve-delta.json)";
      b.setAttribute("data-testid", "gallery-stream-delta");
      b.addEventListener("click", async () => {
        await handles[name].update(delta);
        b.disabled = true;
      }, { once: true });
      s.insertBefore(b, host);
    }
  }
  // A deliberately broken payload shows how schema errors look.
  const { s, host } = section(doc, "bad-payload", { title: "A payload from a newer rlf", schema: "rlf.viz.q-table/2" });
  root.appendChild(s);
  await render(host, { schema: "rlf.viz.q-table/2" }, { quiet: true });
  root.setAttribute("aria-busy", "false");
  doc.body.setAttribute("data-gallery-ready", "true");
  return handles;
}

const mount = typeof document !== "undefined" && document.getElementById("rlf-viz-gallery");
if (mount) mountGallery(mount);
