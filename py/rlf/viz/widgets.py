"""Two-way widgets: the course's visualisers, driven by the kernel and driving it back.

:class:`GridWorldWidget` puts a tabular learner on a FrozenLake-style map beside its Q-table
heatmap. The student steps one episode, trains, plays and pauses, moves the alpha / epsilon /
gamma sliders (the learner is then retrained on the same number of episodes, so the effect
of the setting is seen at equal experience), clicks a state to see its Q-values and its
Bellman backup under the true model, and paints holes, ice and the goal (the kernel's env
is rebuilt from the new map). Every number the view shows is computed here, with
:func:`rlf.tabular.td_control` and :func:`rlf.viz.backup_payload`; the page only renders.

:class:`BackupWidget` is the backup explorer of the playground page in a notebook: any state
of a small MDP, V(s) or Q(s, a), the policy of the expectation backup, expectation or
optimality, and value-iteration sweeps on the V it reads. :class:`BanditWidget` is a k-armed
bandit to pull by hand or by a strategy (once, ten times, or Play), with the true means
revealed on demand and every strategy compared on the same problems. Both drive the sessions
of :mod:`rlf.viz.sessions`, which the playground pages drive too.

>>> b = BackupWidget(model="three_state_chain"); b.handle({"cmd": "sweep", "n": 2}); b.v
[10.0, 10.0, 0.0]
>>> h = BanditWidget("eps", "bernoulli", means=[0.2, 0.8], seed=0); h.handle({"cmd": "pull", "arm": 1})
>>> h.t, h.ack, json.loads(h.payload)["counts"]
(1, 1, [0, 1])

Each widget is an `anywidget <https://anywidget.dev>`_ (the Jupyter widget protocol with
traitlets), so it works wherever Jupyter widgets do. Its model state is the payloads the
static visualisers take (``rlf.viz.q-table/1``, ``rlf.viz.backup/1``) plus the controls; the
front end is the site's own renderer, bundled from ``site/src/widgets/`` into
``rlf/viz/static/widget.js`` by the build. Without anywidget (plain CPython, nbconvert) the
same class still trains and answers, and displays as the static visual (text or PNG). Every
synced trait and every setting's range is declared once, in :mod:`rlf.viz.widget_spec`.

The learner's state is its run history: the seed, the settings and the episodes trained in
each chunk. :meth:`GridWorldCore.replay` rebuilds the table from it, which is how a
slider retrains and how a test checks what the browser showed:

>>> core = GridWorldCore(seed=3)
>>> core.train(50); core.train(1)
>>> core.episodes, core.chunks
(51, [50, 1])
>>> again = GridWorldCore(seed=3); again.replay([50, 1])
>>> bool((again.q == core.q).all())
True
>>> d = core.select(14); d["state"], len(d["q"]), round(d["target"] - d["q"][d["action"]], 12) == round(d["error"], 12)
(14, 4, True)
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from .backup import backup_payload
from .display import mime_bundle
from .q_table import q_table_payload
from .widget_spec import VIEWS, Trait, spec_payload

__all__ = ["GridWorldCore", "GridWorldWidget", "BackupWidget", "BanditWidget", "LearningCurveWidget",
           "widget_esm", "HAVE_ANYWIDGET"]

_STATIC = Path(__file__).with_name("static") / "widget.js"  # in the wheel (tools/build_wheel.py)
_BUILT = Path(__file__).resolve().parents[3] / "build" / "widget" / "widget.js"  # running from py/
_MISSING_ESM = """export default { render({ el }) {
  el.textContent = "The course's widget script is not built: run npm run build (rlf/viz/static/widget.js).";
} };"""
PAINTABLE = ("F", "H", "G")
MAX_EPISODES = 100_000
ACTION_NAMES = ("left", "down", "right", "up")
ALGORITHMS = ("q_learning", "sarsa", "expected_sarsa")


def widget_esm() -> str:
    """The widget's front end as one ES module (shipped in the wheel; no CDN, no site needed)."""
    for path in (_STATIC, _BUILT):
        if path.exists():
            return path.read_text(encoding="utf-8")
    return _MISSING_ESM


def _compact(obj) -> str:
    return json.dumps(obj, separators=(",", ":"), allow_nan=False)


