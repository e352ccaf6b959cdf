"""rlf.viz.GridWorldWidget in CPython: the learner, the commands the view sends, the state it
pushes, and the fallback without anywidget. The browser side is tests/e2e/widgets.spec.mjs."""

from __future__ import annotations

import asyncio
import json
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

from rlf.envs import FastFrozenLake
from rlf.tabular import EpsilonGreedy, td_control
from rlf.viz import GridWorldWidget
from rlf.viz.widgets import HAVE_ANYWIDGET, GridWorldCore, widget_esm

from no_anywidget import run_without_anywidget

ROOT = Path(__file__).resolve().parents[2]


def test_chunks_continue_one_run_and_replay_rebuilds_it():
    core = GridWorldCore(seed=11)
    core.train(300)
    core.train(1)
    core.train(99)
    assert core.episodes == 400 and core.chunks == [300, 1, 99] and len(core.returns) == 400
    # the same chunks through the public API, by hand: what the widget does is td_control
    env, rng, q = FastFrozenLake(), np.random.default_rng(11), np.zeros((16, 4))
    for k, n in enumerate([300, 1, 99]):
        q = td_control(env, n, alpha=0.1, gamma=0.99, explorer=EpsilonGreedy(0.1, tie_break="random"),
                       q0=q, seed=11 if k == 0 else None, rng=rng).q
    assert np.array_equal(core.q, q)
    assert q.max() > 0.1  # it learned something in 400 episodes
    again = GridWorldCore(seed=11)
    again.replay(core.chunks)
    assert np.array_equal(again.q, core.q) and again.steps == core.steps


def test_a_setting_retrains_the_same_chunks():
    core = GridWorldCore(seed=2)
    core.replay([200, 200])
    before = core.q.copy()
    assert core.configure(alpha=0.5) is True
    assert core.episodes == 400 and not np.array_equal(core.q, before)
    ref = GridWorldCore(seed=2, alpha=0.5)
    ref.replay([200, 200])
    assert np.array_equal(core.q, ref.q)
    assert core.configure(alpha=0.5) is False  # nothing changed: no retraining
    assert core.configure(algorithm="sarsa") is True
    sarsa = GridWorldCore(seed=2, alpha=0.5, algorithm="sarsa")
    sarsa.replay([200, 200])
    assert np.array_equal(core.q, sarsa.q) and not np.array_equal(core.q, ref.q)
    with pytest.raises(ValueError, match="algorithm must be one of"):
        core.configure(algorithm="td_lambda")
    with pytest.raises(ValueError, match="epsilon must be in"):
        core.configure(epsilon=1.5)


def test_select_is_the_model_backup_of_the_greedy_action():
    core = GridWorldCore(seed=5)
    core.train(500)
    d = core.select(14)
    a = int(np.argmax(core.q[14]))
    target = sum(p * (r + (0 if done else 0.99 * core.q[s2].max())) for p, s2, r, done in core.env.P[14][a])
    assert d["action"] == a and d["q"] == core.q[14].tolist()
    assert d["target"] == pytest.approx(target, abs=1e-15) and d["error"] == pytest.approx(target - core.q[14, a])
    assert d["backup"]["schema"] == "rlf.viz.backup/1"
    assert d["backup"]["variants"]["optimality"]["result"] == pytest.approx(target, abs=1e-3)
    assert core.select(5)["terminal"] is True  # a hole
    with pytest.raises(ValueError):
        core.select(16)


def test_paint_rebuilds_the_env_and_refuses_what_would_break_it():
    core = GridWorldCore(seed=0)
    core.train(10)
    core.paint(6, "H")
    assert core.desc == ["SFFF", "FHHH", "FFFH", "HFFG"] and core.episodes == 0
    assert core.env.desc[1].tobytes() == b"FHHH" and 6 in core.terminal
    assert core.env.P[2][1][0][1] in (1, 6, 3)  # slipping from 2 can now fall into the hole at 6
    for state, letter, msg in [(0, "H", "start cell"), (15, "F", "at least one goal"), (3, "X", "paint with"),
                               (99, "H", "not on the")]:
        with pytest.raises(ValueError, match=msg):
            core.paint(state, letter)


