"""Which of a lesson's demonstration cells a grading run can leave out.

A lesson's author tags a plain code cell ``demo`` (MyST: ``:tags: [demo]``) when it only shows
something (a training of minutes, a comparison of variants, a plot) and nothing graded uses
what it computes. The grader then does not replay it, unless the submission needs it: a demo
cell is replayed when a cell replayed after it reads a name that the demo cell binds, or reads
a name (other than a module) that the demo cell also reads and so may have changed in place
(``agent.train()``, ``env.step(0)``). Answer cells are the student's code, so the test is made
again for every submission, on the plan the judge built (the trusted side): the kernel is only
sent a smaller list of cells to run, and a student cannot make the grader leave out anything
that is not tagged in the master.

It is a courtesy to honest work, not a defence: a student who hides a read from it (a name
built from strings, say) only loses the demo's values in their own run. Leaving cells out never
adds a point, and the judge checks the results as before.

The analysis over-approximates on purpose: every name a cell reads anywhere (also inside the
functions it defines) counts, and a cell that reaches the namespace by other means
(``globals()``, ``exec``, ``sys``, frames, ``get_ipython()``...) makes every demo cell replayed.
What it cannot see is a demo cell changing module state or files that a later cell reads;
keeping that out of demo cells is the author's part (AUTHORING.md), and the build checks that
every reference solution still earns full marks with the demo cells left out.

>>> cells = [
...     {"k": 0, "role": "context", "source": "import numpy as np\\nenv = make()"},
...     {"k": 1, "role": "context", "demo": True, "source": "curve = train(env, steps=10**6)"},
...     {"k": 2, "role": "answer", "source": "ans_a1 = 'B'\\ncheck('s1-a1', ans_a1)"},
... ]
>>> demo_decisions(cells)
{1: None}
>>> cells[2]["source"] = "ans_a1 = round(curve[-1], 2)"
>>> demo_decisions(cells)
{1: 'cell 2 reads curve'}
>>> cells[2]["source"] = "ans_a1 = env.unwrapped.state"
>>> demo_decisions(cells)
{1: 'cell 2 reads env'}
>>> cells[2]["source"] = "ans_a1 = globals()['curve']"
>>> demo_decisions(cells)
{1: 'cell 2 reaches the namespace dynamically (globals)'}
"""

from __future__ import annotations

import ast
import symtable
from dataclasses import dataclass

from rlf.grading.guard import neutralise_magics

__all__ = ["DEMO_TAG", "is_demo", "cell_names", "demo_decisions"]

#: the cell tag that marks a demonstration cell
DEMO_TAG = "demo"

# Ways to read or write the namespace that no Name node shows.
_DYNAMIC_NAMES = frozenset({"globals", "locals", "vars", "eval", "exec", "compile", "__import__",
                            "breakpoint", "get_ipython", "__builtins__", "__dict__"})
_DYNAMIC_ATTRS = frozenset({"__globals__", "f_globals", "f_locals", "f_back", "gi_frame", "cr_frame",
                            "ag_frame", "tb_frame", "__builtins__", "__subclasses__", "__closure__", "get_ipython"})
_DYNAMIC_MODULES = frozenset({"sys", "inspect", "gc", "ctypes", "builtins", "__main__", "importlib",
                              "traceback", "pyodide", "pyodide_js", "js", "IPython", "pickle", "marshal",
                              "types", "code", "pdb", "runpy"})


def is_demo(cell: dict) -> bool:
    """True for a cell tagged ``demo`` in its metadata."""
    tags = (cell.get("metadata") or {}).get("tags")
    return isinstance(tags, list) and DEMO_TAG in tags


@dataclass(frozen=True)
class CellNames:
    binds: frozenset  # names bound at module level (in any branch; ``global`` ones in functions too)
    reads: frozenset  # every name it reads from the namespace, at any point (functions' globals too)
    free: frozenset  # names read before the cell binds them: what must come from an earlier cell
    imports: frozenset  # names bound by import statements
    stores_into: frozenset  # names whose object the cell changes by item or attribute (x.a = 1, x[0] = 1)
    called_only: frozenset = frozenset()  # names the cell reads only to call them: f(x), never f.a or g(f)
    dynamic: str | None = None  # how the cell reaches the namespace beyond its names, if it does
    parsed: bool = True


_EMPTY = frozenset()


