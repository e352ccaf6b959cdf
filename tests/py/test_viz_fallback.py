"""Static fallbacks (text, matplotlib) and the notebook display bundle."""

import base64
import json
import sys
import types
from pathlib import Path

import pytest

from rlf.viz import (MIME_TYPE, LiveView, mime_bundle, show, show_q_table, to_matplotlib,
                     to_png, to_text)

FIXTURES = Path(__file__).resolve().parents[1] / "fixtures" / "viz"
ALL = sorted(p.stem for p in FIXTURES.glob("*.json"))


def load(name):
    return json.loads((FIXTURES / f"{name}.json").read_text())


@pytest.mark.parametrize("name", ALL)
def test_to_text_mentions_the_numbers(name):
    p = load(name)
    text = to_text(p)
    assert text.strip()
    if p["schema"] == "rlf.viz.backup/1":
        assert f"{p['variants']['expectation']['result']:.4f}".rstrip("0") in text
    if p["schema"] == "rlf.viz.q-table/1":
        assert "terminal" in text


def test_q_table_text_shows_grid():
    text = to_text(load("q-table-frozenlake"))
    lines = text.splitlines()
    assert len(lines) == 5 and "G terminal" in lines[-1] and "0.64↓" in lines[-1]


def test_q_table_walls_say_wall_not_terminal():
    # a GridWorld wall ("#") arrives terminal (the model keeps it as an unreachable index)
    from rlf.envs import GridWorld, tabular_model
    from rlf.viz import q_table_payload

    env = GridWorld(["S#G"])
    model = tabular_model(env)
    p = q_table_payload(__import__("numpy").zeros((3, 4)), shape=(1, 3), terminal=model.terminal,
                        cell_labels=["S", "#", "G"])
    assert p["terminal"] == [False, True, True]
    text = to_text(p)
    assert "# wall" in text and "G terminal" in text and "# terminal" not in text
    fig = to_matplotlib(p)
    words = [t.get_text() for ax in fig.axes for t in ax.texts]
    assert "#\nwall" in words and "G\nterminal" in words


@pytest.mark.parametrize("name", [n for n in ALL if n != "learning-curve-delta"])
def test_to_matplotlib_returns_figure(name):
    from matplotlib.figure import Figure

    fig = to_matplotlib(load(name))
    assert isinstance(fig, Figure) and fig.axes


def test_png_and_delta_has_no_figure():
    png = to_png(load("backup-v-tiny"), dpi=40)
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    with pytest.raises(ValueError, match="no static figure"):
        to_matplotlib(load("learning-curve-delta"))


def test_mime_bundle_and_show_with_injected_publisher():
    calls = []
    p = load("bandit-thompson")
    show(p, publish=lambda data, **kw: calls.append((data, kw)), display_id="x")
    data, kw = calls[0]
    assert data[MIME_TYPE] is p and data["text/plain"] == to_text(p)
    assert base64.b64decode(data["image/png"])[:4] == b"\x89PNG"
    assert kw["transient"] == {"display_id": "x"} and "update" not in kw
    assert kw["metadata"][MIME_TYPE]["schema"] == "rlf.viz.bandit/1"
    assert "image/png" not in mime_bundle(p, png=False)


def test_show_uses_ipython_lazily(monkeypatch):
    calls = []
    display_mod = types.ModuleType("IPython.display")
    display_mod.publish_display_data = lambda data, **kw: calls.append(data)
    monkeypatch.setitem(sys.modules, "IPython", types.ModuleType("IPython"))
    monkeypatch.setitem(sys.modules, "IPython.display", display_mod)
    show(load("learning-curve-delta"))
    assert calls and MIME_TYPE in calls[0]


def test_show_q_table_from_env_like():
    import numpy as np

    class Env:  # FrozenLake-like: .unwrapped.desc is an array of bytes
        desc = np.asarray([list("SF"), list("HG")], dtype="c")

        @property
        def unwrapped(self):
            return self

    calls = []
    show_q_table(np.ones((4, 4)), Env(), png=False, publish=lambda d, **kw: calls.append(d))
    p = calls[0][MIME_TYPE]
    assert p["shape"] == [2, 2] and p["cell_labels"] == ["S", "F", "H", "G"]
    assert p["terminal"] == [False, False, True, True]


def test_live_view_streams_deltas_and_full_payloads():
    sent = []
    view = LiveView(every=3, window=2, publish=lambda d, **kw: sent.append((d, kw)))
    for ep in range(9):
        view.log(**{"return": float(ep)})
    schemas = [d[MIME_TYPE]["schema"] for d, _ in sent]
    assert schemas == ["rlf.viz.learning-curve/1"] + ["rlf.viz.learning-curve-delta/1"] * 2
    assert all(kw["transient"]["display_id"] == view.display_id for _, kw in sent)
    assert [kw.get("update", False) for _, kw in sent] == [False, True, True]
    assert sent[2][0][MIME_TYPE]["streams"]["return"]["x"] == [7, 8, 9]
    assert sent[2][0][MIME_TYPE]["streams"]["return"]["running_mean"] == [5.5, 6.5, 7.5]
    view.log(**{"return": 1.0, "loss": 0.5})  # new stream -> full payload on next flush
    view.flush()
    assert sent[-1][0][MIME_TYPE]["schema"] == "rlf.viz.learning-curve/1"
    view.close(png=False)
    last = sent[-1][0][MIME_TYPE]
    assert last["schema"] == "rlf.viz.learning-curve/1" and len(last["streams"][0]["y"]) == 10
    assert sent[-1][1]["update"] is True
    view.update(load("q-table-frozenlake"), force=True)
    assert sent[-1][0][MIME_TYPE]["schema"] == "rlf.viz.q-table/1"