class GridWorldCore:
    """The learner behind :class:`GridWorldWidget`: Q-learning (or SARSA, Expected SARSA) with
    constant alpha and epsilon-greedy exploration (ties broken at random) on a FrozenLake map,
    trained in chunks.

    Args:
        desc: the map (rows of S, F, H, G); default FrozenLake 4x4.
        slippery: slippery ice, as FrozenLake.
        algorithm: ``"q_learning"``, ``"sarsa"`` or ``"expected_sarsa"``.
        alpha, epsilon, gamma: the settings the sliders move.
        seed: seeds the learner (and the env's first reset).
    """

    def __init__(self, desc=None, *, slippery: bool = True, algorithm: str = "q_learning",
                 alpha: float = 0.1, epsilon: float = 0.1, gamma: float = 0.99, seed: int = 0) -> None:
        from rlf.envs import FastFrozenLake

        if algorithm not in ALGORITHMS:
            raise ValueError(f"algorithm must be one of {ALGORITHMS}, got {algorithm!r}")
        self.slippery = bool(slippery)
        self.algorithm = algorithm
        limits = VIEWS["gridworld"].limits
        self.alpha, self.epsilon, self.gamma = (limits[k].check(k, v) for k, v in
                                                (("alpha", alpha), ("epsilon", epsilon), ("gamma", gamma)))
        self.seed = int(seed)
        self.env = FastFrozenLake(desc=desc, is_slippery=self.slippery)
        self.desc = ["".join(c.decode() for c in row) for row in self.env.desc.tolist()]
        self.reset()

    # -- the run ------------------------------------------------------------------------
    def reset(self) -> None:
        """Forget everything learned: Q = 0, no episodes."""
        n_s, n_a = int(self.env.observation_space.n), int(self.env.action_space.n)
        self.q = np.zeros((n_s, n_a))
        self.rng = np.random.default_rng(self.seed)
        self.chunks: list[int] = []
        self.returns: list[float] = []
        self.steps = 0

    @property
    def episodes(self) -> int:
        return int(sum(self.chunks))

    def train(self, n: int) -> None:
        """Train ``n`` more episodes, continuing the same run (same Generator, same table)."""
        from rlf.tabular import EpsilonGreedy, td_control

        n = int(n)
        if n < 1:
            raise ValueError(f"train at least one episode, got {n}")
        if self.episodes + n > MAX_EPISODES:
            raise ValueError(f"this widget trains at most {MAX_EPISODES:,} episodes; press Reset")
        # ties at random: with argmax's first-index ties an all-zero table sends every greedy
        # step LEFT, into the corner, and the goal may never be found (lesson 06a)
        res = td_control(self.env, n, self.algorithm, alpha=self.alpha, gamma=self.gamma,
                         explorer=EpsilonGreedy(self.epsilon, tie_break="random"), q0=self.q,
                         seed=self.seed if not self.chunks else None, rng=self.rng)
        self.q = res.q
        self.chunks.append(n)
        self.returns.extend(float(r) for r in res.returns)
        self.steps += int(res.steps)

    def replay(self, chunks) -> None:
        """Start again and train the given chunks: the run a history describes."""
        self.reset()
        for n in chunks:
            self.train(n)

    def configure(self, **settings) -> bool:
        """Change alpha / epsilon / gamma / algorithm and retrain the same chunks; True if
        anything changed. Every setting is checked before any is applied: a bad one changes
        nothing."""
        new = {}
        algorithm = settings.get("algorithm")
        if algorithm is not None:
            if algorithm not in ALGORITHMS:
                raise ValueError(f"algorithm must be one of {ALGORITHMS}, got {algorithm!r}")
            new["algorithm"] = algorithm
        for name, limit in VIEWS["gridworld"].limits.items():  # alpha, epsilon, gamma
            if settings.get(name) is not None:
                new[name] = limit.check(name, settings[name])
        changed = {k: v for k, v in new.items() if getattr(self, k) != v}
        for k, v in changed.items():
            setattr(self, k, v)
        if changed:
            self.replay(list(self.chunks))
        return bool(changed)

    def paint(self, state: int, letter: str) -> None:
        """Make cell ``state`` ice (F), a hole (H) or a goal (G); the env is rebuilt and the
        learner starts again. The start cell cannot be painted over."""
        from rlf.envs import FastFrozenLake

        letter = str(letter).upper()
        if letter not in PAINTABLE:
            raise ValueError(f"paint with one of {PAINTABLE}, got {letter!r}")
        rows = [list(r) for r in self.desc]
        ncol = len(rows[0])
        s = int(state)
        if not 0 <= s < len(rows) * ncol:
            raise ValueError(f"state {s} is not on the {len(rows)}x{ncol} map")
        r, c = divmod(s, ncol)
        if rows[r][c] == "S":
            raise ValueError("the start cell cannot be painted")
        rows[r][c] = letter
        desc = ["".join(row) for row in rows]
        if not any("G" in row for row in desc):
            raise ValueError("the map needs at least one goal")
        self.env = FastFrozenLake(desc=desc, is_slippery=self.slippery)
        self.desc = desc
        self.reset()

    # -- what the view shows --------------------------------------------------------------
    @property
    def letters(self) -> list[str]:
        return list("".join(self.desc))

    @property
    def terminal(self) -> list[int]:
        return [i for i, c in enumerate(self.letters) if c in ("H", "G")]

    def success_rate(self, last: int = 100) -> float | None:
        """Share of the last ``last`` training episodes that reached the goal (None before any)."""
        if not self.returns:
            return None
        tail = self.returns[-last:]
        return float(np.mean(np.asarray(tail) > 0))

    def payload(self) -> dict:
        title = f"Q-table after {self.episodes:,} episodes ({self.algorithm.replace('_', '-')})"
        return q_table_payload(self.q, shape=(len(self.desc), len(self.desc[0])), terminal=self.terminal,
                               cell_labels=self.letters, title=title)

    def select(self, state: int) -> dict:
        """State ``state``'s Q-values, its greedy action a*, and the backup of Q(s, a*) under the
        true model: target = sum_s' p(s'|s,a*) [r + gamma (1 - done) max_a' Q(s', a')]."""
        s = int(state)
        n_s = self.q.shape[0]
        if not 0 <= s < n_s:
            raise ValueError(f"state {s} is not on the map (0..{n_s - 1})")
        row = self.q[s]
        a = int(np.argmax(row))
        target = 0.0
        for p, s2, r, done in self.env.P[s][a]:
            target += p * (r + (0.0 if done else self.gamma * float(self.q[s2].max())))
        backup = backup_payload(self.env.P, s, q=self.q, gamma=self.gamma, kind="q", action=a,
                                mode="optimality", action_names=ACTION_NAMES,
                                title=f"Backup of Q(s{s}, {ACTION_NAMES[a]})")
        return {"state": s, "q": [float(x) for x in row], "action": a, "target": float(target),
                "error": float(target - row[a]), "terminal": s in self.terminal, "backup": backup}


