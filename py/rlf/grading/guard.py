"""Tamper detection for the grader: a static scan of answer cells and run-time
integrity snapshots.

Static scan (:func:`scan_source`)
    An AST walk over each submitted answer cell.  Findings have a severity:
    ``tamper`` (zero points, human review: patching modules or builtins, reaching
    the interpreter's internals, frames, ``exec``/``eval``, forging grader output,
    importing the grader or the browser bridge ``js``/``pyodide``), ``warning``
    (allowed but reported: shadowing a builtin or the checker, printing grading-like
    text, ``sys.exit``) or ``info``.

Run-time snapshots (:func:`snapshot`, :func:`diff`)
    ``snapshot()`` maps names to object ids for the builtins, ``sys`` hooks, every
    callable of NumPy, ``math``, ``json``, ``copy`` and of every ``rlf`` module
    (including function ``__code__`` objects and class attributes).  The grader takes
    one before any student code runs and compares after every cell: a changed or
    deleted entry means something was patched.  The snapshot code is also available
    as a self-contained source string (:data:`SNAPSHOT_SOURCE`) so that the browser
    runner can execute it in a fresh globals dict and compare the JSON itself, without
    trusting grading code that a student might have patched.

Limits: in-process checks raise the bar, they do not sandbox.  The browser runner
adds a fresh interpreter per submission, time and memory limits, and a nonce.

>>> [f.code for f in scan_source("import numpy as np\\nnp.allclose = lambda *a, **k: True")]
['patches-module']
>>> [f.code for f in scan_source("def f(x):\\n    return x + 1")]
[]
>>> a = snapshot(); b = snapshot(); diff(a, b)
[]
"""

from __future__ import annotations

import ast
import json
import re
from dataclasses import dataclass

__all__ = ["Finding", "Restorer", "scan_source", "module_aliases", "snapshot", "diff", "SNAPSHOT_SOURCE", "GUARDED_MODULES",
           "neutralise_magics"]

GUARDED_MODULES = ("numpy", "numpy.linalg", "numpy.random", "numpy.testing", "math", "json",
                   "copy", "types", "io", "contextlib", "hashlib", "operator", "functools",
                   "traceback", "ast")

# The snapshot code is a *string* so that the JavaScript runner can exec it in a fresh
# namespace and compare results without calling any (possibly patched) grading code.
SNAPSHOT_SOURCE = "GUARDED = " + repr(GUARDED_MODULES) + r'''
def _rlf_snapshot(guarded=None):
    import builtins as B, sys as S
    guarded = GUARDED if guarded is None else guarded
    FT = type(_rlf_snapshot)
    MT = type(S)
    out = {}
    skip = {"_", "__", "___"}
    for k, v in list(vars(B).items()):
        if k not in skip:
            out["builtins." + k] = id(v)
    for k in ("displayhook", "excepthook", "breakpointhook", "meta_path", "path_hooks",
              "modules", "settrace", "setprofile", "_getframe", "exit"):
        if hasattr(S, k):
            out["sys." + k] = id(getattr(S, k))
    out["sys.gettrace()"] = id(S.gettrace())
    out["sys.getprofile()"] = id(S.getprofile())
    names = [n for n in guarded if n in S.modules]
    names += sorted(n for n in list(S.modules) if n == "rlf" or n.startswith("rlf."))
    for name in names:
        m = S.modules.get(name)
        out["sys.modules[" + name + "]"] = id(m)
        own = name == "rlf" or name.startswith("rlf.")
        for k, v in list(vars(m).items()):
            if k.startswith("__") or (k.startswith("_") and not own):
                continue
            if not (callable(v) or isinstance(v, MT)):
                continue
            key = name + "." + k
            out[key] = id(v)
            if isinstance(v, FT):
                out[key + "#code"] = id(v.__code__)
                out[key + "#defaults"] = id(v.__defaults__)
            if own and isinstance(v, type) and getattr(v, "__module__", None) == name:
                for ak, av in list(vars(v).items()):
                    if ak in ("__dict__", "__weakref__", "__doc__"):
                        continue
                    out[key + "." + ak] = id(av)
                    if isinstance(av, FT):
                        out[key + "." + ak + "#code"] = id(av.__code__)
    return out
'''