def cell_names(source: str) -> CellNames:
    r"""The names one cell binds and reads.

    >>> n = cell_names("import numpy as np\nfrom rlf import train\ndef f(x):\n    return np.sum(x) + k\ny = f(q)")
    >>> sorted(n.binds), sorted(n.free), sorted(n.imports)
    (['f', 'np', 'train', 'y'], ['k', 'q'], ['np', 'train'])
    >>> sorted(cell_names("for i in range(3):\n    total = i\nenv.seed = total").free)
    ['env', 'range']
    >>> sorted(cell_names("agent.q[0] = 1\nlog[k] = 2").stores_into)
    ['agent', 'log']
    >>> sorted(cell_names("y = f(x)\nz = g(1) + g.calls").called_only)
    ['f']
    >>> cell_names("import sys\nprint(sys.argv)").dynamic
    'import sys'
    >>> cell_names("%%time\nx = 1").binds   # a cell magic: the grader does not run it
    frozenset()
    """
    src, cell_magic = neutralise_magics(source or "")
    if cell_magic:
        return CellNames(_EMPTY, _EMPTY, _EMPTY, _EMPTY, _EMPTY)
    try:
        tree = ast.parse(src)
        top = symtable.symtable(src, "<cell>", "exec")
    except (SyntaxError, ValueError):
        # it raises before it runs anything
        return CellNames(_EMPTY, _EMPTY, _EMPTY, _EMPTY, _EMPTY, parsed=False)
    binds = {x.get_name() for x in top.get_symbols() if x.is_assigned() or x.is_imported()}
    refs = {x.get_name() for x in top.get_symbols() if x.is_referenced()}

    def nested(t):
        for ch in t.get_children():
            for x in ch.get_symbols():
                if x.is_declared_global() and x.is_assigned():
                    binds.add(x.get_name())
                if x.is_global() and x.is_referenced():
                    refs.add(x.get_name())
            nested(ch)

    nested(top)
    imports, stores_into = set(), set()
    first_load, first_store = {}, {}
    dynamic = None
    for node in ast.walk(tree):
        if isinstance(node, ast.Name):
            if node.id in _DYNAMIC_NAMES:
                dynamic = dynamic or node.id
            d = first_load if isinstance(node.ctx, ast.Load) else first_store
            d[node.id] = min(d.get(node.id, 10**9), node.lineno)
        elif isinstance(node, ast.AugAssign) and isinstance(node.target, ast.Name):
            first_load[node.target.id] = min(first_load.get(node.target.id, 10**9), node.lineno)
        elif isinstance(node, (ast.Attribute, ast.Subscript)):
            if isinstance(node, ast.Attribute) and node.attr in _DYNAMIC_ATTRS:
                dynamic = dynamic or f".{node.attr}"
            if isinstance(node.ctx, (ast.Store, ast.Del)):
                root = node.value
                while isinstance(root, (ast.Attribute, ast.Subscript)):
                    root = root.value
                if isinstance(root, ast.Name):
                    stores_into.add(root.id)
        elif isinstance(node, ast.Constant) and isinstance(node.value, str):
            if node.value in _DYNAMIC_ATTRS:  # getattr(f, "__globals__")
                dynamic = dynamic or repr(node.value)
        elif isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            first_store[node.name] = min(first_store.get(node.name, 10**9), node.lineno)
        elif isinstance(node, (ast.Import, ast.ImportFrom)):
            mod = node.module or "" if isinstance(node, ast.ImportFrom) else None
            for a in node.names:
                top_mod = (a.name if mod is None else mod).split(".")[0]
                if top_mod in _DYNAMIC_MODULES or getattr(node, "level", 0):
                    dynamic = dynamic or f"import {a.name if mod is None else mod}"
                if a.name == "*":
                    dynamic = dynamic or "import *"
                name = a.asname or a.name.split(".")[0]
                imports.add(name)
                first_store[name] = min(first_store.get(name, 10**9), node.lineno)
    free = {x for x in refs if x not in binds or first_load.get(x, 10**9) <= first_store.get(x, 10**9)}
    callees = {id(node.func) for node in ast.walk(tree) if isinstance(node, ast.Call)}
    other_use = {node.id for node in ast.walk(tree)
                 if isinstance(node, ast.Name) and isinstance(node.ctx, ast.Load) and id(node) not in callees}
    called = {node.func.id for node in ast.walk(tree) if isinstance(node, ast.Call) and isinstance(node.func, ast.Name)}
    return CellNames(frozenset(binds), frozenset(refs), frozenset(free), frozenset(imports),
                     frozenset(stores_into), frozenset(called - other_use), dynamic)


def demo_decisions(cells: list[dict], final_reads=(), label=lambda k: f"cell {k}") -> dict[int, str | None]:
    """For each demo cell of a plan (``{"k", "role", "source", "demo"}`` entries, in run order),
    ``None`` if the run can leave it out, else why it is replayed. ``final_reads``: names read
    after the last cell (the answers' variables and functions the judge collects); ``label``
    names a cell by its ``k`` in those reasons."""
    names = {c["k"]: cell_names(c.get("source", "")) for c in cells if c.get("role") not in ("calls", "text-answer")}
    for c in cells:
        n = names.get(c["k"])
        if n is not None and n.dynamic:
            why = f"{label(c['k'])} reaches the namespace dynamically ({n.dynamic.lstrip('.')})"
            return {d["k"]: why for d in cells if d.get("demo")}
    bound_anywhere = set().union(*(n.binds for n in names.values())) if names else set()
    imported = set().union(*(n.imports for n in names.values())) if names else set()
    needed: dict[str, int | None] = {name: None for name in final_reads}  # name -> a later reader
    decisions: dict[int, str | None] = {}
    for c in reversed(cells):
        k = c["k"]
        if c.get("role") == "calls":
            needed.setdefault(c.get("function") or "", k)
            continue
        n = names.get(k)
        if n is None:
            continue
        if c.get("demo"):
            # what it binds, and what it may change in place: objects of other cells it reads
            # (not imported modules, functions and classes, nor functions it only calls) or
            # writes into
            touched = n.binds | ((n.reads & bound_anywhere) - imported - n.called_only) | n.stores_into
            hit = sorted(name for name in touched if name in needed)
            if not hit:
                decisions[k] = None
                continue
            reader = needed[hit[0]]
            decisions[k] = (f"{label(reader)} reads {hit[0]}" if reader is not None
                            else f"the grader reads {hit[0]} after the last cell")
        # the student's cells count every name they read; the lesson's own (checked at build
        # time, with the demo cells left out) only the names they read before binding them
        for name in (n.reads if c.get("origin") == "submission" else n.free):
            needed[name] = k
    return dict(sorted(decisions.items()))
