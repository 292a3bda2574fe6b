"""The limiter's per-pass work on the control points' states, as numba kernels with plain-numpy
twins (the same name without ``_into``): the conservative variables of Y, the cheap test of an
iterate against its bounds, and the whole field's quadrature totals ∫U(Y_h) the restoration
starts from.

They were numpy on the whole field (the gas model's table, then four column expressions; the
bounds kernel, then a mask and a reduction), and the totals three kernels over stored
quadrature-point arrays (Y, the 7-column gas table, five products): together a sixth of the
limiter's time at 20² (docs/benchmarks/fluid_limiter.md). The kernels form every value as
those did, in the same order, so the results are their bits. The ideal gas only (ρ = p/(R T),
e = c_v T): the limiter needs it.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from blastfsi.core.summation import pairwise_sum

from .limiter import _inside, qp_state


# numpy's error model: T = 0 gives inf or nan, as the numpy twin (under errstate) does
@njit(cache=True, nogil=True, error_model="numpy")
def conservative_into(y, gas_r, cv, out):
    """U = (ρ, ρu1, ρu2, ρE) (n, 4) of the control-point states ``y`` (n, 4) = (p, u1, u2, T)."""
    for i in range(y.shape[0]):
        rho = y[i, 0] / (gas_r * y[i, 3])
        out[i, 0] = rho
        out[i, 1] = rho * y[i, 1]
        out[i, 2] = rho * y[i, 2]
        out[i, 3] = rho * (cv * y[i, 3] + 0.5 * (y[i, 1] * y[i, 1] + y[i, 2] * y[i, 2]))


def conservative(y, gas_r, cv):
    """Plain-numpy twin of :func:`conservative_into` (the gas model's density and energy)."""
    with np.errstate(all="ignore"):
        rho = y[:, 0] / (gas_r * y[:, 3])
        e = cv * y[:, 3]
    return np.column_stack([rho, rho * y[:, 1], rho * y[:, 2],
                            rho * (e + 0.5 * (y[:, 1] ** 2 + y[:, 2] ** 2))])


@njit(cache=True, nogil=True)
def outside_free_into(u, bounds, exempt, out):
    """out[i] = True where the state u_i (n, 4) is outside its bounds (or not finite) and i is
    not ``exempt`` (a coupling's source point, held to no bounds); returns the count."""
    n_out = 0
    for i in range(u.shape[0]):
        bad = not exempt[i] and not _inside(u[i, 0], u[i, 1], u[i, 2], u[i, 3], bounds[i])
        out[i] = bad
        n_out += bad
    return n_out


def outside_free(u, bounds, exempt):
    """Plain-numpy twin of :func:`outside_free_into`: the mask."""
    rho, e_tot = u[:, 0], u[:, 3]
    with np.errstate(all="ignore"):
        rho_e = e_tot - 0.5 * (u[:, 1] ** 2 + u[:, 2] ** 2) / rho
    inside = ((rho >= bounds[:, 0]) & (rho > 0.0) & (rho <= bounds[:, 2])
              & (e_tot <= bounds[:, 3]) & (rho_e >= bounds[:, 1]))
    return ~inside & ~exempt


# numpy's error model: T = 0 at a point gives inf or nan totals (the restoration then fails and
# check() stops the run), never a ZeroDivisionError
@njit(cache=True, nogil=True, error_model="numpy")
def whole_totals_into(y, elem_ctrl, elem_tab, tab_N, weights, gas_r, cv, scratch, out):
    """out[:4] = ∫U(Y_h) (mass, momentum x, y, energy) of the control-point states ``y``
    (n, 4) over every element by the residual's quadrature (``weights`` (nel * nq,), row
    e * nq + q): the bits of :func:`.kernels.interpolate_qp_into`, the ideal gas's table and
    :func:`.totals.quadrature_totals_into` (the same products, summed in numpy's order), in one
    pass without the stored points. ``scratch``: (≥ 4, nel * nq)."""
    nq = tab_N.shape[1]
    for e in range(elem_ctrl.shape[0]):
        t = elem_tab[e]
        for q in range(nq):
            p, u1, u2, temp = qp_state(y, elem_ctrl, e, tab_N[t, q])
            row = e * nq + q
            wr = weights[row] * (p / (gas_r * temp))
            scratch[0, row] = wr
            scratch[1, row] = wr * u1
            scratch[2, row] = wr * u2
            scratch[3, row] = wr * (cv * temp + 0.5 * (u1 * u1 + u2 * u2))
    m = weights.shape[0]
    for k in range(4):
        out[k] = 0.0 + pairwise_sum(scratch[k], 0, m)   # np.add.reduce starts from 0


def whole_totals(y, elem_ctrl, elem_tab, tab_N, weights, gas_r, cv):
    """Plain-numpy twin of :func:`whole_totals_into`: (4,)."""
    yq = np.einsum("eqa,eak->eqk", tab_N[elem_tab], y[elem_ctrl]).reshape(-1, 4)
    wr = weights * (yq[:, 0] / (gas_r * yq[:, 3]))
    etot = cv * yq[:, 3] + 0.5 * (yq[:, 1] ** 2 + yq[:, 2] ** 2)
    return np.array([wr.sum(), (wr * yq[:, 1]).sum(), (wr * yq[:, 2]).sum(), (wr * etot).sum()])
