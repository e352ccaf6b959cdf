// The built site as a static host serves it: front page, contents, and no outside references.
import { readFileSync, readdirSync, statSync } from "node:fs";
import { extname, join, relative } from "node:path";
import { expect, test } from "@playwright/test";

const DIST = join(import.meta.dirname, "..", "..", "dist");

test("the front page lists every lesson and links into JupyterLite", async ({ page }) => {
  const manifest = JSON.parse(readFileSync(join(DIST, "lessons.json"), "utf8"));
  await page.goto("index.html");
  await expect(page.locator("#lessons li")).toHaveCount(manifest.lessons.length);
  const first = manifest.lessons[0];
  const link = page.locator(`li[data-lesson="${first.id}"] a`);
  await expect(link).toContainText(first.title);
  // the contents open each lesson in the course wrapper (lesson.html), which embeds the notebook view
  expect(await link.getAttribute("href")).toBe(`./lesson.html?id=${encodeURIComponent(first.id)}`);
});

// Hosts whose appearance anywhere in the site means something would be fetched from outside.
const CDN = /(cdn\.jsdelivr\.net|unpkg\.com|cdnjs\.cloudflare\.com|files\.pythonhosted\.org|pypi\.org\/(simple|pypi)|fonts\.googleapis\.com|fonts\.gstatic\.com|cdn\.plot\.ly|esm\.sh)/;
// Attributes and config values that are loaded, not just shown as links.
const LOADED = [/<(script|img|iframe|source)[^>]+src=["']https?:\/\//i, /<link[^>]+href=["']https?:\/\//i, /url\(\s*["']?https?:\/\//i];

// Audited defaults that ship inside vendor files and cannot fire in this build; each names why.
// Anything else that mentions a CDN fails. The runtime proof is lessons.spec.mjs, which blocks
// and fails on every request that leaves the site.
const AUDITED = [
  // Pyodide's fallback for packages missing from the lock; our trimmed lock holds the whole
  // import closure (checked by tools/pyodide_dist.py), so nothing is fetched from it.
  { file: /^lite\/static\/pyodide\/pyodide\.m?js$/, text: /setCdnUrl\(`https:\/\/cdn\.jsdelivr\.net\/pyodide\/v\$\{[a-z]\.version\}\/full\/`\)/g },
  // The kernel extension's default pyodideUrl, used only when jupyter-lite.json sets none;
  // ours sets ./static/pyodide/pyodide.js (asserted below). Its settings schema documents the
  // same default, and the PyPI fallback that disablePyPIFallback (asserted below) turns off.
  { file: /^lite\/extensions\/@jupyterlite\/pyodide-kernel-extension\/static\/\d+\.[0-9a-f]+\.js$/, text: /a\.pyodideUrl\|\|"https:\/\/cdn\.jsdelivr\.net\/pyodide\/v0\.27\.6\/full\/pyodide\.js"/g },
  { file: /^lite\/extensions\/@jupyterlite\/pyodide-kernel-extension\/static\/schema\/kernel\.v0\.schema\.json$/, text: /"default": "https:\/\/cdn\.jsdelivr\.net\/pyodide\/v0\.27\.6\/full\/pyodide\.js"|falling back to https:\/\/pypi\.org\/pypi\//g },
  // A comment in webpack's runtime (anywidget's lab extension): it explains why the public path
  // is taken only from a real <script> element, with an attacker's <img> as the example.
  { file: /^lite\/extensions\/anywidget\/static\/remoteEntry\.[0-9a-f]+\.js$/, text: /\/\/ and use `<img name="currentScript" src="https:\/\/attacker\.controlled\.server\/"><\/img>`/g },
  // plotly.js's default topojson location, read only by geo traces, which the basic bundle
  // we ship does not contain.
  { file: /^assets\/plotly-basic\.min-[\w-]+\.js$/, text: /topojsonURL:\{valType:`string`,noBlank:!0,dflt:`https:\/\/cdn\.plot\.ly\/un\/`\}/g },
];

function withoutAudited(rel, text) {
  for (const a of AUDITED) if (a.file.test(rel)) text = text.replace(a.text, "");
  return text;
}

function* files(dir) {
  for (const name of readdirSync(dir)) {
    const p = join(dir, name);
    if (statSync(p).isDirectory()) yield* files(p);
    else yield p;
  }
}

test("the built site references no CDN and loads nothing from an outside host", () => {
  const bad = [];
  for (const file of files(DIST)) {
    if (![".html", ".js", ".mjs", ".css", ".json", ".ipynb"].includes(extname(file))) continue;
    const rel = relative(DIST, file);
    const text = withoutAudited(rel, readFileSync(file, "utf8"));
    const m = CDN.exec(text);
    if (m) bad.push(`${rel}: mentions ${m[1]}`);
    for (const re of LOADED) if (re.test(text)) bad.push(`${rel}: loads ${re.exec(text)[0]}`);
  }
  const config = JSON.parse(readFileSync(join(DIST, "lite", "jupyter-lite.json"), "utf8"))["jupyter-config-data"];
  const kernel = config.litePluginSettings["@jupyterlite/pyodide-kernel-extension:kernel"];
  expect(kernel.pyodideUrl).toBe("./static/pyodide/pyodide.js");
  expect(kernel.disablePyPIFallback).toBe(true);
  for (const u of kernel.pipliteUrls) expect(u.startsWith("./")).toBe(true);
  expect(bad).toEqual([]);
});
