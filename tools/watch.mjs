// A file watcher for `npm run dev` that does not lose a file after a rename-style save.
//
// Node 20's `fs.watch(dir, { recursive: true })` on Linux reports a save that writes a temporary
// file and renames it over the original (`sed -i`, vim, VS Code, JetBrains "safe write") only as
// `rename <temp name>`, and from then on never reports the original again: its inode changed and
// the watch was on the old one (NOTES.md, 2026-12-25). So `fs.watch` is kept only for speed, and a
// poll of every file's (inode, size, mtime) under the watched folders is the source of truth: a
// change it finds is reported whatever `fs.watch` said. The poll costs one `stat` per file (a few
// hundred here) every `interval` ms.
import { readdirSync, statSync, watch } from "node:fs";
import { join, relative } from "node:path";

const SKIP = new Set(["node_modules", "__pycache__", ".git", ".pytest_cache"]);

/** Every file under `dir` (relative to `root`) with its signature: inode, size and mtime. */
export function snapshot(root, dirs) {
  const out = new Map();
  const walk = (abs) => {
    let entries;
    try {
      entries = readdirSync(abs, { withFileTypes: true });
    } catch {
      return; // a folder removed while we looked
    }
    for (const e of entries) {
      if (SKIP.has(e.name) || e.name.startsWith(".")) continue;
      const p = join(abs, e.name);
      if (e.isDirectory()) walk(p);
      else if (e.isFile()) {
        try {
          const st = statSync(p, { bigint: true });
          out.set(relative(root, p), `${st.ino}:${st.size}:${st.mtimeNs}`);
        } catch {
          // gone between readdir and stat: the next poll sees it missing
        }
      }
    }
  };
  for (const d of dirs) walk(join(root, d));
  return out;
}

/** Paths whose signature differs between two snapshots (added, changed or removed). */
export function changed(before, after) {
  const out = [];
  for (const [p, sig] of after) if (before.get(p) !== sig) out.push(p);
  for (const p of before.keys()) if (!after.has(p)) out.push(p);
  return out;
}

/**
 * Watch `dirs` (relative to `root`) and call `onChange(relPath)` for every file that is written,
 * replaced, created or removed. `fs.watch` events come at once; the poll, every `interval` ms,
 * reports only what they missed. A path may still be reported more than once for one save (a
 * write in several chunks): callers debounce.
 * Returns `{ close() }`.
 */
export function watchTree(root, dirs, onChange, { interval = 250 } = {}) {
  let last = snapshot(root, dirs);
  const signature = (rel) => {
    try {
      const st = statSync(join(root, rel), { bigint: true });
      return st.isFile() ? `${st.ino}:${st.size}:${st.mtimeNs}` : null;
    } catch {
      return null;
    }
  };
  const fire = (rel) => {
    try {
      onChange(rel);
    } catch (err) {
      process.stderr.write(`[watch] ${rel}: ${err?.stack || err}\n`);
    }
  };
  const watchers = [];
  for (const d of dirs) {
    try {
      watchers.push(watch(join(root, d), { recursive: true }, (_ev, name) => {
        if (!name) return;
        const rel = join(d, String(name));
        // what fs.watch reported, the poll need not report again
        const sig = signature(rel);
        if (sig) last.set(rel, sig);
        else last.delete(rel);
        fire(rel);
      }));
    } catch {
      // no recursive fs.watch here (or the folder is missing): the poll alone still works
    }
  }
  const timer = setInterval(() => {
    const now = snapshot(root, dirs);
    const diff = changed(last, now);
    last = now;
    for (const rel of diff) fire(rel);
  }, interval);
  timer.unref?.();
  return {
    close() {
      clearInterval(timer);
      for (const w of watchers) w.close();
    },
  };
}
