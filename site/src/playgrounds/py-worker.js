// The playgrounds' Python: the site's own Pyodide (dist/lite/static/pyodide) in a Web Worker,
// running rlf.playground. Protocol in rpc.js. Nothing is fetched from outside the site: the
// index URL is relative to this worker's own location (dist/assets/ -> dist/lite/...).
import { errorMessage, fatalMessage, parseMessage, readyMessage, resultMessage } from "./rpc.js";

const INDEX_URL = new URL("../lite/static/pyodide/", self.location.href).href;
const t0 = performance.now();

async function loadRuntime() {
  let loadPyodide = null;
  if (typeof importScripts === "function") {
    try {
      importScripts(`${INDEX_URL}pyodide.js`); // classic worker
      loadPyodide = self.loadPyodide;
    } catch {
      loadPyodide = null; // a module worker: importScripts is not allowed
    }
  }
  if (!loadPyodide) ({ loadPyodide } = await import(/* @vite-ignore */ `${INDEX_URL}pyodide.mjs`));
  const pyodide = await loadPyodide({ indexURL: INDEX_URL, stdout: () => {}, stderr: () => {} });
  await pyodide.loadPackage(["numpy", "gymnasium", "rlf"], { messageCallback: () => {}, errorCallback: (m) => console.warn(m) });
  const call = pyodide.runPython("import rlf.playground\nrlf.playground.call");
  const versions = JSON.parse(pyodide.runPython("import json, sys, numpy, rlf\njson.dumps({'python': sys.version.split()[0], 'numpy': numpy.__version__, 'rlf': rlf.__version__})"));
  versions.pyodide = pyodide.version;
  return { pyodide, call, versions };
}

const runtime = loadRuntime();
runtime.then(
  ({ versions }) => self.postMessage(readyMessage(Math.round(performance.now() - t0), versions)),
  (err) => self.postMessage(fatalMessage(err)),
);

self.addEventListener("message", async (event) => {
  let msg;
  try {
    msg = parseMessage(event.data);
  } catch {
    return;
  }
  if (!msg || msg.type !== "call") return;
  let rt;
  try {
    rt = await runtime;
  } catch (err) {
    self.postMessage(errorMessage(msg.id, err, 0));
    return;
  }
  const start = performance.now();
  try {
    const json = rt.call(msg.fn, msg.args);
    self.postMessage(resultMessage(msg.id, json, Math.round((performance.now() - start) * 10) / 10));
  } catch (err) {
    self.postMessage(errorMessage(msg.id, err, Math.round((performance.now() - start) * 10) / 10));
  }
});
