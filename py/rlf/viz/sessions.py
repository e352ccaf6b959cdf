"""Interactive sessions: the state behind one backup explorer or one hand-played bandit.

The playground pages (:mod:`rlf.playground`, in a Web Worker) and the notebook widgets
(:mod:`rlf.viz.widgets`, in the kernel) drive the same classes, so a page and a lesson show
the same numbers for the same clicks. There is no RL logic here: values come from
:mod:`rlf.tabular` (``value_iteration``, ``q_from_v``), arms and agents from
:mod:`rlf.envs` and :mod:`rlf.bandits`, pictures from :mod:`rlf.viz` payloads.

>>> b = BackupSession(model="three_state_chain")
>>> b.sweep(1)["v"], b.sweep(1)["v"]
([5.0, 10.0, 0.0], [10.0, 10.0, 0.0])
>>> p = BackupSession(model="frozen_lake").view(14)["payload"]
>>> p["variants"]["expectation"]["result"], p["variants"]["optimality"]["result"]
(0.25, 0.333333)
>>> h = BanditSession("eps", "bernoulli", k=2, seed=0)
>>> out = h.pull(1); out["payload"]["counts"], out["arm"]
([0, 1], 1)
"""

from __future__ import annotations

import math

import numpy as np

from ._common import nums
from .backup import backup_payload, value_iteration_sweep_payload
from .bandit import bandit_payload

__all__ = ["BACKUP_MODELS", "BANDIT_STRATEGIES", "BackupSession", "BanditComparison", "BanditSession",
           "bandit_testbed", "make_bandit_agent", "strategy_list"]

#: Stopping threshold of the sweeps (the rlf.tabular default).
THETA = 1e-10
GRID_ACTIONS = ("left", "down", "right", "up")
POLICIES = ("uniform", "greedy")
KINDS = ("v", "q")
MODES = ("expectation", "optimality")


def _frozen_lake():
    import gymnasium as gym

    return gym.make("FrozenLake-v1", is_slippery=True).unwrapped


def _model(name):
    def make():
        from rlf import envs

        return getattr(envs, name)()

    return make


#: id -> (title, constructor, default gamma): the small MDPs the explorers offer.
BACKUP_MODELS = {
    "frozen_lake": ("FrozenLake 4x4 (slippery, gymnasium)", _frozen_lake, 0.9),
    "two_by_two": ("2x2 grid (worked example 1)", _model("two_by_two"), 0.9),
    "five_by_five": ("5x5 robot grid", _model("five_by_five"), 0.9),
    "three_state_chain": ("3-state chain (exercise B1)", _model("three_state_chain"), 0.5),
}


def _grid_facts(env, n_states: int):
    """(shape, cell labels, action names) of a tabular env: FrozenLake's ``desc``, an rlf
    GridWorld's ``layout``, or a plain row of states."""
    desc = getattr(env, "desc", None)
    if desc is not None:
        labels = [c.decode() if isinstance(c, bytes) else str(c) for c in np.asarray(desc).ravel()]
        return (int(env.nrow), int(env.ncol)), labels, list(GRID_ACTIONS)
    layout = getattr(env, "layout", None)
    if layout is not None:
        return (int(env.nrow), int(env.ncol)), list("".join(layout)), list(env.action_names)
    n_actions = len(env.P[0])
    return (1, n_states), [""] * n_states, [f"a{a}" for a in range(n_actions)]


