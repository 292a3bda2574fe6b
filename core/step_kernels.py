"""The generalized-α step's arithmetic on one block, a loop per array instead of numpy's three
to five temporaries per level: the α-levels of a pass and the update by Δ with its finiteness
check, and the predictor (formulas: :mod:`~blastfsi.core.integrator`).

Each entry is formed by the same operations in the same order as the numpy twins
:func:`alpha_level`, :func:`update` and :func:`predict`, so the results are the same bits
(tests). The numba kernels are compiled on first use only (importing this module compiles
nothing).
"""

from __future__ import annotations

import numpy as np

_KERNELS: dict = {}


def _compile() -> None:
    import math

    import numba

    @numba.njit(cache=True, nogil=True)
    def alpha_levels_into(q0, q1, q2, old0, old1, old2, qa0, qa1, qa2, a_f, a_m, second_order):
        n, k = q0.shape
        a1 = a_f if second_order else a_m
        for i in range(n):
            for j in range(k):
                qa0[i, j] = (q0[i, j] - old0[i, j]) * a_f + old0[i, j]
                qa1[i, j] = (q1[i, j] - old1[i, j]) * a1 + old1[i, j]
                if second_order:
                    qa2[i, j] = (q2[i, j] - old2[i, j]) * a_m + old2[i, j]

    @numba.njit(cache=True, nogil=True)
    def update_into(delta, q_k, q_k1, c1, q_k2, c2, second_order):
        n, k = delta.shape
        finite = True
        for i in range(n):
            for j in range(k):
                d = delta[i, j]
                q_k[i, j] += d
                q_k1[i, j] += c1 * d
                if second_order:
                    q_k2[i, j] += c2 * d
                if not math.isfinite(d):
                    finite = False
        return finite

    @numba.njit(cache=True, nogil=True)
    def predict_into(old_k, q_k, a, old_k1, q_k1, old0, old1, q0, dt, half_dt2, c_old, c_new,
                     second_order):
        n, k = q_k.shape
        for i in range(n):
            for j in range(k):
                q_k[i, j] = a * old_k[i, j]
                q_k1[i, j] = old_k1[i, j]
                if second_order:
                    q0[i, j] = (old0[i, j] + dt * old1[i, j]) + half_dt2 * (
                        c_old * old_k[i, j] + c_new * q_k[i, j])

    _KERNELS.update(levels=alpha_levels_into, update=update_into, predict=predict_into)


def alpha_levels_into(q: list[np.ndarray], old: list[np.ndarray], qa: list[np.ndarray],
                      alpha_f: float, alpha_m: float) -> None:
    """A block's α-levels in one loop: ``qa[i]`` = q_n + a (q[i] − q_n) with ``old[i]`` = q_n,
    a = α_m for the highest derivative (i = k) and α_f below it."""
    if not _KERNELS:
        _compile()
    _KERNELS["levels"](q[0], q[1], q[-1], old[0], old[1], old[-1], qa[0], qa[1], qa[-1],
                       alpha_f, alpha_m, len(q) == 3)


def update_into(q: list[np.ndarray], delta: np.ndarray, dt: float, gamma: float,
                beta: float) -> bool:
    """q[k] += Δ, q[k−1] += γΔt Δ, and q[k−2] += βΔt² Δ for a second-order block (k = 2);
    returns whether every entry of Δ is finite."""
    if not _KERNELS:
        _compile()
    k = len(q) - 1
    c2 = beta * dt * dt
    return bool(_KERNELS["update"](delta, q[k], q[k - 1], gamma * dt, q[0], c2, k == 2))


def predict_into(q: list[np.ndarray], old: list[np.ndarray], dt: float, gamma: float,
                 beta: float) -> None:
    """The predictor from the step's start ``old`` into ``q``: q[k] = ((γ − 1)/γ) q[k]_n,
    q[k−1] = q[k−1]_n, and for k = 2
    q[0] = q[0]_n + Δt q[1]_n + ½Δt² ((1 − 2β) q[2]_n + 2β q[2])."""
    if not _KERNELS:
        _compile()
    k = len(q) - 1
    _KERNELS["predict"](old[k], q[k], (gamma - 1.0) / gamma, old[k - 1], q[k - 1], old[0],
                        old[1], q[0], dt, 0.5 * dt * dt, 1.0 - 2.0 * beta, 2.0 * beta, k == 2)


def predict(q: list[np.ndarray], old: list[np.ndarray], dt: float, gamma: float,
            beta: float) -> None:
    """Plain-numpy twin of :func:`predict_into` (the integrator's former form; in place)."""
    k = len(q) - 1
    q[k][...] = ((gamma - 1.0) / gamma) * old[k]
    q[k - 1][...] = old[k - 1]
    if k == 2:
        q[0][...] = old[0] + dt * old[1] + 0.5 * dt * dt * (
            (1.0 - 2.0 * beta) * old[2] + 2.0 * beta * q[2])


def alpha_level(q: np.ndarray, old: np.ndarray, a: float) -> np.ndarray:
    """Plain-numpy twin of one level of :func:`alpha_levels_into` (the integrator's former
    form)."""
    out = np.subtract(q, old)
    out *= a
    out += old
    return out


def update(q: list[np.ndarray], delta: np.ndarray, dt: float, gamma: float,
           beta: float) -> bool:
    """Plain-numpy twin of :func:`update_into` (the integrator's former form; in place)."""
    k = len(q) - 1
    q[k] += delta
    q[k - 1] += (gamma * dt) * delta
    if k == 2:
        q[0] += (beta * dt * dt) * delta
    return bool(np.isfinite(delta).all())