def test_the_view_commands_and_what_the_view_gets():
    w = GridWorldWidget(seed=3, chunk=50)
    w.handle({"cmd": "train"})
    w.handle({"cmd": "step"})
    w.handle({"cmd": "select", "state": 10})
    assert w.episodes == 51 and w.core.chunks == [50, 1] and w.ack == 3
    payload = json.loads(w.payload)  # the q-table payload as JSON text (nulls kept)
    assert payload["schema"] == "rlf.viz.q-table/1" and "reference" in payload
    assert np.allclose(payload["q"], np.round(w.core.q, 6), atol=1e-6)
    detail = json.loads(w.detail)
    assert detail["state"] == 10 and detail["q"] == w.core.q[10].tolist()
    assert "51 episodes" in w.status
    # bad input: a message in the status, nothing raised, nothing lost
    for bad in [{"cmd": "nope"}, {"cmd": "paint", "state": 0, "letter": "H"}, {"cmd": "select"}, "junk",
                {"cmd": "configure", "gamma": 7}, {"cmd": "select", "state": 99}]:
        w.handle(bad)
        assert w.status.startswith("Not done"), bad
    assert w.episodes == 51 and w.interactions == 9 and w.selected == 10
    w.handle({"cmd": "configure", "gamma": 0.9})
    assert w.gamma == 0.9 and w.episodes == 51 and not w.status.startswith("Not done")
    w.handle({"cmd": "reset"})
    assert w.episodes == 0 and json.loads(w.payload)["q"] == [[0.0] * 4] * 16


def test_play_trains_in_the_background_until_paused():
    w = GridWorldWidget(seed=1)
    pushes = []
    w._push_real = w._push
    w._push = lambda: (pushes.append(w.core.episodes), w._push_real())

    async def scenario():
        task = w.play(max_episodes=400)
        await asyncio.sleep(0)
        assert w.running
        await task
        assert not w.running and w.episodes == 400
        task = w.play(max_episodes=10_000)
        while w.core.episodes < 600:
            await asyncio.sleep(0.001)
        w.pause()
        await task
        return w.core.episodes

    stopped = asyncio.run(scenario())
    assert 600 <= stopped < 10_400 and w.episodes == stopped and not w.running
    assert all(n % 10 == 0 for n in w.core.chunks[1:]) and len(pushes) >= 2


@pytest.mark.skipif(not HAVE_ANYWIDGET, reason="the widget protocol needs anywidget")
def test_displays_as_a_widget_with_the_static_visual_as_fallback():
    w = GridWorldWidget(seed=0)
    bundle = w._repr_mimebundle_()
    assert "application/vnd.jupyter.widget-view+json" in bundle
    assert {"text/plain", "text/html", "application/vnd.rlf.viz+json"} <= set(bundle)
    assert bundle["application/vnd.rlf.viz+json"]["schema"] == "rlf.viz.q-table/1"
    assert "as default" in w._esm and "gridworld-widget" in w._esm


def test_without_anywidget_the_same_calls_give_the_static_fallback():
    out = run_without_anywidget(
        "import json\n"
        "from rlf.viz import GridWorldWidget\nfrom rlf.viz.widgets import HAVE_ANYWIDGET\n"
        "w = GridWorldWidget(seed=3, chunk=50); w.handle({'cmd': 'train'}); w.handle({'cmd': 'select', 'state': 10})\n"
        "b = w._repr_mimebundle_()\n"
        "print(json.dumps([HAVE_ANYWIDGET, w.episodes, sorted(b), json.loads(w.detail)['state']]))\n"
    )
    have, episodes, mimes, state = json.loads(out)
    assert have is False and episodes == 50 and state == 10
    assert "application/vnd.jupyter.widget-view+json" not in mimes and "text/plain" in mimes