try:  # the widget protocol: anywidget + traitlets (in the course's Pyodide and JupyterLab)
    import anywidget
    import traitlets

    HAVE_ANYWIDGET = True
except ImportError:  # plain CPython without widgets, nbconvert
    anywidget = traitlets = None
    HAVE_ANYWIDGET = False


class _Base:
    """What every widget does, with or without a front end (the traits are plain attributes
    without anywidget): one command per message from the view, answered by a push of the whole
    state; ``ack`` counts the messages handled, ``status`` says what was refused and why.

    A subclass names its commands in ``COMMANDS`` (``{"cmd": method name}``; the method takes
    the message) and builds its state in ``_state()``.
    """

    COMMANDS: dict[str, str] = {}

    def _start(self) -> None:
        self.interactions = 0
        self.status = ""
        self._push()

    def handle(self, msg: dict) -> None:
        """One message from the view. Bad input is reported in ``status``, never raised."""
        self.interactions += 1
        try:
            cmd = msg.get("cmd") if isinstance(msg, dict) else None
            if cmd == "ping":
                self._push()
            elif cmd in self.COMMANDS:
                getattr(self, self.COMMANDS[cmd])(msg)
            else:
                raise ValueError(f"unknown command {cmd!r}")
        except (ValueError, TypeError, KeyError, RuntimeError) as e:
            self._push()  # the whole state again: nothing of the refused command is kept
            self.status = f"Not done: {e}"
        finally:
            # every message is answered, also those that change nothing (a Pause with no Play)
            self.ack = self.interactions

    def _state(self) -> dict:
        raise NotImplementedError

    def _hold(self):
        """Batches the trait changes of one push (the widget: one sync message)."""
        return contextlib.nullcontext()

    def _push(self) -> None:
        state = self._state()
        unknown = state.keys() - VIEWS[self.VIEW].traits.keys()
        if unknown:  # every synced trait is declared once, in rlf.viz.widget_spec.VIEWS
            raise AttributeError(f"{type(self).__name__}._state() sets undeclared traits {sorted(unknown)}")
        state["ack"] = self.interactions
        with self._hold():
            for k, v in state.items():
                setattr(self, k, v)


