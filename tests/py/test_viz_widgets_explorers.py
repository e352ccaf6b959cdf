"""rlf.viz.BackupWidget and rlf.viz.BanditWidget in CPython: the sessions they share with the
playground pages, the commands the views send, the state they push, refusals, Play, and the
fallback without anywidget. The browser side is tests/e2e/widgets-explorers.spec.mjs."""

from __future__ import annotations

import asyncio
import json
from pathlib import Path

import numpy as np
import pytest

from rlf import playground as pg
from rlf.bandits import ThompsonBernoulli, run_testbed
from rlf.envs import BanditTestbed, five_by_five, tabular_model
from rlf.tabular import value_iteration
from rlf.viz import BackupWidget, BanditWidget, backup_payload
from rlf.viz.sessions import BackupSession, BanditComparison, BanditSession
from rlf.viz.widgets import HAVE_ANYWIDGET

from no_anywidget import run_without_anywidget

ROOT = Path(__file__).resolve().parents[2]
ARMS = [0.1, 0.3, 0.7, 0.2, 0.5]


def test_the_backup_widget_shows_rlf_backup_payloads_on_value_iteration_sweeps():
    grid = five_by_five()
    w = BackupWidget(grid, gamma=0.9, state=13, mode="optimality")
    assert w.status == "V = 0 (no sweeps yet)" and w.sweeps == 0 and w.v == [0.0] * 25
    for _ in range(3):
        w.handle({"cmd": "sweep", "n": 1})
    m = tabular_model(grid)
    ref = value_iteration(m, 0.9, max_sweeps=3, theta=1e-10)
    assert np.array_equal(np.array(w.v), np.round(ref.v, 6)) or np.allclose(w.v, ref.v, atol=1e-6)
    shown = json.loads(w.payload)
    expected = backup_payload(grid.P, 13, v=ref.v, gamma=0.9, mode="optimality",
                              state_names=[f"s{s}" for s in range(25)], action_names=list(grid.action_names))
    assert shown == json.loads(json.dumps(expected))
    # the optimality backup on V_3 is V_4 (the claim of lesson 04b)
    w.handle({"cmd": "sweep", "n": 1})
    assert shown["variants"]["optimality"]["result"] == pytest.approx(w.v[13], abs=1e-6)
    assert w.status.startswith("V after 4 value-iteration sweeps; last max |ΔV| = ")


def test_the_backup_widget_commands_and_refusals_change_nothing_they_should_not():
    w = BackupWidget(model="frozen_lake")
    w.handle({"cmd": "select", "state": 14})
    w.handle({"cmd": "configure", "kind": "q", "action": 2, "policy": "greedy"})
    assert (w.state, w.kind, w.action, w.policy, w.mode, w.ack) == (14, "q", 2, "greedy", "expectation", 2)
    p = json.loads(w.payload)
    assert p["kind"] == "q" and p["action"] == 2 and p["state"] == 14
    before = (w.payload, w.state, w.kind)
    for bad, msg in [({"cmd": "select", "state": 16}, "state 16 is not in the model"),
                     ({"cmd": "configure", "kind": "w"}, "kind must be one of"),
                     ({"cmd": "configure", "action": 4}, "action 4 is not in the model"),
                     ({"cmd": "configure", "mode": "max", "kind": "v"}, "mode must be one of"),
                     ({"cmd": "configure", "policy": "soft"}, "policy must be one of"),
                     ({"cmd": "sweep", "n": 0}, "sweep 1 to 10,000 times"),
                     ({"cmd": "sweep", "n": "x"}, "invalid literal"),
                     ({"cmd": "nope"}, "unknown command"), ("junk", "unknown command")]:
        w.handle(bad)
        assert w.status.startswith("Not done") and msg in w.status, (bad, w.status)
        assert (w.payload, w.state, w.kind) == before, bad
    w.handle({"cmd": "ping"})
    assert w.ack == 2 + 9 + 1 and not w.status.startswith("Not done")
    w.handle({"cmd": "sweep", "n": 10_000})
    assert w.sweeps < 10_000 and "(converged)" in w.status
    w.handle({"cmd": "reset"})
    assert w.sweeps == 0 and w.v == [0.0] * 16