class BackupSession:
    """One backup explorer: an MDP, a value table V (zeros at the start) and the sweeps applied.

    Args:
        env: any tabular env with ``P[s][a] = [(p, s', r, done), ...]`` (gymnasium's toy-text
            envs, rlf GridWorlds); or ``model``, one of :data:`BACKUP_MODELS`.
        gamma: the discount (default: the model's, or 0.9).
    """

    def __init__(self, env=None, *, model: str | None = None, gamma: float | None = None,
                 title: str | None = None) -> None:
        from rlf.envs import tabular_model

        default_gamma = 0.9
        if env is None:
            model = model or "frozen_lake"
            if model not in BACKUP_MODELS:
                raise ValueError(f"unknown model {model!r}: one of {sorted(BACKUP_MODELS)}")
            title_, make, default_gamma = BACKUP_MODELS[model]
            env = make()
            title = title or title_
        elif model is not None:
            raise ValueError("pass an env or a model name, not both")
        env = getattr(env, "unwrapped", env)
        if not hasattr(env, "P"):
            raise ValueError("the env needs a model: P[s][a] = [(p, s', r, done), ...]")
        self.model_id = model
        self.env, self.P = env, env.P
        self.model = tabular_model(env)
        self.gamma = float(default_gamma if gamma is None else gamma)
        if not 0.0 <= self.gamma <= 1.0:
            raise ValueError(f"gamma must be in [0, 1], got {self.gamma}")
        self.shape, self.labels, self.actions = _grid_facts(env, self.model.n_states)
        self.title = title or f"{type(env).__name__} ({self.model.n_states} states)"
        self.reset()

    def info(self) -> dict:
        return {"model": self.model_id, "title": self.title, "shape": list(self.shape),
                "labels": self.labels, "actions": self.actions,
                "terminal": [bool(t) for t in self.model.terminal], "gamma": self.gamma,
                "n_states": self.model.n_states}

    def reset(self) -> dict:
        """V back to zeros."""
        self.v = np.zeros(self.model.n_states)
        self.sweeps = 0
        return {"sweeps": 0, "v": nums(self.v)}

    def names(self):
        return [f"s{s}" for s in range(self.model.n_states)], list(self.actions)

    def check(self, state: int, kind: str = "v", action: int = 0, mode: str = "expectation",
              policy: str = "uniform") -> tuple[int, str, int, str, str]:
        """The view's choices, checked (a bad one is refused with a clear message)."""
        s, a = int(state), int(action)
        if not 0 <= s < self.model.n_states:
            raise ValueError(f"state {s} is not in the model (0..{self.model.n_states - 1})")
        if kind not in KINDS:
            raise ValueError(f"kind must be one of {KINDS}, got {kind!r}")
        if not 0 <= a < self.model.n_actions:
            raise ValueError(f"action {a} is not in the model (0..{self.model.n_actions - 1})")
        if mode not in MODES:
            raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
        if policy not in POLICIES:
            raise ValueError(f"policy must be one of {POLICIES}, got {policy!r}")
        return s, kind, a, mode, policy

    def view(self, state: int = 0, kind: str = "v", action: int = 0, mode: str = "expectation",
             policy: str = "uniform") -> dict:
        """The backup diagram of ``state`` (kind "v") or ``(state, action)`` (kind "q") on the
        current V (Q = one-step lookahead on V), with pi uniform or greedy w.r.t. that Q."""
        from rlf.tabular import greedy_policy, policy_matrix, q_from_v

        s, kind, a, mode, policy = self.check(state, kind, action, mode, policy)
        m = self.model
        q = q_from_v(m, self.v, self.gamma)
        pi = None if policy == "uniform" else policy_matrix(greedy_policy(q), m.n_actions)
        snames, anames = self.names()
        payload = backup_payload(self.P, s, v=self.v if kind == "v" else None,
                                 q=q if kind == "q" else None, pi=pi, gamma=self.gamma, kind=kind,
                                 action=a if kind == "q" else None, mode=mode,
                                 state_names=snames, action_names=anames)
        return {"payload": payload, "sweeps": self.sweeps, "v": nums(self.v)}

    def sweep(self, sweeps: int = 1) -> dict:
        """Apply ``sweeps`` synchronous value-iteration sweeps to V (:func:`value_iteration`)."""
        from rlf.tabular import value_iteration

        res = value_iteration(self.model, self.gamma, theta=THETA, max_sweeps=max(1, int(sweeps)),
                              v0=self.v)
        self.v = res.v
        self.sweeps += res.sweeps
        return {"sweeps": self.sweeps, "v": nums(res.v), "converged": bool(res.converged),
                "delta": float(res.deltas[-1])}

    def sweep_payload(self, in_place: bool = False) -> dict:
        """The next value-iteration sweep on the current V, state by state."""
        snames, anames = self.names()
        payload = value_iteration_sweep_payload(
            self.P, self.v, gamma=self.gamma, terminal=self.model.terminal, in_place=bool(in_place),
            shape=self.shape, state_names=snames, action_names=anames,
            title=f"Value-iteration sweep {self.sweeps + 1} ({'in place' if in_place else 'synchronous'})")
        return {"payload": payload, "sweeps": self.sweeps}


#: id -> (title, parameter name, default): the strategies a bandit session can play.
BANDIT_STRATEGIES = {
    "eps": ("\u03b5-greedy", "epsilon", 0.1),
    "ucb": ("UCB1", "c", math.sqrt(2.0)),
    "boltzmann": ("Boltzmann", "tau", 0.1),
    "thompson": ("Thompson sampling", None, None),
}


def strategy_list() -> list[dict]:
    """The strategies as the views list them: id, title, parameter name and its default.

    >>> [s["id"] for s in strategy_list()]
    ['eps', 'ucb', 'boltzmann', 'thompson']
    """
    from .widget_spec import VIEWS

    limits = VIEWS["bandit"].limits  # the parameter's range: the view's input takes it from here
    return [{"id": k, "title": t, "param": p, "default": d,
             **({"min": limits[k].min, "max": limits[k].max, "step": limits[k].step} if k in limits else {})}
            for k, (t, p, d) in BANDIT_STRATEGIES.items()]