class _Player:
    """Play / Pause: run ``_tick()`` in an asyncio task until paused or ``_tick`` returns
    False; the view is pushed at most every ``PUSH_EVERY`` seconds (12.5 a second)."""

    PUSH_EVERY = 0.08
    NO_LOOP = "call train(n) instead"
    _task = None
    running = False

    def play(self, _msg=None):
        if self._task is not None and not self._task.done():
            self.running = True  # a Pause the loop has not seen yet is taken back
            return self._task
        try:
            loop = asyncio.get_running_loop()
        except RuntimeError:
            if sys.platform != "emscripten":
                raise ValueError(f"Play needs a running event loop (a notebook kernel); {self.NO_LOOP}")
            # a comm handler in Pyodide runs outside a task, on its WebLoop (always running)
            loop = asyncio.get_event_loop_policy().get_event_loop()
        self.running = True
        self._task = loop.create_task(self._play())
        return self._task

    def pause(self, _msg=None) -> None:
        self.running = False

    async def _play(self) -> None:
        last = 0.0
        failed = None
        try:
            while self.running and self._tick():
                now = time.monotonic()
                if now - last >= self.PUSH_EVERY:
                    self._push()
                    last = now
                await asyncio.sleep(0.001)  # lets the kernel read the next message (Pause)
        except (ValueError, TypeError, KeyError, RuntimeError) as e:
            failed = e  # e.g. a run that yields something a curve cannot take: say so, stop
        finally:
            self.running = False
            self._push()
            if failed is not None:
                self.status = f"Not done: {failed}"


class _GridWorldControls(_Player, _Base):
    """What GridWorldWidget does."""

    # the chunk a Play tick trains
    PLAY_CHUNK = 10
    COMMANDS = {"step": "_cmd_step", "train": "_cmd_train", "play": "play", "pause": "pause",
                "reset": "_cmd_reset", "select": "_cmd_select", "paint": "_cmd_paint",
                "configure": "_cmd_configure"}

    def _setup(self, core: GridWorldCore, chunk: int) -> None:
        self.core = core
        self.chunk = int(chunk)
        self._goal = MAX_EPISODES
        self._start()

    # Python callers use the methods; the view's messages go through the _cmd_ wrappers
    def step_episode(self) -> None:
        self.core.train(1)
        self._push()

    def train(self, n: int | None = None) -> None:
        self.core.train(self.chunk if n is None else n)
        self._push()

    def reset(self) -> None:
        self.pause()
        self.core.reset()
        self._push()

    def configure(self, **settings) -> None:
        if self.core.configure(**settings):
            self._push()

    def select_state(self, state: int) -> None:
        self.core.select(int(state))  # refuses a state that is not on the map
        self.selected = int(state)
        self._push()

    def paint(self, state: int, letter: str) -> None:
        self.pause()
        self.core.paint(state, letter)
        self._push()

    def play(self, max_episodes: int | dict | None = None):
        """Train in chunks in the background (an asyncio task) until paused, or ``max_episodes``
        more (at most the widget's cap); the view is pushed at most every ``PUSH_EVERY`` seconds."""
        n = MAX_EPISODES if max_episodes is None or isinstance(max_episodes, dict) else int(max_episodes)
        if self._task is None or self._task.done():
            self._goal = min(self.core.episodes + n, MAX_EPISODES)
        return super().play()

    def _tick(self) -> bool:
        if self.core.episodes >= self._goal:
            return False
        self.core.train(min(self.PLAY_CHUNK, self._goal - self.core.episodes))
        return True

    def _cmd_step(self, _msg):
        self.step_episode()

    def _cmd_train(self, _msg):
        self.train()

    def _cmd_reset(self, _msg):
        self.reset()

    def _cmd_select(self, msg):
        self.select_state(int(msg["state"]))

    def _cmd_paint(self, msg):
        self.paint(int(msg["state"]), str(msg["letter"]))

    def _cmd_configure(self, msg):
        self.configure(**{k: msg.get(k) for k in ("alpha", "epsilon", "gamma", "algorithm")})

    def _state(self) -> dict:
        core = self.core
        rate = core.success_rate()
        sel = getattr(self, "selected", -1)
        detail = core.select(sel) if 0 <= sel < core.q.shape[0] else {}
        status = (f"{core.episodes:,} episodes, {core.steps:,} steps; goal reached in "
                  + ("-" if rate is None else f"{rate:.0%}") + " of the last 100")
        # payloads travel as their JSON text: the widget transport drops keys whose value is
        # None, and the schemas require them (e.g. the q-table's "reference": null)
        return dict(payload=_compact(core.payload()), detail=_compact(detail),
                    episodes=core.episodes, alpha=core.alpha, algorithm=core.algorithm,
                    epsilon=core.epsilon, gamma=core.gamma, desc=list(core.desc), status=status,
                    success=-1.0 if rate is None else rate)

    def _repr_fallback(self) -> dict:
        return mime_bundle(self.core.payload())


