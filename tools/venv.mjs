// Where the course's Python lives: the virtual environment tools/cli.mjs makes (`.venv`, with
// the pinned tools of tools/requirements.txt). Every tool and test that runs Python names it
// through here.
import { join } from "node:path";

export const VENV = join(import.meta.dirname, "..", ".venv");

/** The python of the virtual environment `venv` (default: the course's .venv). */
export const venvPython = (venv = VENV) => join(venv, "bin", "python");
