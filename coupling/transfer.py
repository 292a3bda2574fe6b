"""The transfer between a background basis and a body's points: Π with Π_PA = N_A(x_P).

Π is a sparse (n_points, n_ctrl) matrix rebuilt from ``BackgroundSolver.basis_at`` whenever the
points move (every corrector pass), in time linear in the number of points: each row has the
(p+1)^d basis functions of one knot span, so the CSR arrays come straight from the padded
arrays. Interpolation is ``Π v`` and the distribution of a residual is ``Πᵀ r``, the same matrix
twice, so virtual work is consistent by construction: Wᵀ(Πᵀ r) = (Π W)ᵀ r.

Points outside the background domain (documented rule): their row of Π is zero, so they neither
feel nor exert any coupling force, and a strongly coupled point keeps its last velocity (it moves
ballistically). Each such point is reported once, with body, point index and time, in the log,
and the count is in the time series as ``<body>_points_outside``.
"""

from __future__ import annotations

import logging

import numpy as np
import scipy.sparse as sp

log = logging.getLogger(__name__)


class PointTransfer:
    """Π for one body's points."""

    def __init__(self, background, body: str, n_points: int):
        self.background = background
        self.body = body
        self.n_ctrl = background.block.shape[0]
        self.matrix: sp.csr_matrix | None = None
        self.matrix_t: sp.csr_matrix | None = None
        self.inside = np.ones(n_points, dtype=bool)
        self._reported = np.zeros(n_points, dtype=bool)

    def update(self, points: np.ndarray, t: float, gradients: bool = False) -> None:
        """Rebuild Π at ``points`` (n_points, d) [m]; ``t`` is only for the report.

        The padded basis arrays stay available as ``idx``, ``val`` (and ``grad`` when asked).
        """
        idx, val, grad, inside = self.background.basis_at(points, gradients=gradients)
        self.idx, self.val, self.grad = idx, val, grad
        m, nloc = idx.shape
        indptr = np.arange(0, m * nloc + 1, nloc)
        self.matrix = sp.csr_matrix((val.ravel(), idx.ravel(), indptr), shape=(m, self.n_ctrl))
        self.matrix_t = self.matrix.T.tocsr()
        self.inside = inside
        new = ~inside & ~self._reported
        if new.any():
            pts = np.flatnonzero(new)
            log.warning("body %r: %d point(s) left the background domain at t = %.6g s "
                        "(first: point %d at %s); they are decoupled from now on while outside",
                        self.body, pts.size, t, pts[0], points[pts[0]].tolist())
            self._reported |= new

    def interpolate(self, field: np.ndarray) -> np.ndarray:
        """Π field: control-point values (n_ctrl, k) → point values (n_points, k)."""
        return self.matrix @ field

    def distribute(self, values: np.ndarray) -> np.ndarray:
        """Πᵀ values: point values (n_points, k) → control-point sums (n_ctrl, k)."""
        return self.matrix_t @ values

    @property
    def n_outside(self) -> int:
        return int((~self.inside).sum())
