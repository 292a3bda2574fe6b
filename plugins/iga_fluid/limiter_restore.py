"""The limiter's writes into the fluid's state and its restoration of the quadrature totals
(``IGAFluid._set_rows``, ``_restore_totals``, ``_conserve``), as numba kernels over work arrays
allocated once, each with a plain-numpy twin of the same name without ``_into`` (for tests).

They were numpy on the changed rows: a few dozen small-array calls per restoration pass, a
quarter of the limiter's time at 20² (docs/benchmarks/fluid_limiter.md). The kernels form every
value as the numpy expressions did, in the same order, so the results are their bits: the
lumped sums m·w go through BLAS's ddot (numba's ``np.dot``) as numpy's ``m @ w`` does.

Data layout: ``state`` (:data:`RowState`) holds the block's arrays, written in place; a row
index list ``rows`` (int64) names control points; compact per-row arrays (``u``, ``corr``) have
one row per entry of ``rows``. The ideal gas only (ρ = p/(R T), e = c_v T): the limiter needs it.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np
from numba import njit

from .limiter import _inside, element_totals, element_totals_into, outside_into

#: the block's Y and its α_f level, Ẏ and its α_m level (n, 4), the rows it imposes (n, 4) and
#: the velocity components the limiter keeps (n, 2; imposed or slaved by a strong coupling)
RowState = namedtuple("RowState", ("y", "ya", "ydot", "ydota", "fixed", "vel_kept"))
#: the ideal gas's R and c_v, the step levels' α_f, α_m, γ, and the step Δt [s]
RowConstants = namedtuple("RowConstants", ("gas_r", "cv", "alpha_f", "alpha_m", "gamma", "dt"))
#: work arrays for n control points and nel elements (:func:`restore_work`)
RestoreWork = namedtuple("RestoreWork", (
    "rows", "mass", "bounds", "free", "use", "outside", "u", "corr", "trial", "w", "mark",
    "elems", "local", "whole", "rings", "speed"))
#: passes of the restoration, each an evaluation of ∫U(Y_h) that shrinks the defect by one to
#: two orders (measured: ≤ 2e-11 of the totals after 8 in a 1e5:1 box blast at p = 1–4;
#: docs/verification/fluid.md §5)
RESTORE_ITERATIONS = 8
#: relative defect of the totals taken as restored (round-off of a sum over the quadrature points)
RESTORED = 1e-13


def restore_work(n: int, nel: int) -> RestoreWork:
    """Work arrays of the kernels below for ``n`` control points and ``nel`` elements."""
    return RestoreWork(
        rows=np.empty(n, np.int64), mass=np.empty(n), bounds=np.empty((n, 4)),
        free=np.empty((n, 2), np.bool_), use=np.empty(n, np.bool_),
        outside=np.empty(n, np.bool_), u=np.empty((n, 4)), corr=np.empty((n, 4)),
        trial=np.empty((n, 4)), w=np.empty(n), mark=np.zeros(n, np.bool_),
        elems=np.empty(nel, np.int64), local=np.empty(4), whole=np.empty(5),
        rings=np.zeros((2, n), np.bool_), speed=np.empty(n))


# -- writing conservative states into Y ---------------------------------------------------------

# numpy's error model: a division by 0 gives inf or nan, as the numpy twins do
@njit(cache=True, nogil=True, error_model="numpy")
def set_rows_into(rows, u, state, const):
    """Write the conservative states ``u`` (len(rows), 4) into Y at ``rows``: (p, u1, u2, T)
    of the ideal gas; a kept velocity component stays as it is (ρ and E are kept, so mass and
    energy), an imposed entry does not change. Ẏ and the α-levels follow the change
    (Y_{n+1} − Y_n = Δt((1 − γ)Ẏ_n + γ Ẏ_{n+1}), qa = q_n + α (q − q_n))."""
    y, fixed, kept = state.y, state.fixed, state.vel_kept
    step = const.gamma * const.dt
    new = np.empty(4)
    for s in range(rows.shape[0]):
        i = rows[s]
        rho = u[s, 0]
        v1 = y[i, 1] if kept[i, 0] else u[s, 1] / rho
        v2 = y[i, 2] if kept[i, 1] else u[s, 2] / rho
        e = u[s, 3] / rho - 0.5 * (v1 * v1 + v2 * v2)
        temp = e / const.cv
        new[0] = rho * const.gas_r * temp
        new[1] = v1
        new[2] = v2
        new[3] = temp
        for k in range(4):
            change = 0.0 if fixed[i, k] else new[k] - y[i, k]
            y[i, k] += change            # also where 0: −0.0 + 0.0 is numpy's +0.0 too
            state.ya[i, k] += const.alpha_f * change
            rate = change / step
            state.ydot[i, k] += rate
            state.ydota[i, k] += const.alpha_m * rate


def set_rows(rows, u, state, const) -> None:
    """Plain-numpy twin of :func:`set_rows_into`."""
    y = state.y
    fixed = state.fixed[rows]
    rho = u[:, 0]
    vel = np.where(state.vel_kept[rows], y[rows, 1:3], u[:, 1:3] / rho[:, None])
    e = u[:, 3] / rho - 0.5 * (vel ** 2).sum(axis=1)
    temp = e / const.cv
    p = rho * const.gas_r * temp
    change = np.column_stack([p, vel, temp]) - y[rows]
    change[fixed] = 0.0
    y[rows] += change
    state.ya[rows] += const.alpha_f * change
    rate = change / (const.gamma * const.dt)
    state.ydot[rows] += rate
    state.ydota[rows] += const.alpha_m * rate


# -- the restoration of ∫U(Y_h) ---------------------------------------------------------------

@njit(cache=True, nogil=True, error_model="numpy")
def _conservative_rows_into(y, rows, gas_r, cv, out):
    """U = (ρ, ρu1, ρu2, ρE) of Y at ``rows``, as the gas model's numpy expressions form it."""
    for s in range(rows.shape[0]):
        i = rows[s]
        rho = y[i, 0] / (gas_r * y[i, 3])
        out[s, 0] = rho
        out[s, 1] = rho * y[i, 1]
        out[s, 2] = rho * y[i, 2]
        out[s, 3] = rho * ((cv * y[i, 3] + 0.0 * y[i, 0])
                           + 0.5 * (y[i, 1] * y[i, 1] + y[i, 2] * y[i, 2]))