class _BackupControls(_Base):
    """What BackupWidget does: pick a state, V or Q(s, a), the policy of the expectation backup
    and expectation vs optimality; apply value-iteration sweeps to the V the backup reads."""

    COMMANDS = {"select": "_cmd_select", "configure": "_cmd_configure", "sweep": "_cmd_sweep",
                "reset": "_cmd_reset"}
    MAX_SWEEPS = 10_000

    def _setup(self, session, state: int, kind: str, action: int, mode: str, policy: str) -> None:
        self.session = session
        self.state, self.kind, self.action, self.mode, self.policy = session.check(
            state, kind, action, mode, policy)
        self.converged, self.delta = False, -1.0
        self._start()

    def select_state(self, state: int) -> None:
        self.session.check(state, self.kind, self.action, self.mode, self.policy)
        self.state = int(state)
        self._push()

    def configure(self, kind=None, action=None, mode=None, policy=None) -> None:
        """Change what the backup shows; every choice is checked before any is applied."""
        new = self.session.check(self.state, self.kind if kind is None else kind,
                                 self.action if action is None else action,
                                 self.mode if mode is None else mode,
                                 self.policy if policy is None else policy)
        _, self.kind, self.action, self.mode, self.policy = new
        self._push()

    def sweep(self, n: int = 1) -> None:
        """``n`` more value-iteration sweeps on V (stops early once converged)."""
        n = int(n)
        if not 1 <= n <= self.MAX_SWEEPS:
            raise ValueError(f"sweep 1 to {self.MAX_SWEEPS:,} times, got {n}")
        out = self.session.sweep(n)
        self.converged, self.delta = out["converged"], out["delta"]
        self._push()

    def reset(self) -> None:
        self.session.reset()
        self.converged, self.delta = False, -1.0
        self._push()

    def _cmd_select(self, msg):
        self.select_state(int(msg["state"]))

    def _cmd_configure(self, msg):
        self.configure(**{k: msg.get(k) for k in ("kind", "action", "mode", "policy")})

    def _cmd_sweep(self, msg):
        self.sweep(int(msg.get("n", 1)))

    def _cmd_reset(self, _msg):
        self.reset()

    def view(self) -> dict:
        """The backup now shown: ``rlf.viz.backup/1`` (both variants) plus V and the sweeps."""
        return self.session.view(self.state, self.kind, self.action, self.mode, self.policy)

    def _state(self) -> dict:
        out = self.view()
        s = self.session
        status = (f"V after {s.sweeps} value-iteration sweep{'' if s.sweeps == 1 else 's'}"
                  + (" (converged)" if self.converged else "")
                  + (f"; last max |ΔV| = {self.delta:.2e}" if s.sweeps else "") if s.sweeps
                  else "V = 0 (no sweeps yet)")
        return dict(info=_compact(s.info()), payload=_compact(out["payload"]), v=list(out["v"]),
                    sweeps=s.sweeps, state=self.state, kind=self.kind, action=self.action,
                    mode=self.mode, policy=self.policy, status=status)

    def _repr_fallback(self) -> dict:
        return mime_bundle(self.view()["payload"])