def make_bandit_agent(strategy: str, param: float | None, kind: str):
    """The :mod:`rlf.bandits` agent of a strategy id (``param=None``: its default)."""
    from rlf.bandits import UCB1, BoltzmannBandit, EpsilonGreedyBandit, ThompsonBernoulli, ThompsonGaussian

    if strategy not in BANDIT_STRATEGIES:
        raise ValueError(f"unknown strategy {strategy!r}: one of {list(BANDIT_STRATEGIES)}")
    title, name, default = BANDIT_STRATEGIES[strategy]
    from .widget_spec import VIEWS

    value = default if param is None else float(param)
    if strategy in VIEWS["bandit"].limits:
        value = VIEWS["bandit"].limits[strategy].check(f"{title}'s {name}", value)
    if strategy == "eps":
        return EpsilonGreedyBandit(value)
    if strategy == "ucb":
        return UCB1(value)
    if strategy == "boltzmann":
        return BoltzmannBandit(value)
    return ThompsonBernoulli() if kind == "bernoulli" else ThompsonGaussian()


def bandit_testbed(kind: str, k: int, n_runs: int, seed: int, means=None):
    """``n_runs`` problems: drawn by the testbed (``means=None``) or all with the given means."""
    from rlf.envs import BanditTestbed

    if means is not None:
        if kind not in ("gaussian", "bernoulli"):
            raise ValueError("kind must be 'gaussian' or 'bernoulli'")
        return BanditTestbed(list(means), kind=kind, n_runs=int(n_runs), seed=int(seed))
    if kind == "gaussian":
        return BanditTestbed.gaussian_testbed(k=int(k), n_runs=int(n_runs), seed=int(seed))
    if kind == "bernoulli":
        return BanditTestbed.bernoulli_testbed(k=int(k), n_runs=int(n_runs), seed=int(seed))
    raise ValueError("kind must be 'gaussian' or 'bernoulli'")


class BanditSession:
    """One bandit problem (``k`` arms drawn by the testbed from ``seed``, or the given ``means``)
    and one agent whose statistics the student watches while pulling arms by hand or letting
    the agent pull.

    The true means stay hidden until :meth:`reveal`; the regret curve is kept all along.
    """

    def __init__(self, strategy: str = "ucb", kind: str = "bernoulli", k: int = 4, seed: int = 0,
                 param: float | None = None, reveal: bool = False, means=None) -> None:
        if means is not None:
            means = [float(m) for m in means]
            k = len(means)
        if not 2 <= int(k) <= 20:
            raise ValueError(f"a bandit here has 2 to 20 arms, got {k}")
        self.strategy, self.kind, self.k, self.seed = strategy, kind, int(k), int(seed)
        self.param, self.means = param, means
        self.agent = make_bandit_agent(strategy, param, kind)
        self.tb = bandit_testbed(kind, self.k, 1, self.seed, means)
        self.agent.reset(self.tb.k, 1, np.random.default_rng(self.seed + 1))
        self.regret: list[float] = []
        self.optimal: list[float] = []
        self.rewards: list[float] = []
        self.revealed = bool(reveal)
        self.last: int | None = None

    @property
    def t(self) -> int:
        return int(self.agent.t)

    def reveal(self, on: bool = True) -> None:
        self.revealed = bool(on)

    def view(self, reward: float | None = None) -> dict:
        from rlf.bandits import UCB1, ThompsonBernoulli, ThompsonGaussian

        agent, tb = self.agent, self.tb
        counts = agent.n[0].astype(int)
        bonus = posterior = None
        ucb_c = None
        if isinstance(agent, UCB1):
            # the bonus UCB1.select adds to Q at the next pull: c * sqrt(ln t / N(a)); untried = 0
            t = agent.t + 1
            with np.errstate(divide="ignore", invalid="ignore"):
                b = agent.c * np.sqrt(math.log(t) / agent.n[0])
            bonus = np.where(agent.n[0] > 0, b, 0.0)
            ucb_c = agent.c
        elif isinstance(agent, ThompsonBernoulli):
            posterior = {"alpha": agent.a0 + agent.successes[0],
                         "beta": agent.b0 + agent.n[0] - agent.successes[0]}
        elif isinstance(agent, ThompsonGaussian):
            mean, std = agent.posterior()
            posterior = {"mean": mean[0], "std": std[0]}
        optimal = np.cumsum(self.optimal) / np.arange(1, len(self.optimal) + 1) * 100.0
        payload = bandit_payload(
            counts, agent.q[0], ucb_bonus=bonus, posterior=posterior, ucb_c=ucb_c,
            regret=np.cumsum(self.regret) if self.regret else None,
            pct_optimal=optimal if self.regret else None,
            true_means=tb.means[0] if self.revealed else None,
            interactive=True, last_arm=self.last, n_grid=81,
            title=f"{agent.name} on a {tb.k}-armed {self.kind} bandit")
        return {"payload": payload, "reward": reward, "arm": self.last, "t": self.t,
                "true_means": nums(tb.means[0]) if self.revealed else None}

    def pull(self, arm: int | None = None) -> dict:
        """Pull ``arm`` (or, with ``arm=None``, the arm the agent selects) and update the agent."""
        agent, tb = self.agent, self.tb
        if arm is None:
            a = agent.select()
        else:
            if not 0 <= int(arm) < tb.k:
                raise ValueError(f"arm {arm} out of range 0..{tb.k - 1}")
            a = np.array([int(arm)])
        gap = float(tb.regret(a)[0])
        reward = tb.pull(a)
        agent.update(a, reward)
        self.regret.append(gap)
        self.optimal.append(1.0 if gap <= 0 else 0.0)
        self.rewards.append(float(reward[0]))
        self.last = int(a[0])
        return self.view(reward=float(reward[0]))