def test_the_wheel_carries_the_widget_front_end(tmp_path):
    sys.path.insert(0, str(ROOT / "tools"))
    from build_wheel import BUILT_FILES, build_wheel

    bundle = BUILT_FILES["viz/static/widget.js"]
    if not bundle.exists():
        pytest.skip("the widget bundle is built by `npm run build` (vite.widget.config.js)")
    with zipfile.ZipFile(build_wheel(tmp_path, require_built=True)) as z:
        assert z.read("rlf/viz/static/widget.js") == bundle.read_bytes()
    assert widget_esm() == bundle.read_text(encoding="utf-8")


def test_what_lessons_04c_and_06a_say_about_the_widget():
    # 04c: stepping one episode at a time, Q stays 0 until an episode reaches G (the twelfth
    # with the lesson's seed 0), and the first state to get a value is the one next to the
    # goal (14: the hole at 11 ends episodes too); then a state gets a value only after a state
    # it can slip into has one (values spread backwards)
    for seed in range(5):
        c = GridWorldCore(seed=seed)
        while not c.q.any():
            c.train(1)
            assert c.episodes < 500
        assert c.returns[-1] == 1.0 and set(np.flatnonzero(c.q.any(axis=1))) == {14}
        if seed == 0:
            assert c.episodes == 12
        valued = {14}
        for _ in range(300):
            c.train(1)
            now = set(np.flatnonzero(c.q.any(axis=1)).tolist())
            # within one episode values can hop several states back: accept, in rounds, each
            # new state that can slip into an accepted one; every new state must be accepted
            accepted, new = valued | {15}, now - valued
            while grown := {s for s in new if {s2 for a in range(4) for _p, s2, _r, _d in c.env.P[s][a]} & accepted}:
                accepted |= grown
                new -= grown
            assert not new, (seed, new)
            valued = now
    # 06a: 2,000 episodes at epsilon 0.1 (four presses of the lesson's Train 500), then the same
    # episodes at epsilon 0: greedy-only learning reaches the goal less often in the last 100
    # training episodes, on every seed
    for seed in range(5):
        c = GridWorldCore(seed=seed)
        c.replay([500] * 4)
        explored = c.success_rate()
        c.configure(epsilon=0.0)
        assert c.success_rate() < explored, seed
    # 06a: holes that cut the start off from the goal keep every value at 0
    c = GridWorldCore(seed=0)
    c.paint(1, "H")
    c.paint(4, "H")
    c.train(2000)
    assert not c.q.any() and c.success_rate() == 0.0


def test_a_refused_setting_changes_nothing_and_every_message_is_acknowledged():
    w = GridWorldWidget(seed=4, chunk=100)
    w.handle({"cmd": "train"})
    q = w.core.q.copy()
    w.handle({"cmd": "configure", "algorithm": "sarsa", "alpha": 0.5, "gamma": 7})  # gamma is bad
    assert w.status.startswith("Not done: gamma must be in")
    assert (w.core.algorithm, w.core.alpha, w.algorithm, w.alpha) == ("q_learning", 0.1, "q_learning", 0.1)
    assert np.array_equal(w.core.q, q)
    # commands that change nothing are answered too (the view waits for ack)
    for msg in [{"cmd": "pause"}, {"cmd": "configure", "alpha": 0.1}, {"cmd": "ping"}]:
        before = w.ack
        w.handle(msg)
        assert w.ack == before + 1, msg
    # Play needs a kernel's event loop: outside one it is refused, not left hanging
    w.handle({"cmd": "play"})
    assert w.status.startswith("Not done: Play needs a running event loop") and not w.running


def test_play_after_a_pause_the_loop_has_not_seen_yet_keeps_playing():
    w = GridWorldWidget(seed=2)

    async def scenario():
        task = w.play(max_episodes=2000)
        await asyncio.sleep(0)
        w.pause()
        again = w.play(max_episodes=2000)  # before the loop wakes up and sees the Pause
        assert again is task and w.running
        await task
        return w.core.episodes

    assert asyncio.run(scenario()) == 2000 and not w.running
