"""The transfer between a background basis and a body's points: Π with Π_PA = N_A(x_P).

Π (n_points, n_ctrl) is rebuilt from ``BackgroundSolver.basis_at`` whenever the points move
(every corrector pass), in time linear in the number of points: each row has the (p+1)^d basis
functions of one knot span, kept as the padded arrays ``idx``, ``val``. Interpolation is ``Π v``
and the distribution of a residual is ``Πᵀ r``, the same entries twice, so virtual work is
consistent by construction: Wᵀ(Πᵀ r) = (Π W)ᵀ r. Both products are numba loops over the padded
arrays (building scipy's CSR matrix and its transpose at every pass cost more than the products);
they add in the order of scipy's CSR products, so they equal ``matrix @ v`` and ``matrix_t @ r``
bit for bit (the sparse matrices, built on demand, are their twins).

Points outside the background domain (documented rule): their row of Π is zero, so they neither
feel nor exert any coupling force, and a strongly coupled point keeps its last velocity (it moves
ballistically). Each such point is reported once, with body, point index and time, in the log,
and the count is in the time series as ``<body>_points_outside``.
"""

from __future__ import annotations

import logging

import numba
import numpy as np
import scipy.sparse as sp

log = logging.getLogger(__name__)


class PointTransfer:
    """Π for one body's points."""

    def __init__(self, background, body: str, n_points: int):
        self.background = background
        self.body = body
        self.n_ctrl = background.block.shape[0]
        self.idx = self.val = self.grad = None
        self.inside = np.ones(n_points, dtype=bool)
        self._reported = np.zeros(n_points, dtype=bool)

    def update(self, points: np.ndarray, t: float, gradients: bool = False) -> None:
        """Rebuild Π at ``points`` (n_points, d) [m]; ``t`` is only for the report.

        The padded basis arrays stay available as ``idx``, ``val`` (and ``grad`` when asked).
        """
        idx, val, grad, inside = self.background.basis_at(points, gradients=gradients)
        self.idx, self.val, self.grad = idx, val, grad
        self.inside = inside
        if _newly_outside(inside, self._reported):
            pts = np.flatnonzero(~inside & ~self._reported)
            log.warning("body %r: %d point(s) left the background domain at t = %.6g s "
                        "(first: point %d at %s); they are decoupled from now on while outside",
                        self.body, pts.size, t, pts[0], points[pts[0]].tolist())
            self._reported[pts] = True

    @property
    def matrix(self) -> sp.csr_matrix:
        """Π as a CSR matrix (for inspection and as the twin of the products)."""
        m, nloc = self.idx.shape
        indptr = np.arange(0, m * nloc + 1, nloc)
        return sp.csr_matrix((self.val.ravel(), self.idx.ravel(), indptr),
                             shape=(m, self.n_ctrl))

    @property
    def matrix_t(self) -> sp.csr_matrix:
        """Πᵀ as a CSR matrix (scipy's transpose: its rows list the points in order)."""
        return self.matrix.T.tocsr()

    def interpolate(self, field: np.ndarray) -> np.ndarray:
        """Π field: control-point values (n_ctrl, k) → point values (n_points, k)."""
        field = np.asarray(field, float)
        out = np.empty((self.idx.shape[0],) + field.shape[1:])
        _gather_into(self.idx, self.val, field.reshape(field.shape[0], -1),
                     out.reshape(out.shape[0], -1))
        return out

    def distribute(self, values: np.ndarray) -> np.ndarray:
        """Πᵀ values: point values (n_points, k) → control-point sums (n_ctrl, k)."""
        values = np.asarray(values, float)
        out = np.zeros((self.n_ctrl,) + values.shape[1:])
        _scatter_add_into(self.idx, self.val, values.reshape(values.shape[0], -1),
                          out.reshape(out.shape[0], -1))
        return out

    @property
    def n_outside(self) -> int:
        return int((~self.inside).sum())


@numba.njit(cache=True, nogil=True)
def _gather_into(idx, val, field, out):
    """out[i] = Σ_a val[i, a] field[idx[i, a]], a in order from 0 (scipy's CSR product)."""
    m, nloc = idx.shape
    for i in range(m):
        for j in range(field.shape[1]):
            s = 0.0
            for a in range(nloc):
                s += val[i, a] * field[idx[i, a], j]
            out[i, j] = s


@numba.njit(cache=True, nogil=True)
def _scatter_add_into(idx, val, values, out):
    """out[idx[i, a]] += val[i, a] values[i] over points i in order (the row order of scipy's
    transposed CSR matrix), onto ``out`` given zero."""
    m, nloc = idx.shape
    for i in range(m):
        for a in range(nloc):
            c = idx[i, a]
            v = val[i, a]
            for j in range(values.shape[1]):
                out[c, j] += v * values[i, j]


@numba.njit(cache=True, nogil=True)
def _newly_outside(inside, reported):
    """Whether a point is outside and not yet reported (a loop: most passes have none)."""
    for i in range(inside.shape[0]):
        if not inside[i] and not reported[i]:
            return True
    return False