@njit(cache=True, nogil=True)
def _restored(defect, scale):
    for r in range(4):
        if not abs(defect[r]) <= RESTORED * scale[r]:
            return False
    return True


@njit(cache=True, nogil=True, error_model="numpy")
def restore_totals_into(rows, target, whole, state, const, mass, bounds, tables, work,
                        out_defect):
    """Give Y the quadrature totals ∫U(Y_h) ``target`` (mass, momentum x, y, energy) by
    changing it at ``rows`` only (``IGAFluid._restore_totals`` says why and how): ρ and E
    scaled, the free velocity components shifted, by the defect over the rows' lumped totals;
    a row the correction would take outside its ``bounds`` (n, 4) is left out and the rest take
    its share. A kept velocity component stays (:func:`set_rows_into`), so the corrected state
    the bounds judge carries the momentum ρ v of its corrected ρ (judged with the old momentum, a
    penalty's source point at 921 m/s passed with ρe = 1609 and was written with ρe = −10.6:
    docs/verification/free_piston.md §10). ``whole`` (≥ 4,): ∫U(Y_h) of Y on entry; after it
    the totals are followed on the elements around ``rows`` (``tables``: the fluid's
    :data:`.kernels.SplineTables`).
    ``out_defect`` (4,): what is left; returns whether it is round-off."""
    n = rows.shape[0]
    y = state.y
    m, b, free, use = work.mass[:n], work.bounds[:n], work.free[:n], work.use[:n]
    u, corr, trial, w = work.u[:n], work.corr[:n], work.trial[:n], work.w[:n]
    mark = work.mark
    for s in range(n):
        i = rows[s]
        m[s] = mass[i]
        for r in range(4):
            b[s, r] = bounds[i, r]
        free[s, 0] = not state.vel_kept[i, 0]
        free[s, 1] = not state.vel_kept[i, 1]
        use[s] = True
        mark[i] = True
    n_el = 0                              # the elements around the rows, in order
    for e in range(tables.elem_ctrl.shape[0]):
        for a in range(tables.elem_ctrl.shape[1]):
            if mark[tables.elem_ctrl[e, a]]:
                work.elems[n_el] = e
                n_el += 1
                break
    for s in range(n):
        mark[rows[s]] = False
    elems = work.elems[:n_el]
    local = work.local
    element_totals_into(y, tables.elem_ctrl, tables.elem_tab, tables.tab_N, tables.tab_w,
                        elems, const.gas_r, const.cv, local)
    base = np.empty(4)
    scale = np.empty(4)
    for r in range(4):
        base[r] = whole[r] - local[r]
        scale[r] = abs(target[r])
    scale[1] = scale[2] = math.sqrt(2.0 * abs(target[0] * target[3]))
    defect = out_defect
    for _ in range(RESTORE_ITERATIONS):
        for r in range(4):
            defect[r] = base[r] + local[r] - target[r]
        if _restored(defect, scale):
            break
        _conservative_rows_into(y, rows, const.gas_r, const.cv, u)
        while _any(use):
            for r in (0, 3):
                for s in range(n):
                    w[s] = u[s, r] if use[s] else 0.0
                q = defect[r] / np.dot(m, w)
                for s in range(n):
                    corr[s, r] = -w[s] * q
            for k in (1, 2):
                nonzero = False
                for s in range(n):
                    w[s] = u[s, 0] if use[s] and free[s, k - 1] else 0.0
                    nonzero = nonzero or w[s] != 0.0
                q = defect[k] / np.dot(m, w) if nonzero else 0.0
                for s in range(n):
                    corr[s, k] = -w[s] * q if nonzero else 0.0
                    if not free[s, k - 1]:   # a kept velocity: the momentum follows ρ's change
                        corr[s, k] = corr[s, 0] * y[rows[s], k]
            # judged by the corrected state (IGAFluid._restore_totals says why)
            short = False
            for s in range(n):
                for r in range(4):
                    trial[s, r] = u[s, r] + corr[s, r]
                if use[s] and not _inside(trial[s, 0], trial[s, 1], trial[s, 2], trial[s, 3],
                                          b[s]):
                    use[s] = False
                    short = True
            if not short:
                break
        if not _any(use):
            break
        set_rows_into(rows, trial, state, const)
        element_totals_into(y, tables.elem_ctrl, tables.elem_tab, tables.tab_N, tables.tab_w,
                            elems, const.gas_r, const.cv, local)
    for r in range(4):
        defect[r] = base[r] + local[r] - target[r]
    return _restored(defect, scale)