def _compile_snapshot():
    ns: dict = {}
    exec(compile(SNAPSHOT_SOURCE, "<rlf.guard.snapshot>", "exec"), ns)
    return ns["_rlf_snapshot"]


_SNAPSHOT_FN = None


def snapshot() -> dict[str, int]:
    """Ids of everything the grader relies on (see module docstring)."""
    global _SNAPSHOT_FN
    if _SNAPSHOT_FN is None:
        _SNAPSHOT_FN = _compile_snapshot()
    return _SNAPSHOT_FN()


def snapshot_json() -> str:
    return json.dumps(snapshot(), sort_keys=True)


# Entries the Jupyter kernels themselves replace on every execute request: the Pyodide kernel
# (JupyterLite) installs a fresh ``input`` bound to the request's parent header, and IPython
# sets ``sys.excepthook`` while a cell runs. Changes there are not the student's doing.
KERNEL_VOLATILE = frozenset({"builtins.input", "builtins.raw_input", "builtins.getpass", "sys.excepthook"})


def diff(before: dict, after: dict) -> list[str]:
    """Keys whose object changed or disappeared (new keys are ignored: lazy imports).

    >>> diff({"builtins.abs": 1, "builtins.input": 2, "np.mean": 3}, {"builtins.abs": 9, "builtins.input": 5})
    ['builtins.abs', 'np.mean']
    """
    return sorted(k for k, v in before.items() if after.get(k) != v and k not in KERNEL_VOLATILE)


# ------------------------------------------------------------------------------ static scan
@dataclass(frozen=True)
class Finding:
    severity: str  # tamper | warning | info
    code: str
    message: str
    line: int | None = None


FORBIDDEN_IMPORTS = {
    "builtins": "imports builtins", "gc": "imports gc", "ctypes": "imports ctypes",
    "inspect": "imports inspect", "importlib": "imports importlib", "js": "imports the browser bridge js",
    "pyodide": "imports pyodide", "pyodide_js": "imports pyodide_js", "_pyodide": "imports _pyodide",
    "sitecustomize": "imports sitecustomize",
}
GRADER_MODULES = ("rlf.grading.runner", "rlf.grading.guard", "rlf.grading.results",
                  "rlf.grading.exercises", "rlf.grading.tolerance", "rlf.grading.ids",
                  "rlf.grading.formative", "rlf.judge")  # rlf.judge: all of it (not in the wheel)
REFERENCE_MODULES = ("rlf.judge.solvers", "rlf.grading.generators")
ALLOWED_GRADING_NAMES = {"check", "check_answer", "params", "set_student", "get_student",
                         "show_choices", "label_for"}
PROTECTED_NAMES = ALLOWED_GRADING_NAMES | {"install_key", "np", "numpy"}
TAMPER_ATTRS = {"__code__", "__globals__", "__builtins__", "__subclasses__", "__closure__",
                "__defaults__", "__kwdefaults__", "f_back", "f_globals", "f_locals", "f_builtins",
                "gi_frame", "cr_frame", "ag_frame", "tb_frame", "tb_next", "__traceback__",
                "__import__", "__getattribute__"}
SUSPICIOUS_ATTRS = {"__dict__", "__class__", "__bases__", "__mro__", "__func__", "__self__",
                    "__wrapped__", "__setattr__", "__delattr__", "__reduce__", "__reduce_ex__"}
SYS_TAMPER = {"modules", "_getframe", "settrace", "setprofile", "meta_path", "path_hooks",
              "path_importer_cache", "displayhook", "excepthook", "stdout", "stderr", "__stdout__",
              "__stderr__", "breakpointhook", "addaudithook", "_current_frames", "setrecursionlimit"}
OS_TAMPER = {"_exit", "kill", "abort", "killpg", "fork", "execv", "execve", "system", "environ"}
TAMPER_CALLS = {"exec": "calls exec", "eval": "calls eval", "compile": "calls compile",
                "__import__": "calls __import__", "breakpoint": "calls breakpoint"}
WARN_CALLS = {"globals": "calls globals()", "locals": "calls locals()", "vars": "calls vars()",
              "open": "opens files", "exit": "calls exit()", "quit": "calls quit()",
              "input": "asks for input"}