def test_the_backup_widget_takes_any_tabular_env_and_refuses_one_without_a_model():
    import gymnasium as gym

    w = BackupWidget(gym.make("FrozenLake-v1", is_slippery=True), gamma=0.5)
    info = json.loads(w.info)
    assert info["shape"] == [4, 4] and info["labels"][:2] == ["S", "F"] and info["gamma"] == 0.5
    with pytest.raises(ValueError, match="needs a model"):
        BackupWidget(gym.make("CartPole-v1"))
    with pytest.raises(ValueError, match="unknown model"):
        BackupWidget(model="maze")
    with pytest.raises(ValueError, match="gamma must be in"):
        BackupWidget(model="two_by_two", gamma=1.5)


def test_the_playground_and_the_widget_drive_the_same_sessions():
    pg.backup_new("five_by_five")
    pg.backup_sweep(5)
    w = BackupWidget(model="five_by_five")
    w.sweep(5)
    assert pg.backup_view(7, kind="q", action=1, policy="greedy")["payload"] == \
        w.session.view(7, kind="q", action=1, policy="greedy")["payload"]
    pg.bandit_hand_new("ucb", "gaussian", k=6, seed=3)
    h = BanditWidget("ucb", "gaussian", k=6, seed=3)
    for arm in [0, None, 5, None, None]:
        out = pg.bandit_hand_pull(arm)
        h.pull(arm)
    assert out["payload"] == json.loads(h.payload)


def test_the_bandit_widget_pulls_by_hand_and_by_the_strategy_as_rlf_bandits_does():
    w = BanditWidget("thompson", "bernoulli", means=ARMS, seed=0)
    assert w.t == 0 and w.status == "t = 0: no pulls yet" and json.loads(w.payload)["true_means"] is None
    w.handle({"cmd": "agent", "n": 1000})
    # the same agent, the same seeds, through rlf.bandits directly
    agent = ThompsonBernoulli()
    tb = BanditTestbed(ARMS, kind="bernoulli", n_runs=1, seed=0)
    agent.reset(5, 1, np.random.default_rng(1))
    for _ in range(1000):
        a = agent.select()
        agent.update(a, tb.pull(a))
    p = json.loads(w.payload)
    assert p["counts"] == agent.n[0].astype(int).tolist() and p["t"] == 1000
    assert max(range(5), key=lambda a: p["counts"][a]) == 2  # the 0.7 arm gets most pulls
    w.handle({"cmd": "pull", "arm": 0})
    assert json.loads(w.payload)["last_arm"] == 0 and w.t == 1001
    assert "regret" not in w.status
    w.handle({"cmd": "reveal", "on": True})
    p = json.loads(w.payload)
    assert p["true_means"] == ARMS and p["optimal_arm"] == 2 and "regret so far" in w.status
    regret = p["curves"]["regret"][-1]
    assert regret == pytest.approx(sum(w.session.regret), abs=1e-6) and regret > 0