@njit(cache=True, nogil=True)
def _any(flags):
    for f in flags:
        if f:
            return True
    return False


def restore_totals(rows, target, whole, state, const, mass, bounds, tables):
    """Plain-numpy twin of :func:`restore_totals_into` (the element totals and the bounds
    test by the kernels :func:`.limiter.element_totals` and :func:`.limiter.outside_into`, which
    have their own tests); returns (restored, defect)."""
    m = mass[rows]
    bounds = bounds[rows]
    free = np.ones((rows.size, 4), dtype=bool)
    free[:, 1:3] = ~state.vel_kept[rows]
    y = state.y
    mark = np.zeros(y.shape[0], dtype=bool)
    mark[rows] = True
    elems = np.nonzero(mark[tables.elem_ctrl].any(axis=1))[0]

    def local():
        return element_totals(y, tables.elem_ctrl, tables.elem_tab, tables.tab_N, tables.tab_w,
                              elems, const.gas_r, const.cv)

    base = whole[:4] - local()
    corr = np.empty((rows.size, 4))
    outside = np.empty(rows.size, dtype=bool)
    use = np.ones(rows.size, dtype=bool)
    scale = np.abs(target)
    scale[1:3] = math.sqrt(2.0 * abs(target[0] * target[3]))
    for _ in range(RESTORE_ITERATIONS):
        defect = base + local() - target
        if np.all(np.abs(defect) <= RESTORED * scale):
            break
        yr = y[rows]
        u = np.empty((rows.size, 4))
        u[:, 0] = yr[:, 0] / (const.gas_r * yr[:, 3])
        u[:, 1:3] = u[:, :1] * yr[:, 1:3]
        u[:, 3] = u[:, 0] * (const.cv * yr[:, 3] + 0.0 * yr[:, 0]
                             + 0.5 * (yr[:, 1] ** 2 + yr[:, 2] ** 2))
        while use.any():
            for r in (0, 3):
                w = np.where(use, u[:, r], 0.0)
                corr[:, r] = -w * (defect[r] / (m @ w))
            for k in (1, 2):
                w = np.where(use & free[:, k], u[:, 0], 0.0)
                corr[:, k] = -w * (defect[k] / (m @ w)) if w.any() else 0.0
                corr[:, k] = np.where(free[:, k], corr[:, k], corr[:, 0] * yr[:, k])
            outside_into(u + corr, bounds, outside)
            short = use & outside
            if not short.any():
                break
            use &= ~short
        if not use.any():
            break
        set_rows(rows, u + corr, state, const)
    defect = base + local() - target
    return bool(np.all(np.abs(defect) <= RESTORED * scale)), defect


# -- the rings of points the restoration tries -------------------------------------------------

@njit(cache=True, nogil=True)
def rows_of_into(flags, out):
    """The indices where ``flags`` is set, in order, into ``out``; returns their number."""
    n = 0
    for i in range(flags.shape[0]):
        if flags[i]:
            out[n] = i
            n += 1
    return n


@njit(cache=True, nogil=True)
def grow_into(flags, row_ptr, cols, out):
    """out: the points with a graph neighbour (itself included) among ``flags``."""
    out[:] = False
    for i in range(flags.shape[0]):
        if flags[i]:
            for k in range(row_ptr[i], row_ptr[i + 1]):
                out[cols[k]] = True


def grow(flags, row_ptr, cols):
    """Plain-numpy twin of :func:`grow_into`."""
    out = np.zeros_like(flags)
    out[cols[np.repeat(flags, np.diff(row_ptr))]] = True
    return out
