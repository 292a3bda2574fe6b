"""Linear ODE systems: the integrator's verification problems and checkpoint test subject.

``FirstOrderODE``: ẏ = A y for one node with k components (order-1 block). ``SecondOrderODE``:
m ẍ + c ẋ + k x = 0 per node (order-2 block). Each can expose the mass alone (explicit
predictor–multicorrector) or the full linear tangent (implicit generalized-α).
"""

from __future__ import annotations

import numpy as np

from .blocks import Block, DtLimit, Tangent
from .interfaces import System


class FirstOrderODE(System):
    """ẏ = A y with y of k components on one node. Residual R = ẏ − A y."""

    def __init__(self, a: np.ndarray, y0, full_tangent: bool = False):
        self.a = np.atleast_2d(np.asarray(a, dtype=float))
        k = self.a.shape[0]
        y0 = np.asarray(y0, dtype=float).reshape(1, k)
        self.block = Block(name="ode", order=1, q=[y0.copy(), (self.a @ y0[0])[None, :]])
        self.blocks = [self.block]
        eye = np.eye(k)[None]
        self._tangent = Tangent(by_order=[-self.a[None] if full_tangent else None, eye])

    def evaluate(self, t, dt):
        b = self.block
        b.residual[0] = b.qa[1][0] - self.a @ b.qa[0][0]
        return {b.name: self._tangent}

    def accept_step(self, t_new, dt):
        pass

    def stable_dt(self):
        return [DtLimit(np.inf, "linear ODE")]

    def state_dict(self):
        return {"q0": self.block.q[0].copy(), "q1": self.block.q[1].copy()}

    def load_state_dict(self, state):
        self.block.q[0][...] = state["q0"]
        self.block.q[1][...] = state["q1"]


class SecondOrderODE(System):
    """m ẍ + c ẋ + k x = 0 on each of n independent nodes (one component each)."""

    def __init__(self, m, c, k, x0, v0, full_tangent: bool = False):
        self.m, self.c, self.k = (np.atleast_1d(np.asarray(v, float))[:, None] for v in (m, c, k))
        x0 = np.atleast_1d(np.asarray(x0, float))[:, None]
        v0 = np.atleast_1d(np.asarray(v0, float))[:, None]
        a0 = -(self.c * v0 + self.k * x0) / self.m
        self.block = Block(name="oscillator", order=2, q=[x0.copy(), v0.copy(), a0])
        self.blocks = [self.block]
        self._tangent = Tangent(by_order=[self.k if full_tangent else None,
                                          self.c if full_tangent else None, self.m])

    def evaluate(self, t, dt):
        b = self.block
        b.residual[...] = self.m * b.qa[2] + self.c * b.qa[1] + self.k * b.qa[0]
        return {b.name: self._tangent}

    def accept_step(self, t_new, dt):
        pass

    def stable_dt(self):
        return [DtLimit(np.inf, "linear ODE")]

    def state_dict(self):
        return {f"q{i}": q.copy() for i, q in enumerate(self.block.q)}

    def load_state_dict(self, state):
        for i, q in enumerate(self.block.q):
            q[...] = state[f"q{i}"]


def amplification_matrix(make_system, integrator, dt: float) -> np.ndarray:
    """The one-step map of the full state (all derivatives), measured by stepping unit states."""
    system = make_system()
    b = system.blocks[0]
    flat = np.concatenate([q.ravel() for q in b.q])
    n = flat.size
    amp = np.empty((n, n))
    for j in range(n):
        e = np.zeros(n)
        e[j] = 1.0
        _set_flat(b, e)
        integrator.step(system, 0.0, dt)
        amp[:, j] = np.concatenate([q.ravel() for q in b.q])
    return amp


def _set_flat(block: Block, flat: np.ndarray) -> None:
    size = block.q[0].size
    for i, q in enumerate(block.q):
        q[...] = flat[i * size:(i + 1) * size].reshape(q.shape)


def spectral_radius(amp: np.ndarray) -> float:
    return float(np.max(np.abs(np.linalg.eigvals(amp))))