class _BanditControls(_Player, _Base):
    """What BanditWidget does: pull an arm by hand or let the strategy pull (one, ten, or
    Play), reveal the true means, switch strategy (the same problem, pulled again from the
    start), and compare every strategy on a testbed of many problems."""

    COMMANDS = {"pull": "_cmd_pull", "agent": "_cmd_agent", "play": "play", "pause": "pause",
                "reveal": "_cmd_reveal", "reset": "_cmd_reset", "configure": "_cmd_configure",
                "compare": "_cmd_compare"}
    MAX_PULLS = 100_000
    PLAY_CHUNK = 5
    NO_LOOP = "call agent_pulls(n) instead"

    def _setup(self, session, compare_runs: int, compare_steps: int) -> None:
        self.session = session
        self.compare_runs, self.compare_steps = int(compare_runs), int(compare_steps)
        self.comparison = None
        self._reward = None
        from .sessions import strategy_list

        self.strategies = _compact(strategy_list())  # fixed: sent once, not with every push
        self._start()

    def _check_room(self, n: int) -> None:
        if self.session.t + n > self.MAX_PULLS:
            raise ValueError(f"this widget pulls at most {self.MAX_PULLS:,} times; press Reset")

    def pull(self, arm: int | None = None) -> None:
        """Pull ``arm`` by hand (``None``: the strategy picks)."""
        self._check_room(1)
        self._reward = self.session.pull(None if arm is None else int(arm))["reward"]
        self._push()

    def agent_pulls(self, n: int = 1) -> None:
        n = int(n)
        if n < 1:
            raise ValueError(f"pull at least once, got {n}")
        self._check_room(n)
        for _ in range(n):
            self._reward = self.session.pull(None)["reward"]
        self._push()

    def reveal(self, on: bool = True) -> None:
        self.session.reveal(bool(on))
        self._push()

    def reset(self, strategy: str | None = None, param: float | None | str = "keep") -> None:
        """The same problem (same seed), a fresh agent: pulls start again from t = 0."""
        from .sessions import BanditSession, make_bandit_agent

        self.pause()
        s = self.session
        strategy = s.strategy if strategy is None else str(strategy)
        param = s.param if param == "keep" else param
        make_bandit_agent(strategy, param, s.kind)  # refuses a bad choice before anything changes
        self.session = BanditSession(strategy, s.kind, k=s.k, seed=s.seed, param=param,
                                     reveal=s.revealed, means=s.means)
        self._reward = None
        self._push()

    def compare(self, n_runs: int | None = None, n_steps: int | None = None) -> dict:
        """Every strategy on ``n_runs`` problems like this one, ``n_steps`` pulls each
        (:class:`rlf.viz.sessions.BanditComparison`); returns its summary."""
        from .sessions import BANDIT_STRATEGIES, BanditComparison

        s = self.session
        cmp = BanditComparison(s.kind, s.k, self.compare_runs if n_runs is None else int(n_runs),
                               self.compare_steps if n_steps is None else int(n_steps), seed=s.seed,
                               means=s.means)
        for sid in BANDIT_STRATEGIES:
            out = cmp.run(sid)
        self.comparison = out
        self._push()
        return out["summary"]

    def _tick(self) -> bool:
        if self.session.t >= self.MAX_PULLS:
            return False
        for _ in range(min(self.PLAY_CHUNK, self.MAX_PULLS - self.session.t)):
            self._reward = self.session.pull(None)["reward"]
        return True

    def _cmd_pull(self, msg):
        self.pull(int(msg["arm"]))

    def _cmd_agent(self, msg):
        self.agent_pulls(int(msg.get("n", 1)))

    def _cmd_reveal(self, msg):
        self.reveal(bool(msg.get("on", True)))

    def _cmd_reset(self, _msg):
        self.reset()

    def _cmd_configure(self, msg):
        param = msg.get("param")
        self.reset(strategy=msg.get("strategy"), param=None if param is None else float(param))

    def _cmd_compare(self, msg):
        self.compare(msg.get("runs"), msg.get("steps"))

    def view(self) -> dict:
        return self.session.view(self._reward)

    def _state(self) -> dict:
        s = self.session
        out = self.view()
        regret = float(np.sum(s.regret)) if s.regret else 0.0
        status = (f"t = {s.t}: " + ("no pulls yet" if not s.t else
                                    f"last arm {s.last}, reward {self._reward:.3g}; "
                                    f"total reward {sum(s.rewards):.3g}")
                  + (f"; regret so far {regret:.3g}" if s.revealed and s.t else ""))
        cmp = self.comparison
        return dict(payload=_compact(out["payload"]), strategy=s.strategy,
                    param=-1.0 if s.param is None else float(s.param),
                    kind=s.kind, revealed=s.revealed, t=s.t, status=status,
                    curves=_compact(cmp["payload"]) if cmp else "",
                    summary=_compact(cmp["summary"]) if cmp else "[]")

    def _repr_fallback(self) -> dict:
        return mime_bundle(self.view()["payload"])



