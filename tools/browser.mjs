// Find a Chromium for the headless runs: $RLF_CHROMIUM / $CHROMIUM_PATH, then the system's,
// then Playwright's own download. Exit with a clear message when there is none.
import { existsSync, readdirSync } from "node:fs";
import { homedir } from "node:os";
import { join } from "node:path";

const SYSTEM = ["/usr/bin/chromium", "/usr/bin/chromium-browser", "/usr/bin/google-chrome", "/usr/bin/google-chrome-stable",
  "/snap/bin/chromium", "/Applications/Google Chrome.app/Contents/MacOS/Google Chrome",
  "/Applications/Chromium.app/Contents/MacOS/Chromium"];

export const CHROMIUM_ARGS = [
  "--no-sandbox",
  "--disable-gpu",
  "--disable-quic",
  "--no-first-run",
  "--disable-background-networking",
  "--disable-component-update",
  "--disable-sync",
  "--disable-dev-shm-usage",
];

function playwrightOwn() {
  const base = process.env.PLAYWRIGHT_BROWSERS_PATH || join(homedir(), ".cache", "ms-playwright");
  if (!existsSync(base)) return null;
  for (const dir of readdirSync(base).filter((d) => d.startsWith("chromium")).sort().reverse()) {
    for (const rel of ["chrome-linux/chrome", "chrome-linux64/chrome", "chrome-headless-shell-linux64/chrome-headless-shell"]) {
      const p = join(base, dir, rel);
      if (existsSync(p)) return p;
    }
  }
  return null;
}

export function findBrowser({ required = false } = {}) {
  for (const name of ["RLF_CHROMIUM", "CHROMIUM_PATH"]) {
    const p = process.env[name];
    if (p) {
      if (existsSync(p)) return p;
      if (required) fail(`${name}=${p} does not exist`);
    }
  }
  const found = SYSTEM.find((p) => existsSync(p)) || playwrightOwn();
  if (!found && required) fail("no Chromium or Chrome was found");
  return found || null;
}

function fail(why) {
  process.stderr.write(
    `\n[rlf] ERROR: ${why}.\n` +
      `The headless tests need Chromium. Install one of:\n` +
      `  Debian/Ubuntu:  sudo apt-get update && sudo apt-get install -y chromium\n` +
      `  with internet:  npx playwright install chromium\n` +
      `or point RLF_CHROMIUM at a Chrome/Chromium executable.\n\n`,
  );
  process.exit(1);
}
