"""Two-way widgets: the course's visualisers, driven by the kernel and driving it back.

:class:`GridWorldWidget` puts a tabular learner on a FrozenLake-style map beside its Q-table
heatmap. The student steps one episode, trains, plays and pauses, moves the alpha / epsilon /
gamma sliders (the learner is then retrained on the same number of episodes, so the effect
of the setting is seen at equal experience), clicks a state to see its Q-values and its
Bellman backup under the true model, and paints holes, ice and the goal (the kernel's env
is rebuilt from the new map). Every number the view shows is computed here, with
:func:`rlf.tabular.td_control` and :func:`rlf.viz.backup_payload`; the page only renders.

The widget is an `anywidget <https://anywidget.dev>`_ (the Jupyter widget protocol with
traitlets), so it works wherever Jupyter widgets do. Its model state is the payloads the
static visualisers take (``rlf.viz.q-table/1``, ``rlf.viz.backup/1``) plus the controls; the
front end is the site's own renderer, bundled from ``site/src/viz/widget.js`` into
``rlf/viz/static/widget.js`` by the build. Without anywidget (plain CPython, nbconvert) the
same class still trains and answers, and displays as the static visual (text or PNG).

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

__all__ = ["GridWorldCore", "GridWorldWidget", "widget_esm", "HAVE_ANYWIDGET"]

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
        self.alpha, self.epsilon, self.gamma = float(alpha), float(epsilon), float(gamma)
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
        for name in ("alpha", "epsilon", "gamma"):
            if settings.get(name) is not None:
                value = float(settings[name])
                lo, hi = (1e-4, 1.0) if name == "alpha" else (0.0, 1.0)
                if not lo <= value <= hi:
                    raise ValueError(f"{name} must be in [{lo}, {hi}], got {value}")
                new[name] = value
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


class _Controls:
    """What GridWorldWidget does, with or without a front end (the traits are plain attributes
    without anywidget)."""

    # the chunk a Play tick trains, and the least time between two pushed views while playing
    PLAY_CHUNK = 10
    PUSH_EVERY = 0.08

    def _setup(self, core: GridWorldCore, chunk: int) -> None:
        self.core = core
        self.chunk = int(chunk)
        self._task = None
        self.interactions = 0
        self._push()

    # commands (the view sends {"cmd": ...}; Python callers use the methods)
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

    def play(self, max_episodes: int = MAX_EPISODES):
        """Train in chunks in the background (an asyncio task) until paused, or ``max_episodes``
        more (at most the widget's cap); the view is pushed at most every ``PUSH_EVERY`` seconds (12.5 a second)."""
        if self._task is not None and not self._task.done():
            self.running = True  # a Pause the loop has not seen yet is taken back
            return self._task
        try:
            loop = asyncio.get_running_loop()
        except RuntimeError:
            if sys.platform != "emscripten":
                raise ValueError("Play needs a running event loop (a notebook kernel); call train(n) instead")
            # a comm handler in Pyodide runs outside a task, on its WebLoop (always running)
            loop = asyncio.get_event_loop_policy().get_event_loop()
        self.running = True
        self._task = loop.create_task(self._play(int(max_episodes)))
        return self._task

    def pause(self) -> None:
        self.running = False

    async def _play(self, max_episodes: int) -> None:
        goal = min(self.core.episodes + max_episodes, MAX_EPISODES)
        last = 0.0
        try:
            while self.running and self.core.episodes < goal:
                self.core.train(min(self.PLAY_CHUNK, goal - self.core.episodes))
                now = time.monotonic()
                if now - last >= self.PUSH_EVERY:
                    self._push()
                    last = now
                await asyncio.sleep(0.001)  # lets the kernel read the next message (Pause)
        finally:
            self.running = False
            self._push()

    def handle(self, msg: dict) -> None:
        """One message from the view. Bad input is reported in ``status``, never raised."""
        self.interactions += 1
        try:
            cmd = msg.get("cmd") if isinstance(msg, dict) else None
            if cmd == "step":
                self.step_episode()
            elif cmd == "train":
                self.train()
            elif cmd == "play":
                self.play()
            elif cmd == "pause":
                self.pause()
            elif cmd == "reset":
                self.reset()
            elif cmd == "select":
                self.select_state(int(msg["state"]))
            elif cmd == "paint":
                self.paint(int(msg["state"]), str(msg["letter"]))
            elif cmd == "configure":
                self.configure(**{k: msg.get(k) for k in ("alpha", "epsilon", "gamma", "algorithm")})
            elif cmd == "ping":
                self._push()
            else:
                raise ValueError(f"unknown command {cmd!r}")
        except (ValueError, TypeError, KeyError, RuntimeError) as e:
            self._push()  # the whole state again: nothing of the refused command is kept
            self.status = f"Not done: {e}"
        finally:
            # every message is answered, also those that change nothing (a Pause with no Play)
            self.ack = self.interactions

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
                    success=-1.0 if rate is None else rate, ack=self.interactions)

    def _hold(self):
        """Batches the trait changes of one push (the widget: one sync message)."""
        return contextlib.nullcontext()

    def _push(self) -> None:
        state = self._state()
        with self._hold():
            for k, v in state.items():
                setattr(self, k, v)

    def _repr_fallback(self) -> dict:
        return mime_bundle(self.core.payload())


if HAVE_ANYWIDGET:

    class GridWorldWidget(_Controls, anywidget.AnyWidget):
        """Q-learning on FrozenLake with a live, clickable Q-table (see the module docstring).

        Args are :class:`GridWorldCore`'s, plus ``chunk``: the episodes one *Train* press runs.
        """

        _esm = traitlets.Unicode(widget_esm()).tag(sync=True)
        payload = traitlets.Unicode("").tag(sync=True)  # rlf.viz.q-table/1, as JSON text
        detail = traitlets.Unicode("{}").tag(sync=True)  # the selected state (with rlf.viz.backup/1)
        desc = traitlets.List(traitlets.Unicode()).tag(sync=True)
        episodes = traitlets.Int(0).tag(sync=True)
        alpha = traitlets.Float(0.1).tag(sync=True)
        epsilon = traitlets.Float(0.1).tag(sync=True)
        gamma = traitlets.Float(0.99).tag(sync=True)
        algorithm = traitlets.Unicode("q_learning").tag(sync=True)
        selected = traitlets.Int(-1).tag(sync=True)
        running = traitlets.Bool(False).tag(sync=True)
        status = traitlets.Unicode("").tag(sync=True)
        success = traitlets.Float(-1.0).tag(sync=True)
        chunk = traitlets.Int(100).tag(sync=True)
        ack = traitlets.Int(0).tag(sync=True)

        def __init__(self, desc=None, *, chunk: int = 100, **settings: Any) -> None:
            super().__init__()
            self._setup(GridWorldCore(desc, **settings), chunk)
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

    class GridWorldWidget(_Controls):  # type: ignore[no-redef]
        """Without anywidget: the same learner and commands; displays as the static Q-table."""

        def __init__(self, desc=None, *, chunk: int = 100, **settings: Any) -> None:
            self.selected, self.running, self.status = -1, False, ""
            self._setup(GridWorldCore(desc, **settings), chunk)

        def _repr_mimebundle_(self, **kwargs):
            return self._repr_fallback()