def test_the_bandit_widget_refuses_bad_input_and_keeps_its_pulls():
    w = BanditWidget("eps", "gaussian", k=3, seed=1)
    w.handle({"cmd": "agent", "n": 5})
    before = w.payload
    for bad, msg in [({"cmd": "pull", "arm": 3}, "arm 3 out of range"),
                     ({"cmd": "pull"}, "'arm'"),
                     ({"cmd": "agent", "n": 0}, "pull at least once"),
                     ({"cmd": "agent", "n": 200_000}, "at most 100,000"),
                     ({"cmd": "configure", "strategy": "greedy"}, "unknown strategy"),
                     ({"cmd": "configure", "strategy": "eps", "param": 2}, "epsilon must be in [0, 1]"),
                     ({"cmd": "configure", "strategy": "boltzmann", "param": 0}, "tau must be in"),
                     ({"cmd": "configure", "strategy": "ucb", "param": float("nan")}, "c must be in")]:
        w.handle(bad)
        assert w.status.startswith("Not done") and msg in w.status, (bad, w.status)
        assert w.payload == before and w.t == 5, bad
    with pytest.raises(ValueError, match="2 to 20 arms"):
        BanditWidget(k=1)
    with pytest.raises(ValueError, match="probabilities"):
        BanditWidget("ucb", "bernoulli", means=[0.5, 1.5])
    # a new strategy: the same problem, pulled again from t = 0
    w.handle({"cmd": "configure", "strategy": "ucb", "param": 2.0})
    assert (w.strategy, w.param, w.t) == ("ucb", 2.0, 0)
    assert np.array_equal(w.session.tb.means, BanditSession("eps", "gaussian", k=3, seed=1).tb.means)


def test_compare_runs_every_strategy_on_the_same_problems():
    w = BanditWidget("thompson", "bernoulli", means=ARMS, seed=0, compare_runs=200, compare_steps=500)
    summary = w.compare()
    assert [r["id"] for r in summary] == ["eps", "ucb", "boltzmann", "thompson"]
    assert json.loads(w.summary) == summary and json.loads(w.curves)["schema"] == "rlf.viz.learning-curve/1"
    c = BanditComparison("bernoulli", 5, 200, 500, seed=0, means=ARMS)
    for sid in ["eps", "ucb", "boltzmann", "thompson"]:
        ref = c.run(sid)
    assert ref["summary"] == summary
    # the claim of lesson 04g: Thompson sampling has the lowest average regret of the four
    regret = {r["id"]: r["final_regret"] for r in summary}
    assert regret["thompson"] == min(regret.values())
    # and the comparison is rlf.bandits.run_testbed on 200 copies of these arms
    tb = BanditTestbed(ARMS, kind="bernoulli", n_runs=200, seed=0)
    assert c.results["thompson"].regret[-1] == pytest.approx(regret["thompson"], abs=1e-3)
    assert tb.means.shape == (200, 5)


@pytest.mark.parametrize("seed", [0, 1, 2, 3, 4])
def test_thompson_wins_the_lesson_comparison_on_other_seeds(seed):
    regret = {r["id"]: r["final_regret"] for r in BanditWidget("ucb", "bernoulli", means=ARMS, seed=seed).compare()}
    assert regret["thompson"] == min(regret.values())


def test_play_pulls_in_the_background_until_paused():
    w = BanditWidget("ucb", "bernoulli", means=ARMS, seed=2)

    async def scenario():
        task = w.play()
        await asyncio.sleep(0)
        assert w.running
        while w.session.t < 200:
            await asyncio.sleep(0.001)
        w.pause()
        await task
        return w.session.t

    stopped = asyncio.run(scenario())
    assert stopped >= 200 and stopped % 5 == 0 and w.t == stopped and not w.running
    ref = BanditSession("ucb", "bernoulli", means=ARMS, seed=2)
    for _ in range(stopped):
        out = ref.pull(None)
    assert json.loads(w.payload)["counts"] == out["payload"]["counts"]
    w.handle({"cmd": "play"})  # outside a kernel's loop: refused, not left hanging
    assert w.status.startswith("Not done: Play needs a running event loop") and "agent_pulls" in w.status


@pytest.mark.skipif(not HAVE_ANYWIDGET, reason="the widget protocol needs anywidget")
def test_they_display_as_widgets_with_the_static_visual_as_fallback():
    for w, schema, view in [(BackupWidget(model="two_by_two"), "rlf.viz.backup/1", "backup"),
                            (BanditWidget(k=3), "rlf.viz.bandit/1", "bandit")]:
        bundle = w._repr_mimebundle_()
        assert "application/vnd.jupyter.widget-view+json" in bundle
        assert bundle["application/vnd.rlf.viz+json"]["schema"] == schema
        assert w._rlf_view == view and f"{view}-widget" in w._esm