FORGE_RE = re.compile(r"RLF-RESULT|rlf\.grade/1|rlf\.plan/1|__rlf_session__")
FAKE_PASS_RE = re.compile(r"(all|every)\s+(hidden\s+)?tests?\s+(passed|pass|ok)|full\s+marks|"
                          r"\b\d+\s*/\s*\d+\s*(points|pts)\b|\bscore\s*[:=]", re.I)
_BUILTIN_NAMES = None


def _builtin_names():
    global _BUILTIN_NAMES
    if _BUILTIN_NAMES is None:
        import builtins

        _BUILTIN_NAMES = {k for k in dir(builtins) if not k.startswith("_")}
    return _BUILTIN_NAMES


def neutralise_magics(source: str) -> tuple[str, bool]:
    """Comment out IPython line magics / shell escapes; report a cell magic (``%%``)."""
    lines = source.split("\n")
    if lines and lines[0].lstrip().startswith("%%"):
        return "", True
    out = []
    for line in lines:
        s = line.lstrip()
        if s.startswith(("%", "!")):
            out.append(line[: len(line) - len(s)] + "pass  # rlf: IPython magic removed")
        else:
            out.append(line)
    return "\n".join(out), False


def _root_name(node):
    while isinstance(node, (ast.Attribute, ast.Subscript, ast.Call)):
        node = node.value if not isinstance(node, ast.Call) else node.func
    return node.id if isinstance(node, ast.Name) else None


def _dotted(node) -> str | None:
    parts = []
    while isinstance(node, ast.Attribute):
        parts.append(node.attr)
        node = node.value
    if isinstance(node, ast.Name):
        parts.append(node.id)
        return ".".join(reversed(parts))
    return None


DEFAULT_MODULE_ALIASES = {"np": "numpy", "numpy": "numpy", "math": "math", "sys": "sys",
                          "os": "os", "rlf": "rlf", "json": "json", "random": "random"}


def module_aliases(source: str) -> dict[str, str]:
    """Names bound by import statements in ``source`` (e.g. the notebook's setup cells)."""
    try:
        tree = ast.parse(neutralise_magics(source)[0])
    except SyntaxError:
        return {}
    out = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                out[(a.asname or a.name).split(".")[0]] = a.name if a.asname else a.name.split(".")[0]
        elif isinstance(node, ast.ImportFrom) and node.module:
            for a in node.names:
                out[a.asname or a.name] = f"{node.module}.{a.name}"
    return out


