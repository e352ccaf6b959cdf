"""The notebook widgets' synced state, declared once: ``rlf.viz.widget/1``.

For each view (``gridworld``, ``backup``, ``bandit``, ``curve``) :data:`VIEWS` names every trait
the kernel syncs with its type, its default and the parts of the view a change redraws, and the
limits of every slider. From this one table come

* the traitlets of the anywidget classes and the plain attributes of the classes without
  anywidget (:mod:`rlf.viz.widgets`),
* the checks the kernel applies to a setting (:meth:`Limit.check`),
* the JSON each widget sends its view in its ``_rlf_spec`` trait (:func:`spec_payload`): the
  view reads its redraw parts and slider ranges from it (``site/src/widgets/``; validated by
  ``validateWidgetSpec`` in ``site/src/viz/shared/schema.js``).

``tests/fixtures/widget-spec.json`` is :func:`all_specs` as text, for the JS tests
(``python -m rlf.viz.widget_spec tests/fixtures/widget-spec.json`` rewrites it).

>>> VIEWS["gridworld"].limits["gamma"].check("gamma", 0.9)
0.9
>>> VIEWS["gridworld"].limits["alpha"].check("alpha", 0.001)
Traceback (most recent call last):
...
ValueError: alpha must be in [0.01, 1], got 0.001
>>> spec_payload("curve")["limits"]["window"]
{'min': 1, 'max': 1000, 'step': 1}
"""

from __future__ import annotations

import json
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

__all__ = ["WIDGET_SCHEMA", "Trait", "Limit", "View", "VIEWS", "spec_payload", "all_specs"]

WIDGET_SCHEMA = "rlf.viz.widget/1"

KINDS = ("str", "int", "float", "bool", "list-str", "list-float")


@dataclass(frozen=True)
class Trait:
    """One synced trait."""

    kind: str
    """One of :data:`KINDS`."""
    default: Any
    """Its value before the first push."""
    redraws: tuple[str, ...] = ()
    """The parts of the view a change redraws (none: the view only reads it)."""


@dataclass(frozen=True)
class Limit:
    """The range of a setting: the kernel refuses a value outside it, the view's slider spans it."""

    min: float
    max: float
    step: float

    def check(self, name: str, value: Any) -> float:
        """``value`` as a float, or a ValueError that names the setting and the range."""
        v = float(value)
        if not self.min <= v <= self.max:  # also refuses nan
            raise ValueError(f"{name} must be in [{self.min:g}, {self.max:g}], got {v:g}")
        return v


@dataclass(frozen=True)
class View:
    """One widget view: its traits and the limits of its settings."""

    traits: dict[str, Trait]
    limits: dict[str, Limit] = field(default_factory=dict)


def _common(**traits: Trait) -> dict[str, Trait]:
    # every view: the commands answered (ack) and what the last one did or why it was refused
    return {**traits, "ack": Trait("int", 0, ("controls",)), "status": Trait("str", "", ("controls",))}


C = ("controls",)

VIEWS: dict[str, View] = {
    "gridworld": View(
        _common(
            payload=Trait("str", "", ("table",)),  # rlf.viz.q-table/1, as JSON text
            selected=Trait("int", -1, ("table",)),
            detail=Trait("str", "{}", ("detail",)),  # the selected state (with rlf.viz.backup/1)
            desc=Trait("list-str", []),
            episodes=Trait("int", 0, C),
            alpha=Trait("float", 0.1, C),
            epsilon=Trait("float", 0.1, C),
            gamma=Trait("float", 0.99, C),
            algorithm=Trait("str", "q_learning", C),
            running=Trait("bool", False, C),
            success=Trait("float", -1.0),
            chunk=Trait("int", 100, C),
        ),
        {"alpha": Limit(0.01, 1, 0.01), "epsilon": Limit(0, 1, 0.01), "gamma": Limit(0, 1, 0.01)},
    ),
    "backup": View(_common(
        v=Trait("list-float", [], ("picker",)),
        payload=Trait("str", "", ("diagram",)),  # rlf.viz.backup/1, as JSON text
        info=Trait("str", "{}", ("picker", "controls")),  # the MDP: shape, labels, actions, terminal
        sweeps=Trait("int", 0, C),
        state=Trait("int", 0, ("picker",)),
        kind=Trait("str", "v", C),
        action=Trait("int", 0, C),
        mode=Trait("str", "expectation", ("diagram",)),
        policy=Trait("str", "uniform", C),
    )),
    "bandit": View(
        _common(
            payload=Trait("str", "", ("arms",)),  # rlf.viz.bandit/1, as JSON text
            curves=Trait("str", "", ("curves",)),  # rlf.viz.learning-curve/1 of every strategy
            summary=Trait("str", "[]", ("curves",)),
            strategies=Trait("str", "[]", C),
            strategy=Trait("str", "ucb", C),
            param=Trait("float", -1.0, C),
            kind=Trait("str", "bernoulli"),
            revealed=Trait("bool", False, C),
            t=Trait("int", 0, C),
            running=Trait("bool", False, C),
        ),
        # the strategies' parameters (epsilon, UCB's c, Boltzmann's tau)
        {"eps": Limit(0, 1, 0.01), "ucb": Limit(0, 100, 0.01), "boltzmann": Limit(1e-3, 100, 0.001)},
    ),
    "curve": View(
        _common(
            payload=Trait("str", "", ("chart",)),  # rlf.viz.learning-curve/1, as JSON text
            last=Trait("str", "{}", C),
            episodes=Trait("int", 0, C),
            window=Trait("int", 20, C),
            chunk=Trait("int", 10, C),
            running=Trait("bool", False, C),
            finished=Trait("bool", False, C),
            can_reset=Trait("bool", False, C),
        ),
        {"window": Limit(1, 1000, 1)},
    ),
}
"""Every view's traits and limits (see the module docstring)."""


def _num(x: float) -> float | int:
    return int(x) if float(x).is_integer() else x


def spec_payload(view: str) -> dict:
    """What the view of ``view`` reads: ``{schema, view, parts: {part: [traits]}, limits}``."""
    v = VIEWS[view]
    parts: dict[str, list[str]] = {}
    for name, t in v.traits.items():
        for part in t.redraws:
            parts.setdefault(part, []).append(name)
    limits = {k: {"min": _num(lim.min), "max": _num(lim.max), "step": _num(lim.step)} for k, lim in v.limits.items()}
    return {"schema": WIDGET_SCHEMA, "view": view, "parts": parts, "limits": limits}


def all_specs() -> dict:
    """Every view's :func:`spec_payload`, keyed by view (the JS tests' fixture)."""
    return {name: spec_payload(name) for name in VIEWS}


def _check_table() -> None:
    for name, v in VIEWS.items():
        for k, t in v.traits.items():
            assert t.kind in KINDS, (name, k, t.kind)
        for k, lim in v.limits.items():
            assert lim.min <= lim.max and lim.step > 0 and math.isfinite(lim.max), (name, k)


_check_table()

if __name__ == "__main__":  # python -m rlf.viz.widget_spec <file>
    Path(sys.argv[1]).write_text(json.dumps(all_specs(), indent=1) + "\n", encoding="utf-8")
