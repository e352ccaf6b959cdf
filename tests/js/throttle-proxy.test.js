// tools/throttle-proxy.mjs, the bench's slow link: bodies pass unchanged, the log counts what
// was sent, and responses share the link (a small file asked for during a large download
// finishes first), so the bench's "text first" figures are not an artefact of a FIFO link.
import { createServer } from "node:http";
import { afterAll, beforeAll, expect, test } from "vitest";
import { packageOf } from "../../tools/bench-network.mjs";
import { throttleProxy } from "../../tools/throttle-proxy.mjs";

const big = Buffer.alloc(400_000, 7);
let upstream;
let url;
beforeAll(async () => {
  upstream = createServer((req, res) => {
    const body = req.url === "/big" ? big : Buffer.from(`small ${req.url}`);
    res.writeHead(200, { "content-length": body.length, "x-up": "1" });
    res.end(body);
  });
  await new Promise((r) => upstream.listen(0, "127.0.0.1", r));
  url = `http://127.0.0.1:${upstream.address().port}/`;
});
afterAll(() => upstream.close());

test("bodies and headers pass unchanged; the log has each request's bytes", async () => {
  const proxy = await throttleProxy(url, "localhost");
  try {
    const res = await fetch(`${proxy.url}big`);
    expect(res.headers.get("x-up")).toBe("1");
    expect(Buffer.from(await res.arrayBuffer()).equals(big)).toBe(true);
    expect(await (await fetch(`${proxy.url}a?x=1`)).text()).toBe("small /a?x=1");
    expect(proxy.log.map((r) => [r.path, r.status, r.bytes])).toEqual([["/big", 200, 400_000], ["/a", 200, 12]]);
  } finally {
    proxy.server.close();
  }
});

test("a shared link: a small response started during a large one ends before it", async () => {
  const proxy = await throttleProxy(url, { mbit: 8, latency_ms: 5 }); // the big body takes ~0.4 s
  try {
    const order = [];
    const bigDone = fetch(`${proxy.url}big`).then((r) => r.arrayBuffer()).then(() => order.push("big"));
    await new Promise((r) => setTimeout(r, 60));
    await fetch(`${proxy.url}small`).then((r) => r.text()).then(() => order.push("small"));
    await bigDone;
    expect(order).toEqual(["small", "big"]);
  } finally {
    proxy.server.close();
  }
});

test("bytes are grouped by package", () => {
  expect(packageOf("/lite/static/pyodide/pygments-2.17.2-py3-none-any.whl")).toBe("pygments");
  expect(packageOf("/lite/static/pyodide/openssl-1.1.1w.zip")).toBe("openssl");
  expect(packageOf("/lite/static/pyodide/python_stdlib.zip")).toBe("python_stdlib.zip");
  expect(packageOf("/lite/extensions/@jupyter-widgets/jupyterlab-manager/static/1.js")).toBe("lite extension @jupyter-widgets/jupyterlab-manager");
  expect(packageOf("/lite/files/lessons/04c-q-learning.ipynb")).toBe("lesson notebook");
  expect(packageOf("/assets/lesson-x.js")).toBe("course shell");
});
