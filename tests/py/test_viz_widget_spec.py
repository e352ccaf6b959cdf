"""One declaration per widget trait and per limit (rlf.viz.widget_spec): the anywidget traits, the
plain fallback, the kernel's checks and the JS views' spec all come from it."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from rlf.viz import BackupWidget, BanditWidget, GridWorldWidget, LearningCurveWidget
from rlf.viz.sessions import make_bandit_agent, strategy_list
from rlf.viz.widget_spec import VIEWS, WIDGET_SCHEMA, all_specs, spec_payload
from rlf.viz.widgets import HAVE_ANYWIDGET, GridWorldCore

from no_anywidget import run_without_anywidget

FIXTURE = Path(__file__).resolve().parents[1] / "fixtures" / "widget-spec.json"


def _walk(n):
    def run():
        for i in range(n):
            yield {"return": float(i)}
    return run


WIDGETS = {
    "gridworld": lambda: GridWorldWidget(seed=0, chunk=10),
    "backup": lambda: BackupWidget(model="three_state_chain"),
    "bandit": lambda: BanditWidget("eps", "bernoulli", means=[0.2, 0.8], seed=0),
    "curve": lambda: LearningCurveWidget(_walk(30)),
}


def test_the_js_fixture_is_the_python_table():
    assert FIXTURE.read_text(encoding="utf-8") == json.dumps(all_specs(), indent=1) + "\n", (
        "tests/fixtures/widget-spec.json is stale: .venv/bin/python -m rlf.viz.widget_spec tests/fixtures/widget-spec.json")
    assert set(all_specs()) == set(WIDGETS) == set(VIEWS)


@pytest.mark.parametrize("view", sorted(WIDGETS))
def test_every_synced_trait_is_declared_once_and_pushed_state_only_sets_declared_ones(view):
    w = WIDGETS[view]()
    declared = VIEWS[view].traits
    assert w.VIEW == view and w._rlf_view == view
    assert json.loads(w._rlf_spec) == spec_payload(view)
    assert set(w._state()) <= set(declared)
    if HAVE_ANYWIDGET:
        synced = set(w.traits(sync=True))
        assert set(declared) | {"_esm", "_rlf_view", "_rlf_spec"} <= synced
        for name, t in declared.items():
            assert w.trait_defaults(name) == t.default, name
    # a _state() key that is not in the table fails loudly instead of syncing nothing
    w._state = lambda: {"typo_trait": 1}
    with pytest.raises(AttributeError, match="undeclared traits"):
        w._push()


def test_each_part_the_view_redraws_lists_declared_traits():
    for view, spec in all_specs().items():
        assert spec["schema"] == WIDGET_SCHEMA
        for part, names in spec["parts"].items():
            assert set(names) <= set(VIEWS[view].traits), (view, part)


@pytest.mark.parametrize("name", ["alpha", "epsilon", "gamma"])
def test_the_gridworld_takes_exactly_the_slider_range(name):
    lim = VIEWS["gridworld"].limits[name]
    core = GridWorldCore(seed=0)
    for edge in (lim.min, lim.max):
        core.configure(**{name: edge})
        assert getattr(core, name) == edge
        assert getattr(GridWorldCore(seed=0, **{name: edge}), name) == edge
    w = GridWorldWidget(seed=0)
    for bad in (lim.min - lim.step / 2, lim.max + lim.step):
        w.handle({"cmd": "configure", name: bad})
        assert w.status == f"Not done: {name} must be in [{lim.min:g}, {lim.max:g}], got {bad:g}"
        with pytest.raises(ValueError, match=f"{name} must be in"):
            GridWorldCore(**{name: bad})


def test_the_alpha_and_gamma_ranges_are_the_sliders_and_not_the_old_python_ones():
    # before: the view's sliders started at alpha 0.01 and gamma 0.5, the kernel at 1e-4 and 0
    lims = VIEWS["gridworld"].limits
    assert (lims["alpha"].min, lims["gamma"].min) == (0.01, 0)
    with pytest.raises(ValueError, match=r"alpha must be in \[0.01, 1\]"):
        GridWorldCore(seed=0).configure(alpha=1e-3)
    assert GridWorldCore(seed=0, gamma=0.0).gamma == 0.0


def test_the_bandit_parameter_ranges_travel_with_the_strategy_list():
    limits = VIEWS["bandit"].limits
    for s in strategy_list():
        if s["id"] in limits:
            lim = limits[s["id"]]
            assert (s["min"], s["max"], s["step"]) == (lim.min, lim.max, lim.step)
            make_bandit_agent(s["id"], lim.min, "bernoulli")
            make_bandit_agent(s["id"], lim.max, "bernoulli")
            with pytest.raises(ValueError, match=f"{s['param']} must be in"):
                make_bandit_agent(s["id"], lim.max * 2 + 1, "bernoulli")
        else:
            assert "min" not in s and s["param"] is None


def test_the_smoothing_window_range_is_the_sliders():
    lim = VIEWS["curve"].limits["window"]
    w = LearningCurveWidget(_walk(30), window=lim.max)
    assert w.window == lim.max
    w.handle({"cmd": "configure", "window": lim.max + 1})
    assert w.status == f"Not done: the smoothing window must be {lim.min} to {lim.max} episodes, got {lim.max + 1}"


def test_without_anywidget_the_same_class_has_the_declared_defaults_and_spec():
    out = run_without_anywidget(
        "import json\nfrom rlf.viz import GridWorldWidget, BackupWidget\n"
        "from rlf.viz.widget_spec import VIEWS, spec_payload\n"
        "g, b = GridWorldWidget(seed=0), BackupWidget(model='three_state_chain')\n"
        "print(json.dumps([g.selected, g.running, g._rlf_view, json.loads(g._rlf_spec) == spec_payload('gridworld'),"
        " sorted(k for k in VIEWS['backup'].traits if not hasattr(b, k)), b._repr_mimebundle_() is not None]))\n"
    )
    assert json.loads(out) == [-1, False, "gridworld", True, [], True]


@pytest.mark.skipif(not HAVE_ANYWIDGET, reason="the widget protocol needs anywidget")
@pytest.mark.parametrize("view", sorted(WIDGETS))
def test_a_push_is_one_sync_message(view):
    # the front's hold_sync must win over the controls' no-op default (it did not: one message a trait)
    w = WIDGETS[view]()
    sent = []
    w.send_state = lambda key=None: sent.append(key if isinstance(key, str) else set(key or ()))
    w.status, w.ack = "changed", -5  # outside a push: a message each
    assert len(sent) == 2
    sent.clear()
    w._push()  # sets both back, and every other trait: one message
    assert len(sent) == 1 and {"status", "ack"} <= set(sent[0]), sent