class BanditComparison:
    """Strategies compared on one testbed: every strategy plays the same ``n_runs`` problems
    (testbed seed ``seed``) with its own agent seed, as in :func:`rlf.bandits.compare_agents`.

    >>> c = BanditComparison("gaussian", k=3, n_runs=20, n_steps=100)
    >>> out = c.run("ucb", 2.0)
    >>> [s["name"] for s in out["payload"]["streams"]], out["summary"][0]["name"]
    (['regret-ucb', 'optimal-ucb'], 'UCB1(c=2)')
    """

    def __init__(self, kind: str = "gaussian", k: int = 10, n_runs: int = 200, n_steps: int = 1000,
                 seed: int = 0, means=None) -> None:
        if means is not None:
            k = len(means)
        if not (2 <= int(k) <= 20 and 1 <= int(n_runs) <= 5000 and 1 <= int(n_steps) <= 20000):
            raise ValueError("need 2 <= k <= 20, 1 <= runs <= 5000, 1 <= steps <= 20000")
        if kind not in ("gaussian", "bernoulli"):
            raise ValueError("kind must be 'gaussian' or 'bernoulli'")
        self.kind, self.k, self.n_runs, self.n_steps, self.seed = kind, int(k), int(n_runs), int(n_steps), int(seed)
        self.means = None if means is None else [float(m) for m in means]
        self.results: dict = {}

    def info(self) -> dict:
        return {"kind": self.kind, "k": self.k, "n_runs": self.n_runs, "n_steps": self.n_steps,
                "done": list(self.results)}

    def run(self, strategy: str, param: float | None = None) -> dict:
        """Run one strategy (:func:`rlf.bandits.run_testbed`); returns a ``rlf.viz.learning-curve/1``
        payload of all strategies run so far (regret and % optimal panels) and a summary."""
        from rlf.bandits import run_testbed

        from .learning_curve import learning_curve_payload

        order = list(BANDIT_STRATEGIES)
        agent = make_bandit_agent(strategy, param, self.kind)
        agent_seed = int(np.random.SeedSequence([self.seed, order.index(strategy)]).generate_state(1)[0])
        res = run_testbed(agent, bandit_testbed(self.kind, self.k, self.n_runs, self.seed, self.means),
                          self.n_steps, seed=agent_seed)
        self.results[strategy] = res
        streams, labels = {}, {}
        for sid in order:
            if sid not in self.results:
                continue
            r = self.results[sid]
            streams[f"regret-{sid}"] = r.regret
            streams[f"optimal-{sid}"] = 100.0 * r.optimal_action
            labels[f"regret-{sid}"] = labels[f"optimal-{sid}"] = r.name
        where = "testbed" if self.means is None else "bandit"
        payload = learning_curve_payload(streams, smooth=(), x_label="step",
                                         title=f"{self.k}-armed {self.kind} {where}, {self.n_runs} runs")
        # Group the streams into two panels (regret, % optimal); labels name the agents.
        payload["panels"] = [{"id": "regret", "title": "Cumulative regret"},
                             {"id": "optimal", "title": "% optimal action"}]
        for s in payload["streams"]:
            s["panel"] = s["name"].split("-")[0]
            s["label"] = labels[s["name"]] + (" regret" if s["panel"] == "regret" else " % optimal")
        tail = max(1, self.n_steps // 10)
        summary = [{"id": sid, "name": r.name, "final_regret": round(float(r.regret[-1]), 3),
                    "pct_optimal_last": round(100.0 * float(r.optimal_action[-tail:].mean()), 1)}
                   for sid, r in ((s, self.results[s]) for s in order if s in self.results)]
        return {"payload": payload, "summary": summary, "done": list(self.results)}