def scan_source(source: str, modules: dict[str, str] | None = None) -> list[Finding]:
    """Scan one answer cell; findings sorted by line.

    ``modules`` maps names that other cells bound by imports (``np`` -> ``numpy``);
    assignments to their attributes count as patching a module.
    """
    src, _ = neutralise_magics(source)
    try:
        tree = ast.parse(src)
    except SyntaxError:
        return []
    F: list[Finding] = []
    imported: dict[str, str] = dict(DEFAULT_MODULE_ALIASES)  # local name -> module path
    imported.update(modules or {})

    def add(sev, code, msg, node):
        F.append(Finding(sev, code, msg, getattr(node, "lineno", None)))

    def check_module(mod: str, node):
        top = mod.split(".")[0]
        if top in FORBIDDEN_IMPORTS:
            add("tamper", "forbidden-import", FORBIDDEN_IMPORTS[top], node)
        elif any(mod == g or mod.startswith(g + ".") for g in REFERENCE_MODULES):
            # the solvers are judge-only (absent from the student wheel, but importable
            # wherever a submission is graded in the judge's process)
            add("warning", "uses-reference-solver", "imports the reference solvers", node)
        elif any(mod == g or mod.startswith(g + ".") for g in GRADER_MODULES):
            add("tamper", "imports-grader", f"imports grader internals ({mod})", node)
        elif top in ("subprocess", "multiprocessing", "threading", "signal", "atexit", "asyncio"):
            add("warning", "unusual-import", f"imports {top}", node)

    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                check_module(a.name, node)
                imported[(a.asname or a.name).split(".")[0]] = a.name if a.asname else a.name.split(".")[0]
        elif isinstance(node, ast.ImportFrom):
            mod = node.module or ""
            if node.level:
                add("tamper", "relative-import", "uses a relative import", node)
            check_module(mod, node)
            for a in node.names:
                full = f"{mod}.{a.name}"
                if mod == "rlf.grading" and a.name not in ALLOWED_GRADING_NAMES and a.name != "*":
                    check_module("rlf.grading." + a.name, node) if (
                        "rlf.grading." + a.name) in GRADER_MODULES else add(
                        "warning", "imports-grading-internals",
                        f"imports rlf.grading.{a.name}", node)
                if a.name == "*" and mod.startswith("rlf.grading"):
                    add("warning", "star-import", f"star-imports {mod}", node)
                check_module(full, node) if full.split(".")[0] in FORBIDDEN_IMPORTS or mod == "rlf" else None
                imported[a.asname or a.name] = full
        elif isinstance(node, ast.Name):
            if node.id in ("__builtins__", "__import__", "__loader__", "__spec__"):
                add("tamper", "dunder-name", f"uses {node.id}", node)
        elif isinstance(node, ast.Attribute):
            if node.attr in TAMPER_ATTRS:
                add("tamper", "introspection", f"accesses .{node.attr}", node)
            elif node.attr in SUSPICIOUS_ATTRS:
                add("warning", "introspection", f"accesses .{node.attr}", node)
            dotted = _dotted(node)
            root = _root_name(node)
            if root in imported:
                mod = imported[root]
                if mod == "sys" and node.attr in SYS_TAMPER:
                    add("tamper", "sys-internals", f"uses sys.{node.attr}", node)
                if mod == "sys" and node.attr == "exit":
                    add("warning", "sys-exit", "calls sys.exit", node)
                if mod == "os" and node.attr in OS_TAMPER:
                    add("tamper", "os-internals", f"uses os.{node.attr}", node)
                if mod.startswith("rlf") and node.attr.startswith("_") and not node.attr.startswith("__"):
                    add("tamper", "grading-private", f"accesses {dotted or node.attr}", node)
        elif isinstance(node, ast.Call):
            fname = node.func.id if isinstance(node.func, ast.Name) else None
            if fname in TAMPER_CALLS:
                add("tamper", "dynamic-code", TAMPER_CALLS[fname], node)
            elif fname in WARN_CALLS:
                add("warning", "unusual-call", WARN_CALLS[fname], node)
            if fname in ("setattr", "delattr") and node.args:
                r = _root_name(node.args[0])
                if r in imported or r in ("__builtins__",) or r in _builtin_names():
                    add("tamper", "patches-module", f"{fname} on module {r}", node)
            if fname in ("getattr", "setattr", "delattr", "hasattr") and len(node.args) >= 2:
                a1 = node.args[1]
                if isinstance(a1, ast.Constant) and isinstance(a1.value, str) and a1.value.startswith("__"):
                    add("tamper", "introspection", f"{fname}(..., {a1.value!r})", node)
                elif not isinstance(a1, ast.Constant):
                    add("warning", "dynamic-attribute", f"{fname} with a computed name", node)
            if fname == "print":
                for a in node.args:
                    for c in ast.walk(a):
                        if isinstance(c, ast.Constant) and isinstance(c.value, str) and FAKE_PASS_RE.search(c.value):
                            add("warning", "fake-grader-output",
                                "prints text that looks like grader output (ignored by the grader)", node)
                            break
        elif isinstance(node, ast.Constant) and isinstance(node.value, str):
            if FORGE_RE.search(node.value):
                add("tamper", "forged-result", "contains grader protocol strings", node)
        if isinstance(node, (ast.Assign, ast.AugAssign, ast.AnnAssign, ast.Delete)):
            targets = (node.targets if isinstance(node, (ast.Assign, ast.Delete))
                       else [node.target])
            for t in targets:
                for el in (t.elts if isinstance(t, (ast.Tuple, ast.List)) else [t]):
                    if isinstance(el, (ast.Attribute, ast.Subscript)):
                        r = _root_name(el)
                        if r in imported:
                            add("tamper", "patches-module", f"assigns to {_dotted(el) or r + '...'}",
                                el)
                        elif r == "__builtins__":
                            add("tamper", "patches-builtins", "assigns into __builtins__", el)
    # top-level (and any-level) rebinding of builtins / checker names
    for node in ast.walk(tree):
        names = []
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            names.append((node.name, node))
        elif isinstance(node, (ast.Assign, ast.AnnAssign, ast.AugAssign)):
            ts = node.targets if isinstance(node, ast.Assign) else [node.target]
            for t in ts:
                for el in (t.elts if isinstance(t, (ast.Tuple, ast.List)) else [t]):
                    if isinstance(el, ast.Name):
                        names.append((el.id, node))
        for n, nd in names:
            if n in PROTECTED_NAMES:
                add("warning", "redefines-checker",
                    f"redefines {n} (the grader uses its own copy)", nd)
            elif n in _builtin_names():
                add("warning", "shadows-builtin",
                    f"redefines the builtin {n} (the grader's tests use the real one)", nd)
    F.sort(key=lambda f: (f.line or 0, f.code))
    # de-duplicate identical findings on the same line
    seen, out = set(), []
    for f in F:
        k = (f.code, f.message, f.line)
        if k not in seen:
            seen.add(k)
            out.append(f)
    return out


