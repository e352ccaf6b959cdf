"""Drivers: how the grader exercises student code that is not one function call.

A coding exercise with ``driver: "rlf.grading.drivers:gridworld_transitions"`` is run as
``driver(StudentThing, *case_args, **case_kwargs)`` in the student's interpreter, and what
the driver returns (plain data) is compared by the judge with the solver's reference
result.  Drivers hold no expected values; they only say what to call and what to record.

>>> class Line:
...     def __init__(self, layout, **kw):
...         self.s = 0
...     def reset(self):
...         self.s = 0
...         return 0
...     def step(self, a):
...         self.s = min(self.s + 1, 2)
...         return self.s, -1.0, self.s == 2, {}
>>> out = gridworld_transitions(Line, ["S.G"])
>>> out["start"], out["steps"][:2]
(0, [[0, 0, 1, -1.0, False], [0, 1, 1, -1.0, False]])
"""

from __future__ import annotations

__all__ = ["gridworld_transitions"]


def gridworld_transitions(cls, layout, **kw) -> dict:
    """Build ``cls(layout, **kw)``, record ``reset()``, then for every state that is not a
    wall (``#``) or the goal (``G``) and every action 0-3: put the agent there (``env.s``),
    ``step`` once and record ``[s, a, s', r, done]``."""
    env = cls(list(layout), **kw)
    start = int(env.reset())
    flat = "".join(layout)
    steps = []
    for s, ch in enumerate(flat):
        if ch in "#G":
            continue
        for a in range(4):
            env.s = s
            s2, r, done, _info = env.step(a)
            steps.append([int(s), a, int(s2), float(r), bool(done)])
    return {"start": start, "steps": steps}
