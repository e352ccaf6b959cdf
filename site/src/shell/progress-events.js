// Turn what a lesson's formative checks show into "rlf.progress/1" events. Pure.
//
// 1. Preferred: an output (display_data / execute_result, or its iopub message) carrying the
//    MIME type application/vnd.rlf.progress+json: one event object or an array of them.
// 2. Fallback, for the HTML rlf.grading shows today: <div class="rlf-check rlf-<status>" ...>
//    <strong ...>✔ <exercise>: <status></strong> <span>(<p>/<m> points)</span>.
import { EVENT_SCHEMA, STATUSES } from "./progress-store.js";

export const PROGRESS_MIME = "application/vnd.rlf.progress+json";
export const PROGRESS_CHANNEL = "rlf-progress";

const join = (v) => (Array.isArray(v) ? v.join("") : v);

function fromMime(value, lesson) {
  let v = value;
  if (typeof v === "string") {
    try {
      v = JSON.parse(v);
    } catch {
      return [];
    }
  }
  return [].concat(v).filter((e) => e && typeof e === "object")
    .map((e) => ({ schema: EVENT_SCHEMA, type: "attempt", ...e, lesson: e.lesson || lesson }));
}

const CHECK_DIV = /<div class="rlf-check rlf-([a-z]+)"[^>]*>([\s\S]*?)<\/div>/g;
const HEAD = /<strong[^>]*>\s*\S+\s+([A-Za-z0-9][A-Za-z0-9._-]*):\s*([a-z]+)\s*<\/strong>/;
const POINTS = /\(([0-9.]+)\/([0-9.]+) points\)/;

export function eventsFromHtml(html, lesson) {
  const out = [];
  for (const m of String(html).matchAll(CHECK_DIV)) {
    const head = HEAD.exec(m[2]);
    if (!head || !STATUSES.includes(m[1])) continue;
    const e = { schema: EVENT_SCHEMA, type: "attempt", lesson, exercise: head[1], status: m[1] };
    const pts = POINTS.exec(m[2]);
    if (pts) Object.assign(e, { points: Number(pts[1]), max_points: Number(pts[2]) });
    out.push(e);
  }
  return out;
}

// `data` is an output's mime bundle (nbformat output.data or iopub content.data).
export function eventsFromData(data, lesson) {
  if (!data || typeof data !== "object") return [];
  if (data[PROGRESS_MIME] !== undefined) return fromMime(data[PROGRESS_MIME], lesson);
  if (data["text/html"] !== undefined) return eventsFromHtml(join(data["text/html"]), lesson);
  return [];
}

// An iopub message from the kernel (JupyterLab's KernelMessage.IIOPubMessage shape).
export function eventsFromIopub(msg, lesson) {
  const type = msg && msg.header && msg.header.msg_type;
  if (type !== "display_data" && type !== "execute_result" && type !== "update_display_data") return [];
  return eventsFromData(msg.content && msg.content.data, lesson);
}

// What the lesson page says about the events it just kept (one line, in the header).
const SAID = { correct: "correct", partial: "partly right", incorrect: "not right yet", unanswered: "no answer yet",
  error: "could not be checked", manual: "marked by hand later", recorded: "answer recorded, graded on submission" };

export function eventsText(events) {
  const attempts = events.filter((e) => e && e.type === "attempt");
  return attempts.length ? `Checked: ${attempts.map((e) => `${e.exercise} ${SAID[e.status] || e.status}`).join("; ")}.` : "";
}
