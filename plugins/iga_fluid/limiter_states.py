"""The limiter's per-pass work on the control points' states, as numba kernels with plain-numpy
twins (the same name without ``_into``): the conservative variables of Y, and the cheap test of
an iterate against its bounds.

They were numpy on the whole field (the gas model's table, then four column expressions; the
bounds kernel, then a mask and a reduction): a tenth of the limiter's time at 20², five and
four calls a step (docs/benchmarks/fluid_limiter.md). The kernels form every value as the numpy
expressions did, so the results are their bits. The ideal gas only (ρ = p/(R T), e = c_v T):
the limiter needs it.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .limiter import _inside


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