class _CurveControls(_Player, _Base):
    """What LearningCurveWidget does: record one point per episode (from a training loop in
    a cell, or by playing a run in the background), redraw at most every ``PUSH_EVERY``
    seconds, and re-smooth with another running-mean window."""

    COMMANDS = {"play": "play", "pause": "pause", "step": "_cmd_step", "reset": "_cmd_reset",
                "configure": "_cmd_configure"}
    NO_LOOP = "call step(n) instead"
    PLAY_CHUNK = 5
    #: points per stream the view gets (the running mean is computed on all of them first)
    MAX_POINTS = 800

    def _setup(self, run, window: int, smooth, title: str, x_label: str, chunk: int) -> None:
        from .learning_curve import LearningCurveRecorder

        if callable(run) or run is None:
            self._factory, self._iter = run, None
        else:
            self._factory, self._iter = None, iter(run)
        self.chunk = int(chunk)
        if self.chunk < 1:
            raise ValueError(f"chunk must be at least 1, got {chunk}")
        self._check_window(window)
        self.recorder = LearningCurveRecorder(window=int(window), smooth=tuple(smooth), title=title,
                                              x_label=x_label)
        self.finished = False
        self._last_push = 0.0
        self._start()

    def play(self, _msg=None):
        if self._factory is None and self._iter is None:
            raise ValueError("this curve has no run to play: pass run= (a function that returns an iterator)")
        return super().play()

    def _check_window(self, window) -> int:
        w, limit = int(window), VIEWS["curve"].limits["window"]
        if not limit.min <= w <= limit.max:
            raise ValueError(f"the smoothing window must be {limit.min} to {limit.max} episodes, got {window}")
        return w

    @property
    def n_episodes(self) -> int:
        """Episodes recorded (the longest stream)."""
        return max((len(v) for v in self.recorder.streams.values()), default=0)

    def append(self, push: bool | None = None, **values: float) -> None:
        """Record one episode's values (e.g. ``append(**{"return": G, "length": T})``). The view
        is pushed at most every ``PUSH_EVERY`` seconds; ``push=True`` pushes now."""
        for name, v in values.items():
            v = float(v)
            if not np.isfinite(v):
                raise ValueError(f"{name} = {v}: a learning curve takes finite numbers")
        self.recorder.append(**values)
        now = time.monotonic()
        if push or (push is None and now - self._last_push >= self.PUSH_EVERY):
            self._push()

    def _next(self) -> dict | None:
        if self._iter is None:
            if self._factory is None:
                raise ValueError("this curve has no run to play: pass run= (a function that returns an iterator)")
            self._iter = iter(self._factory())
        try:
            item = next(self._iter)
        except StopIteration:
            self.finished = True
            return None
        if not isinstance(item, dict):
            raise TypeError(f"a run yields one dict of values per episode, got {type(item).__name__}")
        return item

    def step(self, n: int | None = None) -> int:
        """Take ``n`` (default ``chunk``) more episodes from the run; returns how many came."""
        n = self.chunk if n is None else int(n)
        if n < 1:
            raise ValueError(f"step at least one episode, got {n}")
        got = 0
        for _ in range(n):
            item = self._next()
            if item is None:
                break
            self.append(push=False, **item)
            got += 1
        self._push()
        return got

    def _tick(self) -> bool:
        for _ in range(self.PLAY_CHUNK):
            item = self._next()
            if item is None:
                return False
            self.append(push=False, **item)
        return True

    def reset(self) -> None:
        """Forget the curve and start the run again (needs ``run`` to be a function)."""
        if self._factory is None:
            raise ValueError("this run cannot start again: pass run= a function that returns an iterator")
        self.pause()
        from .learning_curve import LearningCurveRecorder

        r = self.recorder
        self.recorder = LearningCurveRecorder(window=r.window, smooth=r.smooth, title=r.title, x_label=r.x_label)
        self._iter, self.finished = None, False
        self._push()

    def configure(self, window=None) -> None:
        if window is not None:
            self.recorder.window = self._check_window(window)
        self._push()

    def _cmd_step(self, msg):
        self.step(msg.get("n"))

    def _cmd_reset(self, _msg):
        self.reset()

    def _cmd_configure(self, msg):
        self.configure(window=msg.get("window"))

    def curve(self) -> dict:
        """The ``rlf.viz.learning-curve/1`` payload the view shows: every stream's running mean
        over all its points, then at most ``MAX_POINTS`` points per stream (first and last kept)."""
        from ._common import nums
        from .bandit import downsample_index
        from .learning_curve import learning_curve_payload, running_mean

        r = self.recorder
        if not r.streams:
            return learning_curve_payload({"return": []}, window=r.window, smooth=r.smooth,
                                          title=r.title, x_label=r.x_label)
        # thin first, then build: a long run costs the push what MAX_POINTS points cost
        ys, xs, means = {}, {}, {}
        for name, values in r.streams.items():
            y = np.asarray(values, dtype=float)
            idx = downsample_index(y.size, self.MAX_POINTS)
            ys[name], xs[name] = y[idx], np.asarray(r.xs[name])[idx]
            if name in r.smooth:
                means[name] = running_mean(y, r.window)[idx]
        payload = learning_curve_payload(ys, window=r.window, x=xs, smooth=(), title=r.title,
                                         x_label=r.x_label)
        for st in payload["streams"]:
            if st["name"] in means:
                st["running_mean"] = nums(means[st["name"]])
        return payload

    def _push(self) -> None:
        self._last_push = time.monotonic()
        super()._push()

    def _state(self) -> dict:
        r = self.recorder
        n = self.n_episodes
        last = {k: v[-1] for k, v in r.streams.items() if v}
        parts = [f"{n:,} episodes"]
        for name in r.smooth:
            if name in r.streams and r.streams[name]:
                tail = r.streams[name][-r.window:]
                parts.append(f"mean {name} of the last {len(tail)}: {np.mean(tail):.3g}")
        if self.finished:
            parts.append("the run has ended")
        return dict(payload=_compact(self.curve()), episodes=n, window=r.window,
                    status="; ".join(parts), last=_compact(last), can_reset=self._factory is not None,
                    finished=self.finished)

    def _repr_fallback(self) -> dict:
        return mime_bundle(self.curve())