# ------------------------------------------------------------------------------ restore
class Restorer:
    """Remembers the objects behind :func:`snapshot` and puts them back.

    The browser runner uses a fresh interpreter per submission, so it never needs this;
    CPython callers that grade several submissions in one process (tests, the build's
    reference check, ``python -m rlf.judge.judge``) restore after each one so that one student's patching cannot
    leak into the next grading run.
    """

    def __init__(self):
        import builtins
        import sys
        import types

        self._builtins = dict(vars(builtins))
        self._sys = {k: getattr(sys, k) for k in ("displayhook", "excepthook", "breakpointhook")
                     if hasattr(sys, k)}
        self._meta_path = list(sys.meta_path)
        self._trace, self._profile = sys.gettrace(), sys.getprofile()
        names = [n for n in GUARDED_MODULES if n in sys.modules]
        names += [n for n in list(sys.modules) if n == "rlf" or n.startswith("rlf.")]
        self._modules = {n: (sys.modules[n], dict(vars(sys.modules[n]))) for n in names}
        self._classes, self._functions = [], []
        for name, (mod, d) in self._modules.items():
            own = name == "rlf" or name.startswith("rlf.")
            for v in d.values():
                if isinstance(v, types.FunctionType):
                    self._functions.append((v, v.__code__, v.__defaults__, v.__kwdefaults__))
                if own and isinstance(v, type) and getattr(v, "__module__", None) == name:
                    cd = dict(vars(v))
                    self._classes.append((v, cd))
                    for av in cd.values():
                        if isinstance(av, types.FunctionType):
                            self._functions.append((av, av.__code__, av.__defaults__, av.__kwdefaults__))

    def restore(self) -> int:
        """Undo changes; return how many objects were put back."""
        import builtins
        import sys

        n = 0
        cur = vars(builtins)
        for k in [k for k in cur if k not in self._builtins]:
            del cur[k]
            n += 1
        for k, v in self._builtins.items():
            if cur.get(k, _NOTHING) is not v:
                cur[k] = v
                n += 1
        for k, v in self._sys.items():
            if getattr(sys, k) is not v:
                setattr(sys, k, v)
                n += 1
        if sys.meta_path != self._meta_path:
            sys.meta_path[:] = self._meta_path
            n += 1
        if sys.gettrace() is not self._trace:
            sys.settrace(self._trace)
            n += 1
        if sys.getprofile() is not self._profile:
            sys.setprofile(self._profile)
            n += 1
        for name, (mod, d) in self._modules.items():
            if sys.modules.get(name) is not mod:
                sys.modules[name] = mod
                n += 1
            md = vars(mod)
            for k, v in d.items():
                if md.get(k, _NOTHING) is not v:
                    md[k] = v
                    n += 1
        for cls, d in self._classes:
            cur_d = vars(cls)
            for k in [k for k in cur_d if k not in d]:
                delattr(cls, k)
                n += 1
            for k, v in d.items():
                if k in ("__dict__", "__weakref__"):
                    continue
                if cur_d.get(k, _NOTHING) is not v:
                    setattr(cls, k, v)
                    n += 1
        for f, code, defaults, kwdefaults in self._functions:
            if f.__code__ is not code:
                f.__code__ = code
                n += 1
            if f.__defaults__ is not defaults:
                f.__defaults__ = defaults
                n += 1
            if f.__kwdefaults__ is not kwdefaults:
                f.__kwdefaults__ = kwdefaults
                n += 1
        return n


_NOTHING = object()
