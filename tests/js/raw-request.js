// One raw HTTP request to a local server (tests/js/serve-fuzz.test.js, grader-fuzz.test.js):
// resolves with the status of the first response line, 0 when the connection closed without one.
import { connect } from "node:net";

export function rawRequest(port, bytes, { timeoutMs = 3000 } = {}) {
  return new Promise((resolve) => {
    const sock = connect(port, "127.0.0.1");
    let got = "";
    const done = () => {
      sock.destroy();
      const m = /^HTTP\/1\.[01] (\d{3})/.exec(got);
      resolve(m ? Number(m[1]) : 0);
    };
    sock.setTimeout(timeoutMs, done);
    sock.on("data", (d) => {
      got += d.toString("latin1");
      if (got.includes("\r\n\r\n")) done();
    });
    sock.on("error", done);
    sock.on("end", done);
    sock.write(bytes);
  });
}
