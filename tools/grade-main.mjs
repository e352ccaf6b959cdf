#!/usr/bin/env node
// `node tools/grade-main.mjs ARGS`: the grader alone, without `npm run grade`'s set-up and build
// (what tools/cli.mjs does first); for tests and for machines where the site is built already.
import { runGradeCli } from "./grade.mjs";

process.exit(await runGradeCli(process.argv.slice(2)));
