"""The generalized-α step's arithmetic on one block, a loop per array instead of numpy's three
to five temporaries per level: the α-levels of a pass and the update by Δ with its finiteness
check (formulas: :mod:`~blastfsi.core.integrator`).

Each entry is formed by the same operations in the same order as the numpy twins
:func:`alpha_level` and :func:`update`, so the results are the same bits (tests). The numba
kernels are compiled on first use only (importing this module compiles nothing).
"""

from __future__ import annotations

import numpy as np

_KERNELS: dict = {}


def _compile() -> None:
    import math

    import numba

    @numba.njit(cache=True, nogil=True)
    def alpha_level_into(q, old, a, out):
        n, k = q.shape
        for i in range(n):
            for j in range(k):
                out[i, j] = (q[i, j] - old[i, j]) * a + old[i, j]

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

    _KERNELS.update(level=alpha_level_into, update=update_into)


def alpha_level_into(q: np.ndarray, old: np.ndarray, a: float, out: np.ndarray) -> None:
    """``out`` = q_n + a (q − q_n), with ``old`` = q_n, entry by entry."""
    if not _KERNELS:
        _compile()
    _KERNELS["level"](q, old, a, out)


def update_into(q: list[np.ndarray], delta: np.ndarray, dt: float, gamma: float,
                beta: float) -> bool:
    """q[k] += Δ, q[k−1] += γΔt Δ, and q[k−2] += βΔt² Δ for a second-order block (k = 2);
    returns whether every entry of Δ is finite."""
    if not _KERNELS:
        _compile()
    k = len(q) - 1
    c2 = beta * dt * dt
    return bool(_KERNELS["update"](delta, q[k], q[k - 1], gamma * dt, q[0], c2, k == 2))


def alpha_level(q: np.ndarray, old: np.ndarray, a: float) -> np.ndarray:
    """Plain-numpy twin of :func:`alpha_level_into` (the integrator's former form)."""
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
