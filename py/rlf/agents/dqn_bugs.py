"""The textbook's "find the bug" DQN, kept away from the correct rule in :mod:`rlf.agents.dqn`.

``DQNAgent(DQNConfig(bug=...), ...)`` builds a :class:`BuggyDQNAgent`. Each bug of
:data:`rlf.agents.dqn.BUGS` changes one piece of the update, and each has a test of the symptom
that key documents (``tests/py/test_agents_dqn_bugs.py``):

* ``online_target``: :meth:`BuggyDQNAgent.targets` reads ``max_a' Q(s', a'; theta)`` from the
  online net (Double DQN's choice then means nothing: the online net both chooses and evaluates);
* ``grad_through_target`` (with ``online_target``): the target is differentiated too, so the step
  follows the full gradient of ``(Q(s, a) - r - gamma^n max_a' Q(s', a'))^2``, PyTorch's result
  without ``torch.no_grad()``;
* ``no_zero_grad``: the gradient buffers are never reset and sum every past update;
* ``broadcast``: the loss compares a (B, 1) column with a (B,) row, i.e. every prediction with
  every target, and pulls each Q(s, a) to the mean target.
"""

from __future__ import annotations

import numpy as np

from ..nn import clip_grad_norm
from .dqn import DQNAgent
from .replay import Batch

__all__ = ["BuggyDQNAgent"]


class BuggyDQNAgent(DQNAgent):
    """:class:`DQNAgent` with the bugs of ``cfg.bug`` (see the module docstring)."""

    def targets(self, batch: Batch) -> np.ndarray:
        if "online_target" not in self.bugs:
            return super().targets(batch)
        next_v = self.q.forward(batch.next_obs).max(axis=1)
        return batch.rewards + self.discount * (1.0 - batch.terminated) * next_v

    def _loss(self, q_sa: np.ndarray, y: np.ndarray, weights) -> tuple[float, np.ndarray]:
        if "broadcast" not in self.bugs:
            return self.loss_fn(q_sa, y, weights=weights)
        # (B, 1) - (B,) -> (B, B): every prediction regressed on every target
        pred, targ = np.broadcast_arrays(q_sa[:, None], y[None, :])
        loss, g2 = self.loss_fn(pred, targ)
        return loss, g2.sum(axis=1)

    def update(self, batch: Batch) -> float:
        b = len(batch.actions)
        rows = np.arange(b)
        y = self.targets(batch)
        through = "grad_through_target" in self.bugs  # DQNConfig.bugs() ensures online_target
        # with the gradient through the target: one forward over [s; s'], both halves cached
        x = np.concatenate([batch.obs, batch.next_obs]) if through else batch.obs
        q_all = self.q.forward(x)
        q_sa = q_all[rows, batch.actions]
        loss, g = self._loss(q_sa, y, batch.weights)
        grad_q = np.zeros_like(q_all)
        grad_q[rows, batch.actions] = g
        if through:  # dL/dy flows into max_a' Q(s', a'; theta), times dy/dmax = gamma^n (1 - term)
            a_next = q_all[b:].argmax(axis=1)
            grad_q[b + rows, a_next] = -g * self.discount * (1.0 - batch.terminated)
        if "no_zero_grad" not in self.bugs:
            self.opt.zero_grad()
        self.q.backward(grad_q)
        cfg = self.cfg
        if cfg.max_grad_norm is not None:
            clip_grad_norm(self.opt.grads, cfg.max_grad_norm)
        self.opt.step()
        if cfg.prioritized:
            self.buffer.update_priorities(batch.indices, y - q_sa)
        self.updates += 1
        return loss