def _defaults(view: str) -> dict[str, Any]:
    """The plain attributes of a widget without anywidget: every trait's default, the view's
    name and its spec (what the traits would be before the first push)."""
    traits = {k: list(t.default) if isinstance(t.default, list) else t.default for k, t in VIEWS[view].traits.items()}
    return {**traits, "_rlf_view": view, "_rlf_spec": _compact(spec_payload(view))}


if HAVE_ANYWIDGET:
    _TRAITLETS = {
        "str": traitlets.Unicode, "int": traitlets.Int, "float": traitlets.Float, "bool": traitlets.Bool,
        "list-str": lambda d: traitlets.List(traitlets.Unicode(), d),
        "list-float": lambda d: traitlets.List(traitlets.Float(), d),
    }

    def _traitlet(t: Trait):
        return _TRAITLETS[t.kind](t.default).tag(sync=True)

    class _WidgetMeta(type(anywidget.AnyWidget)):
        """Gives a class with ``VIEW = name`` the synced traits of :data:`VIEWS[name]`, its view's
        name (``_rlf_view``) and the spec its view reads (``_rlf_spec``)."""

        def __new__(mcls, name, bases, ns, **kw):
            view = ns.get("VIEW")
            if view is not None:
                for k, t in VIEWS[view].traits.items():
                    ns.setdefault(k, _traitlet(t))
                ns["_rlf_view"] = traitlets.Unicode(view).tag(sync=True)
                ns["_rlf_spec"] = traitlets.Unicode(_compact(spec_payload(view))).tag(sync=True)
            return super().__new__(mcls, name, bases, ns, **kw)

    class _Front(anywidget.AnyWidget, metaclass=_WidgetMeta):
        """The widget protocol: traits synced with the view, its messages handled one by one."""

        _esm = traitlets.Unicode(widget_esm()).tag(sync=True)

        def __init__(self) -> None:
            super().__init__()
            self.on_msg(lambda _w, content, _buffers: self.handle(content))

        def _hold(self):
            return self.hold_sync()

        def _repr_mimebundle_(self, **kwargs):
            data = self._repr_fallback()
            widget = super()._repr_mimebundle_(**kwargs)
            if isinstance(widget, tuple):
                widget = widget[0]
            data.update(widget or {})
            return data

else:

    class _Front:  # type: ignore[no-redef]
        """Without anywidget: the traits are plain attributes; displays as the static visual."""

        VIEW = ""

        def __init__(self) -> None:
            self.__dict__.update(_defaults(self.VIEW))

        def _hold(self):
            return contextlib.nullcontext()

        def _repr_mimebundle_(self, **kwargs):
            return self._repr_fallback()


# The front comes first: its _hold (one sync message per push) wins over the controls' default.
class GridWorldWidget(_Front, _GridWorldControls):
    """Q-learning on FrozenLake with a live, clickable Q-table (see the module docstring).

    Args are :class:`GridWorldCore`'s, plus ``chunk``: the episodes one *Train* press runs.
    """

    VIEW = "gridworld"

    def __init__(self, desc=None, *, chunk: int = 100, **settings: Any) -> None:
        super().__init__()
        self._setup(GridWorldCore(desc, **settings), chunk)


class BackupWidget(_Front, _BackupControls):
    """One Bellman backup, term by term, on a small MDP (see :class:`rlf.viz.sessions.BackupSession`)."""

    VIEW = "backup"

    def __init__(self, env=None, *, model: str | None = None, gamma: float | None = None,
                 state: int = 0, kind: str = "v", action: int = 0, mode: str = "expectation",
                 policy: str = "uniform") -> None:
        from .sessions import BackupSession

        super().__init__()
        self._setup(BackupSession(env, model=model, gamma=gamma), state, kind, action, mode, policy)


class BanditWidget(_Front, _BanditControls):
    """A k-armed bandit to pull by hand or by a strategy (see :class:`rlf.viz.sessions.BanditSession`)."""

    VIEW = "bandit"

    def __init__(self, strategy: str = "ucb", kind: str = "bernoulli", *, k: int = 4, seed: int = 0,
                 param: float | None = None, reveal: bool = False, means=None,
                 compare_runs: int = 200, compare_steps: int = 500) -> None:
        from .sessions import BanditSession

        super().__init__()
        self._setup(BanditSession(strategy, kind, k=k, seed=seed, param=param, reveal=reveal, means=means),
                    compare_runs, compare_steps)


class LearningCurveWidget(_Front, _CurveControls):
    """A live learning curve with a smoothing control; plays a run or records a loop's
    episodes (see :class:`_CurveControls`)."""

    VIEW = "curve"

    def __init__(self, run=None, *, window: int = 20, smooth=("return", "length"),
                 title: str = "Learning curve", x_label: str = "episode", chunk: int = 10) -> None:
        super().__init__()
        self._setup(run, window, smooth, title, x_label, chunk)
