// Benchmarks: `npm run bench [-- --only NAME] [--skip-pyodide] [--out FILE]`.
// Every bench/*.py exposes run_benchmarks() -> list[dict]; each is run in CPython (.venv) and
// inside Pyodide in headless Chromium (the site's own self-hosted Pyodide), side by side in one
// run, plus the start-up of a lesson in the real JupyterLite UI. Results: reports/bench.json.
import { spawnSync } from "node:child_process";
import { existsSync, mkdirSync, readFileSync, readdirSync, writeFileSync } from "node:fs";
import { cpus, totalmem } from "node:os";
import { basename, dirname, join, resolve } from "node:path";
import { fileURLToPath } from "node:url";
import { builtLessons, launchBrowser, runNotebook } from "./run-lessons.mjs";
import { serve } from "./serve.mjs";

const ROOT = dirname(dirname(fileURLToPath(import.meta.url)));
const PY = join(ROOT, ".venv", "bin", "python");

function cpythonRun(file, kwargs) {
  const code = `import json, runpy, sys; sys.path.insert(0, "py"); m = runpy.run_path(sys.argv[1], run_name="bench");`
    + ` print("@@RESULT@@" + json.dumps(m["run_benchmarks"](**json.loads(sys.argv[2]))))`;
  const r = spawnSync(PY, ["-c", code, file, JSON.stringify(kwargs)], { cwd: ROOT, encoding: "utf8",
    env: { ...process.env, OMP_NUM_THREADS: "1", OPENBLAS_NUM_THREADS: "1" }, maxBuffer: 1 << 26 });
  const line = (r.stdout || "").split("\n").find((l) => l.startsWith("@@RESULT@@"));
  if (r.status !== 0 || !line) throw new Error(`${basename(file)} failed in CPython:\n${(r.stderr || "").slice(-3000)}`);
  return JSON.parse(line.slice("@@RESULT@@".length));
}

async function pyodideRun(browser, baseUrl, file, kwargs, packages) {
  const context = await browser.newContext();
  const page = await context.newPage();
  try {
    await page.goto(`${baseUrl}index.html`);
    const source = readFileSync(file, "utf8");
    return await page.evaluate(async ({ source, kwargs, packages, name }) => {
      const { loadPyodide } = await import("./lite/static/pyodide/pyodide.mjs");
      const pyodide = await loadPyodide({ indexURL: new URL("./lite/static/pyodide/", location.href).href });
      await pyodide.loadPackage(packages);
      pyodide.FS.writeFile(`/tmp/${name}`, source);
      pyodide.globals.set("KWARGS", JSON.stringify(kwargs));
      const out = await pyodide.runPythonAsync(`import json, runpy\nm = runpy.run_path("/tmp/${name}", run_name="bench")\njson.dumps(m["run_benchmarks"](**json.loads(KWARGS)))`);
      return JSON.parse(out);
    }, { source, kwargs, packages, name: basename(file) });
  } finally {
    await context.close();
  }
}

async function lessonStartup(browser, baseUrl, repeats) {
  const lesson = builtLessons()[0];
  const rows = [];
  for (let i = 0; i < repeats; i++) {
    const r = await runNotebook(browser, baseUrl, lesson);
    rows.push({ name: "lesson-start", lesson: lesson.name, runtime: "jupyterlite", repeat: i,
      kernel_idle_seconds: r.kernelIdleSeconds, run_all_seconds: r.runAllSeconds, ok: r.ok });
  }
  return rows;
}

export async function runBenchCli(argv) {
  const opts = { out: join(ROOT, "reports", "bench.json"), only: null, pyodide: true, repeats: 3 };
  for (let i = 0; i < argv.length; i++) {
    if (argv[i] === "--out") opts.out = resolve(argv[++i]);
    else if (argv[i] === "--only") opts.only = argv[++i];
    else if (argv[i] === "--skip-pyodide") opts.pyodide = false;
    else if (argv[i] === "--repeats") opts.repeats = Number(argv[++i]);
  }
  const dir = join(ROOT, "bench");
  const files = (existsSync(dir) ? readdirSync(dir) : []).filter((f) => f.endsWith(".py") && !f.startsWith("_"))
    .filter((f) => !opts.only || f.includes(opts.only)).map((f) => join(dir, f));
  const results = [];
  const { server, url } = await serve({ root: join(ROOT, "dist"), port: 0 });
  const browser = opts.pyodide ? await launchBrowser() : null;
  try {
    for (const file of files) {
      const specFile = file.replace(/\.py$/, ".json");
      const spec = existsSync(specFile) ? JSON.parse(readFileSync(specFile, "utf8")) : {};
      console.log(`[bench] ${basename(file)}: CPython`);
      for (const row of cpythonRun(file, spec.kwargs || {})) results.push({ ...row, runtime: "cpython", file: basename(file) });
      if (browser) {
        console.log(`[bench] ${basename(file)}: Pyodide (headless Chromium)`);
        for (const row of await pyodideRun(browser, url, file, spec.pyodide_kwargs || spec.kwargs || {}, spec.packages || ["numpy"])) {
          results.push({ ...row, runtime: "pyodide", file: basename(file) });
        }
      }
    }
    if (browser && (!opts.only || opts.only === "lesson-start")) {
      console.log("[bench] lesson start-up in JupyterLite");
      results.push(...(await lessonStartup(browser, url, opts.repeats)));
    }
  } finally {
    if (browser) await browser.close();
    server.close();
  }
  const report = { schema: "rlf.bench/1", date: new Date().toISOString(),
    machine: { cpus: cpus().length, cpu: cpus()[0]?.model, memory_gb: +(totalmem() / 2 ** 30).toFixed(1) }, results };
  mkdirSync(dirname(opts.out), { recursive: true });
  writeFileSync(opts.out, JSON.stringify(report, null, 1) + "\n");
  for (const r of results) console.log(JSON.stringify(r));
  console.log(`[bench] written to ${opts.out}`);
  return 0;
}
