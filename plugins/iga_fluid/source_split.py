"""The limiter's per-pass bookkeeping at a coupling's source points, as numba loops with
plain-numpy twins (the same name without ``_into``).

Three pieces of ``IGAFluid`` (plugins/iga_fluid/model.py), run in every pass or step of a
penalty step with the limiter on (the README demo):

* the own-part test (``_exempt_sources``): U(Y − ΔY_coupling) at the source points, and the
  points where it and the iterate are both inadmissible (ρ ≤ 0 or ρe ≤ 0, or not finite) are
  limited by their own part;
* the coupling's part of the pass's change (``split_source_increment``): Δ − Δ_fluid at the
  source points, Δ_fluid = −lhs⁻¹ R_fluid (zero on fixed rows), added to ΔY_coupling;
* the floor's cheap test at the accepted step (``_floor_sources``): the source points whose ρ
  or ρe fell below κ × the step start's (:mod:`.limiter_sources`).

They were numpy on fancy-indexed copies (``np.nonzero``, gathers, boolean masks, three
temporaries per expression): ≈ 0.3 ms of CPU a step on the demo (docs/benchmarks/
step_overhead.md §1g). The loops form every value as those did, in the same order, and the
4 × 4 solves stay ``np.linalg.solve`` (LAPACK's bits), so the results are the numpy form's.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .limiter_sources import inadmissible
from .limiter_states import conservative_into


@njit(cache=True, nogil=True, error_model="numpy")
def _inadmissible_row(u, i):
    """:func:`.limiter_sources.inadmissible` of row i of ``u`` (n, 4)."""
    rho_e = u[i, 3] - 0.5 * (u[i, 1] * u[i, 1] + u[i, 2] * u[i, 2]) / u[i, 0]
    return not (u[i, 0] > 0.0 and rho_e > 0.0)


@njit(cache=True, nogil=True, error_model="numpy")
def own_part_into(y, coupling_y, rows, gas_r, cv, diff, part, u_own, u_high, exempt):
    """U(y − ``coupling_y``) at the source ``rows`` into ``u_own``; where it and ``u_high``
    are both inadmissible, ``u_high`` takes it and ``exempt`` is cleared. Returns whether there
    was such a point. ``diff``, ``part``: scratch (≥ len(rows), 4)."""
    m = rows.shape[0]
    for k in range(m):
        for j in range(4):
            diff[k, j] = y[rows[k], j] - coupling_y[rows[k], j]
    conservative_into(diff[:m], gas_r, cv, part[:m])
    limited = False
    for k in range(m):
        r = rows[k]
        for j in range(4):
            u_own[r, j] = part[k, j]
        if _inadmissible_row(u_own, r) and _inadmissible_row(u_high, r):
            for j in range(4):
                u_high[r, j] = u_own[r, j]
            exempt[r] = False
            limited = True
    return limited


def own_part(y, coupling_y, sourced, gas_r, cv, u_own, u_high, exempt):
    """Plain-numpy twin of :func:`own_part_into` (the former ``_exempt_sources``), on the
    ``sourced`` mask; writes the same arrays."""
    rows = np.nonzero(sourced)[0]
    part = np.empty((rows.size, 4))
    conservative_into(y[rows] - coupling_y[rows], gas_r, cv, part)
    u_own[rows] = part
    points = inadmissible(u_own) & inadmissible(u_high) & sourced
    u_high[points] = u_own[points]
    exempt[points] = False
    return bool(points.any())


@njit(cache=True, nogil=True, error_model="numpy")
def below_floor_into(u, reference, kappa, sourced, out):
    """``out`` (n,): the ``sourced`` points whose finite conservative state ``u`` (n, 4) has ρ
    or ρe below ``kappa`` × those of ``reference`` (n, 4); returns whether there is one (twin:
    :func:`.limiter_sources.below_floor`)."""
    found = False
    for i in range(u.shape[0]):
        rho_e = u[i, 3] - 0.5 * (u[i, 1] * u[i, 1] + u[i, 2] * u[i, 2]) / u[i, 0]
        rho_e_ref = (reference[i, 3] - 0.5 * (reference[i, 1] * reference[i, 1]
                                              + reference[i, 2] * reference[i, 2])
                     / reference[i, 0])
        low = u[i, 0] < kappa * reference[i, 0] or rho_e < kappa * rho_e_ref
        finite = (np.isfinite(u[i, 0]) and np.isfinite(u[i, 1]) and np.isfinite(u[i, 2])
                  and np.isfinite(u[i, 3]))
        out[i] = low and sourced[i] and finite
        found = found or out[i]
    return found


@njit(cache=True, nogil=True)
def gather_system_into(lhs, residual, rows, a, b):
    """``a`` [:m] = lhs[rows] (n, k, k), ``b`` [:m, :, 0] = −residual[rows]: the source rows'
    systems, contiguous, for one stacked solve (m = len(rows))."""
    for i in range(rows.shape[0]):
        r = rows[i]
        for j in range(lhs.shape[1]):
            b[i, j, 0] = -residual[r, j]
            for c in range(lhs.shape[2]):
                a[i, j, c] = lhs[r, j, c]


@njit(cache=True, nogil=True)
def add_coupling_part_into(own, delta, fixed, rows, scale, coupling_y):
    """coupling_y[rows] += ``scale`` (delta[rows] − own), own (m, k, 1) taken 0 on fixed
    entries."""
    for i in range(rows.shape[0]):
        r = rows[i]
        for j in range(delta.shape[1]):
            o = 0.0 if fixed[r, j] else own[i, j, 0]
            coupling_y[r, j] += scale * (delta[r, j] - o)


def coupling_part(lhs, residual, delta, fixed, sourced, scale, coupling_y):
    """Plain-numpy twin of :func:`gather_system_into`, the solve and
    :func:`add_coupling_part_into` (the former ``split_source_increment``)."""
    rows = np.nonzero(sourced)[0]
    own = np.linalg.solve(lhs[rows], -residual[rows][..., None])[..., 0]
    own[fixed[rows]] = 0.0
    part = delta[rows] - own
    coupling_y[rows] += scale * part
