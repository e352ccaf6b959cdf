// The tools' command lines, read by node:util's parseArgs in strict mode: an unknown option, an
// option without its value or an argument where none is taken is an error shown above the
// tool's usage, never taken for a file name nor passed over.
import { resolve } from "node:path";
import { fileURLToPath } from "node:url";
import { parseArgs } from "node:util";

/** A bad command line; the message is what the user is told above the usage. */
export class UsageError extends Error {}

// node:util's messages, shortened to what the user needs (the first line of any other one).
function plainMessage(err) {
  const quoted = /'([^']+)'/.exec(err.message)?.[1] ?? "";
  const option = quoted.split(" ")[0];
  if (err.code === "ERR_PARSE_ARGS_UNKNOWN_OPTION") return `unknown option ${option}`;
  if (err.code === "ERR_PARSE_ARGS_UNEXPECTED_POSITIONAL") return `unexpected argument ${quoted}`;
  if (err.code === "ERR_PARSE_ARGS_INVALID_OPTION_VALUE") {
    if (/does not take an argument/.test(err.message)) return `${option} takes no value`;
    if (/ambiguous/.test(err.message)) return `${option} needs a value (one starting with "-": ${option}=-…)`;
    return `${option} needs a value`;
  }
  return String(err.message).split("\n")[0];
}

/**
 * `argv` read against `options` (parseArgs's table: {name: {type, short, multiple}}), strictly:
 * {values, positionals}. `positionals` says whether arguments other than options are taken.
 * `--help` (`-h`) is always an option. A leading `--` is dropped (`node tools/cli.mjs grade -- …`
 * passes npm's through); a later one ends the options as usual. Throws a UsageError.
 *
 *   parseCommandLine(["--out", "x", "a.ipynb"], { options: { out: { type: "string" } }, positionals: true })
 *     -> { values: { out: "x" }, positionals: ["a.ipynb"] }
 */
export function parseCommandLine(argv, { options = {}, positionals = false } = {}) {
  const args = argv[0] === "--" ? argv.slice(1) : argv;
  try {
    const { values, positionals: rest } = parseArgs({ args, options: { help: { type: "boolean", short: "h" }, ...options },
      strict: true, allowPositionals: positionals });
    return { values: { ...values }, positionals: rest };
  } catch (err) {
    if (!String(err.code).startsWith("ERR_PARSE_ARGS")) throw err;
    throw new UsageError(plainMessage(err));
  }
}

/** Option `name`'s value as a number (undefined when it was not given); not a number: UsageError. */
export function numberOption(values, name) {
  if (values[name] === undefined) return undefined;
  const x = Number(values[name]);
  if (values[name].trim() === "" || !Number.isFinite(x)) throw new UsageError(`--${name} takes a number, not ${values[name]}`);
  return x;
}

/**
 * A CLI's options from `parse()`, or how it ends: for a UsageError, `error: …` and the usage on
 * stderr and {exit: code} (2, unless the CLI documents another); for `help` in the options, the
 * usage on stdout and {exit: 0}. Otherwise {opts}.
 */
export function parseOrUsage(parse, usage, code = 2) {
  let opts;
  try {
    opts = parse();
  } catch (err) {
    if (!(err instanceof UsageError)) throw err;
    process.stderr.write(`error: ${err.message}\n\n${usage}\n`);
    return { exit: code };
  }
  if (opts.help) {
    process.stdout.write(`${usage}\n`);
    return { exit: 0 };
  }
  return { opts };
}

/** True in the module that `node FILE` runs (pass its import.meta.url), false where it is imported. */
export const isMain = (url) => Boolean(process.argv[1]) && resolve(process.argv[1]) === fileURLToPath(url);