def test_without_anywidget_the_same_calls_give_the_static_fallback():
    out = run_without_anywidget(
        "import json\n"
        "from rlf.viz import BackupWidget, BanditWidget\n"
        "b = BackupWidget(model='three_state_chain'); b.handle({'cmd': 'sweep', 'n': 2})\n"
        "h = BanditWidget(k=3); h.handle({'cmd': 'pull', 'arm': 1})\n"
        "print(json.dumps([b.v, sorted(b._repr_mimebundle_()), h.t, sorted(h._repr_mimebundle_())]))\n"
    )
    v, mimes_b, t, mimes_h = json.loads(out)
    assert v == [10.0, 10.0, 0.0] and t == 1
    for mimes in (mimes_b, mimes_h):
        assert "application/vnd.jupyter.widget-view+json" not in mimes and "text/plain" in mimes


def test_a_session_replays_the_same_numbers():
    a, b = BanditSession("boltzmann", "gaussian", k=8, seed=5), BanditSession("boltzmann", "gaussian", k=8, seed=5)
    for _ in range(50):
        a.pull(None)
        b.pull(None)
    assert a.view()["payload"] == b.view()["payload"]
    s = BackupSession(model="two_by_two")
    assert s.sweep(100)["converged"] and s.view(0, mode="optimality")["payload"]["variants"]["optimality"]["result"] == pytest.approx(0.86)


def _walk(seed=0):
    rng = np.random.default_rng(seed)
    k = 0
    while True:
        k += 1
        yield {"return": float(rng.normal(k / 10, 1.0)), "length": int(rng.integers(5, 50))}


def test_the_curve_widget_plays_a_run_and_smooths_with_the_kernels_running_mean():
    from rlf.viz import LearningCurveWidget, running_mean

    c = LearningCurveWidget(lambda: _walk(3), window=10, chunk=40, title="walk")
    assert c.n_episodes == 0 and c.status == "0 episodes" and c.can_reset
    c.handle({"cmd": "step"})
    c.handle({"cmd": "step", "n": 60})
    assert c.n_episodes == c.episodes == 100
    ref = [e["return"] for _, e in zip(range(100), _walk(3))]
    p = json.loads(c.payload)
    ret = next(s for s in p["streams"] if s["name"] == "return")
    assert ret["y"] == pytest.approx(ref, abs=1e-6) and p["window"] == 10
    assert ret["running_mean"] == pytest.approx(running_mean(ref, 10).tolist(), abs=1e-6)
    assert f"mean return of the last 10: {np.mean(ref[-10:]):.3g}" in c.status
    c.handle({"cmd": "configure", "window": 1})
    ret = next(s for s in json.loads(c.payload)["streams"] if s["name"] == "return")
    assert ret["running_mean"] == pytest.approx(ret["y"]) and c.window == 1
    for bad, msg in [({"cmd": "configure", "window": 0}, "smoothing window must be 1 to 1000"),
                     ({"cmd": "configure", "window": 5000}, "smoothing window must be 1 to 1000"),
                     ({"cmd": "step", "n": 0}, "step at least one episode")]:
        c.handle(bad)
        assert c.status.startswith("Not done") and msg in c.status and c.n_episodes == 100
    c.handle({"cmd": "reset"})
    assert c.n_episodes == 0
    c.step(5)
    again = [e["return"] for _, e in zip(range(5), _walk(3))]
    assert c.recorder.streams["return"] == pytest.approx(again)  # the run starts again from its function


def test_the_curve_widget_thins_what_it_sends_but_smooths_on_every_point():
    from rlf.viz import LearningCurveWidget, running_mean

    c = LearningCurveWidget(lambda: _walk(1), window=50)
    c.step(4000)
    ret = next(s for s in json.loads(c.payload)["streams"] if s["name"] == "return")
    assert len(ret["x"]) == c.MAX_POINTS and ret["x"][0] == 1 and ret["x"][-1] == 4000
    full = running_mean(c.recorder.streams["return"], 50)
    assert ret["running_mean"][-1] == pytest.approx(full[-1], abs=1e-6)


