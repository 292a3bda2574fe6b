"""∫U(Y_h) over the box by the residual's quadrature, in one loop: the budget's totals.

The totals are read at every step (the budget) and were five numpy sums over products of
temporaries. :func:`quadrature_totals_into` forms the same products per point and sums each
with :func:`pairwise_sum`, numpy's own summation order for a contiguous float64 array
(``np.add.reduce``: from 0, blocks of 8 partial sums up to 128 entries, halves above), so the
totals are the bits of :func:`quadrature_totals`, the numpy twin.
"""

from __future__ import annotations

import numba
import numpy as np

from blastfsi.core.summation import pairwise_sum

from . import kernels as K

#: the order of the entries of :func:`quadrature_totals_into`'s result
TOTALS = ("mass", "momentum_x", "momentum_y", "energy", "momentum_magnitude")
@numba.njit(cache=True, nogil=True)
def quadrature_totals_into(weights, yq, thermo, scratch, out):
    """``out`` (5,) = Σ_q w_q (ρ, ρu1, ρu2, ρE, ρ|u|) at the quadrature points.

    ``weights`` (m,), ``yq`` (m, 4) Y = (p, u1, u2, T) and ``thermo`` (m, 7) the gas table at
    the points; ``scratch`` (5, m) holds the products. Each product is rounded as numpy's
    expression forms it (w ρ first, then times the factor).
    """
    m = weights.shape[0]
    for q in range(m):
        wr = weights[q] * thermo[q, K.RHO]
        u1 = yq[q, 1]
        u2 = yq[q, 2]
        scratch[0, q] = wr
        scratch[1, q] = wr * u1
        scratch[2, q] = wr * u2
        scratch[3, q] = wr * (thermo[q, K.E_INT] + 0.5 * (u1 * u1 + u2 * u2))
        scratch[4, q] = wr * np.hypot(u1, u2)
    for k in range(out.shape[0]):
        out[k] = 0.0 + pairwise_sum(scratch[k], 0, m)   # np.add.reduce starts from 0


def quadrature_totals(weights: np.ndarray, yq: np.ndarray, thermo: np.ndarray) -> np.ndarray:
    """Plain-numpy twin of :func:`quadrature_totals_into` (allocates; for tests)."""
    wr = weights * thermo[:, K.RHO]
    u1, u2 = yq[:, 1], yq[:, 2]
    etot = thermo[:, K.E_INT] + 0.5 * (u1 * u1 + u2 * u2)
    return np.array([wr.sum(), (wr * u1).sum(), (wr * u2).sum(), (wr * etot).sum(),
                     (wr * np.hypot(u1, u2)).sum()])
