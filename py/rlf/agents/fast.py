"""Speed paths of the deep-RL agents: the same numbers as the plain code, fewer calls in Pyodide.

Nothing here changes what an algorithm computes; each helper has a test that it equals the
plain path it stands in for (``tests/py/test_agents_speed_paths.py``):

* :func:`flatten` re-homes a net's parameters and gradients as views into one flat vector, so
  the optimiser and the target-network update are a handful of numpy calls per net instead of a
  handful per tensor (elementwise the same float operations: exactly the same results);
* :func:`act1`, epsilon-greedy for a single observation with Python scalars (the same random
  draws and the same argmax as :meth:`rlf.agents.DQNAgent.act`);
* :func:`gym_make_step`, the env's own ``step`` when ``gymnasium.make``'s three pass-through
  wrappers are all that wrap it (the caller keeps the step count for the time limit).

In Pyodide a numpy call costs microseconds and a wrapper layer tens of them, which a one-env
DQN loop pays at every step; in CPython the difference is small.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..nn import Module

__all__ = ["FlatParams", "flatten", "params_of", "act1", "gym_make_step"]


def _modules(module: Module) -> list[Module]:
    out = [module]
    for _, child in module.children():
        out += _modules(child)
    return out


class FlatParams(Module):
    """A parameter-less view of a flattened net as one ``theta`` tensor (and its gradient)."""

    def __init__(self, theta: np.ndarray, grad: np.ndarray) -> None:
        super().__init__()
        self.params = {"theta": theta}
        self.grads = {"theta": grad}


def flatten(module: Module) -> FlatParams:
    """Re-home every parameter and gradient of ``module`` as a view into one flat vector.

    Values are unchanged; layers keep updating their (view) arrays in place, so the vectors
    always hold the current parameters and accumulated gradients. The view is remembered on the
    module (:func:`params_of`).

    Example:
        >>> from rlf.nn import mlp
        >>> net = mlp([2, 3, 1], rng=np.random.default_rng(0)); flat = flatten(net)
        >>> flat.params["theta"].shape, np.shares_memory(flat.params["theta"], net.layers[0].params["W"])
        ((13,), True)
    """
    mods = _modules(module)
    arrays = [p for m in mods for p in m.params.values()]
    theta = np.empty(sum(p.size for p in arrays), np.result_type(*arrays))
    grad = np.zeros_like(theta)
    off = 0
    for m in mods:
        for k, p in list(m.params.items()):
            n = p.size
            theta[off:off + n] = p.ravel()
            m.params[k] = theta[off:off + n].reshape(p.shape)
            grad[off:off + n] = m.grads[k].ravel()
            m.grads[k] = grad[off:off + n].reshape(p.shape)
            off += n
    module._flat = FlatParams(theta, grad)
    return module._flat


def params_of(module: Module) -> Module:
    """What an optimiser or a target update should iterate over: the flat view of a
    :func:`flatten`-ed net (one tensor), else the net itself (one tensor per layer)."""
    return getattr(module, "_flat", module)


def act1(q: Module, rng: np.random.Generator, n_actions: int, obs: np.ndarray, epsilon: float) -> int:
    """Epsilon-greedy for one observation ``(1, obs_dim)``, as a Python int.

    The same two uniform draws as the batched rule (``rng.random((2, 1))`` gives the same two
    numbers as ``rng.random(2)``), as Python floats, and the forward pass only when exploiting.
    """
    u0, u1 = rng.random(2).tolist()
    return int(u1 * n_actions) if u0 < epsilon else int(q.forward(obs)[0].argmax())


def gym_make_step(env: Any) -> tuple | bool | None:
    """``(unwrapped.step, max_episode_steps)`` when ``env`` is wrapped in exactly what
    ``gymnasium.make`` adds (TimeLimit, OrderEnforcing, PassiveEnvChecker) and the checker has
    seen its first step; ``None`` when it is that chain but the first step is still to come
    (ask again later); ``False`` for anything else (a student's reward shaping, a recorder).

    Those three are pass-throughs once the env has been reset and stepped once: a step limit, a
    reset-before-step check and a first-step check. The caller counts steps itself (the episode
    length it tracks anyway) and truncates at ``max_episode_steps``. Only public attributes are
    read: the wrappers' ``env``, the checker's ``checked_step`` and ``env.spec``.
    """
    try:
        from gymnasium.wrappers.common import OrderEnforcing, PassiveEnvChecker, TimeLimit
    except ImportError:
        return False
    chain, w = [], env
    while hasattr(w, "env"):
        chain.append(w)
        w = w.env
    if [type(c) for c in chain] != [TimeLimit, OrderEnforcing, PassiveEnvChecker]:
        return False
    spec = env.spec
    if spec is None or spec.max_episode_steps is None:
        return False
    if not chain[2].checked_step:
        return None  # decide again after the checker's first step
    return w.step, int(spec.max_episode_steps)