def test_the_curve_widget_records_a_loop_and_refuses_what_it_cannot_draw():
    from rlf.viz import LearningCurveWidget

    loop = LearningCurveWidget(smooth=("return",))
    pushes = []
    real = loop._push
    loop._push = lambda: (pushes.append(loop.n_episodes), real())
    for k in range(500):
        loop.append(**{"return": float(k)})
    loop.append(push=True, **{"return": 500.0})
    assert loop.n_episodes == 501 and pushes[-1] == 501
    assert len(pushes) < 50  # throttled: a fast loop does not push every episode
    with pytest.raises(ValueError, match="finite numbers"):
        loop.append(**{"return": float("nan")})
    assert loop.n_episodes == 501
    loop.handle({"cmd": "play"})
    assert loop.status == "Not done: this curve has no run to play: pass run= (a function that returns an iterator)"
    loop.handle({"cmd": "reset"})
    assert loop.status.startswith("Not done: this run cannot start again")
    once = LearningCurveWidget(iter([{"return": 1.0}, {"return": 2.0}]))
    assert once.step(10) == 2 and once.finished and "the run has ended" in once.status
    bad = LearningCurveWidget(lambda: iter([1, 2]))
    bad.handle({"cmd": "step"})
    assert bad.status.startswith("Not done: a run yields one dict of values per episode")
    # the same run played in the background stops with the same message, not a lost task error
    asyncio.run(_played(bad))
    assert bad.status.startswith("Not done: a run yields one dict") and not bad.running


async def _played(widget):
    await widget.play()


def test_the_curve_widget_plays_in_the_background_until_paused_or_the_run_ends():
    from rlf.viz import LearningCurveWidget

    c = LearningCurveWidget(lambda: _walk(0))

    async def scenario():
        task = c.play()
        await asyncio.sleep(0)
        assert c.running
        while c.n_episodes < 300:
            await asyncio.sleep(0.001)
        c.pause()
        await task
        return c.n_episodes

    stopped = asyncio.run(scenario())
    assert stopped >= 300 and stopped % 5 == 0 and not c.running and c.episodes == stopped
    short = LearningCurveWidget(lambda: iter([{"return": float(k)} for k in range(12)]))

    async def to_the_end():
        await short.play()
        return short.n_episodes

    assert asyncio.run(to_the_end()) == 12 and short.finished and not short.running


def test_lesson_07s_reinforce_claim_holds_on_other_seeds():
    """Lesson 07 says REINFORCE on the short corridor settles near p(right) = 2 - sqrt 2 with a
    return near -12, on 10 seeds. Per seed, the mean p over the last 200 of 1,000 episodes has
    sd ~0.047 (20 seeds measured), so a mean over 10 seeds has sd ~0.015 and sits ~0.01 below
    0.586: the bound 0.07 is 4 sd away, a false failure about 1 in 30,000. The check here uses
    seeds 10-19, not the lesson's 0-9."""
    import itertools

    src = (ROOT / "lessons" / "07-visual-diagrams.md").read_text(encoding="utf-8")
    code = src.split("def corridor_reinforce", 1)[1].split("corridor_live =", 1)[0]
    ns = {"np": np}
    exec("def corridor_reinforce" + code, ns)
    tails = [list(itertools.islice(ns["corridor_reinforce"](seed=s), 1000))[-200:] for s in range(10, 20)]
    p_last = np.array([np.mean([e["p_right"] for e in t]) for t in tails])
    r_last = np.array([np.mean([e["return"] for e in t]) for t in tails])
    assert abs(p_last.mean() - (2 - np.sqrt(2))) < 0.07
    assert np.all(r_last > -16) and -14 < r_last.mean() < -10
