"""Relaxation of the fictitious gas under the bodies (``coupling.fictitious_relaxation``).

Under an immersed body the background still holds gas (the fictitious fluid). Its velocity is
held to the body's by the coupling, but its pressure is free: gas that entered the body's
region, or started there, keeps its pressure and expands out of the body's faces into the gas
around it (docs/verification/free_piston.md §4: the leak). This relaxation holds the state of
the control points under a body (within half a point spacing, max norm, of a body point, as the
capturing mask) toward the harmonic extension of the gas around it: on the control-point graph
(neighbours within 1.5 spacings, max norm), Y*_I = mean of Y* over I's neighbours, with
Y* = Y at the points outside the bodies. Across a slab that is the linear profile between the
states behind and ahead, so the fictitious gas pushes neither face.

Each relaxed conservation row r (continuity, energy) gets, at an inside control point A
(c = ``rate`` / Δt, M̃ the fluid's lumped mass ∂R/∂Ẏ, so M̃_A^r· is ∫N_A ∂U^r/∂Y)::

    R_A^r += c M̃_A^r· (Y_A − Y*_A),     ∂R_A^r/∂Y_A += c M̃_A^r·   (a dense order-0 tangent)

the linearised c m_A (U^r(Y_A) − U^r(Y*_A)), so the implicit solve takes U^r toward U^r(Y*) over
about 1 / ``rate`` steps. ``rows = "energy"`` relaxes the energy row only, toward Y* = (p*, u_A,
T_A p*/p_A): the same density and velocity at the pressure p* (at a fixed density an ideal
gas's p is proportional to T). The continuity row is untouched, so the fictitious gas keeps its
mass; its energy is not conserved. ``"state"`` relaxes the continuity row too, toward (p*, T*):
then its mass is not conserved either. The momentum rows are never touched: the momentum
exchange stays the coupling's alone. Y* is frozen within an evaluation (its dependence on the
outside points is left out of the tangent).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import spsolve
from scipy.spatial import cKDTree

from .base import CAPTURING_ROWS_OFF, axis_spacing

#: the background's continuity row (the row ``capturing_in_bodies = "no_mass"`` switches off)
CONTINUITY_ROW = CAPTURING_ROWS_OFF["no_mass"][0]

class FictitiousRelaxation:
    """The relaxation's residual and tangent for one background (module docstring)."""

    def __init__(self, background, rows: str, rate: float, target: str = "harmonic"):
        self.background = background
        self.target_kind = target
        self.rows = rows
        self.rate = rate
        self._p = background.pressure_component
        self._energy = background.energy_row
        pts = background.control_points
        spacing = axis_spacing(pts)
        pairs = cKDTree(pts).query_pairs(1.5 * spacing * (1.0 + 1e-9), p=np.inf,
                                         output_type="ndarray")
        n = pts.shape[0]
        ones = np.ones(2 * len(pairs))
        i = np.concatenate([pairs[:, 0], pairs[:, 1]])
        j = np.concatenate([pairs[:, 1], pairs[:, 0]])
        self._adjacency = sp.csr_matrix((ones, (i, j)), shape=(n, n))
        self._degree = np.asarray(self._adjacency.sum(axis=1)).ravel()
        self._tree = cKDTree(pts)
        self.inside = np.zeros(n, dtype=bool)
        self.target = np.zeros((n, background.block.shape[1]))

    def select(self, solids) -> None:
        """The control points under a body, at the bodies' current level."""
        self.inside[...] = False
        for solid in solids:
            reach = 0.5 * solid.spacing * (1.0 + 1e-9)
            for hits in self._tree.query_ball_point(solid.positions(level=True), reach,
                                                    p=np.inf):
                self.inside[hits] = True
        self.inside &= ~self.background.block.fixed.any(axis=1)

    def targets(self, y: np.ndarray) -> None:
        """Y* at the inside points: the graph-harmonic extension of ``y`` from the outside."""
        ins = np.nonzero(self.inside)[0]
        if ins.size == 0:
            return
        out = ~self.inside
        if self.target_kind == "lowest":  # the lowest-pressure outside neighbour of any inside
            near = np.nonzero(np.asarray(self._adjacency[ins][:, out].sum(axis=0)).ravel())[0]
            candidates = np.nonzero(out)[0][near]
            self.target[ins] = y[candidates[np.argmin(y[candidates, self._p])]]
            return
        a_ii = self._adjacency[ins][:, ins]
        a_io = self._adjacency[ins][:, out]
        lap = sp.diags(self._degree[ins]) - a_ii
        rhs = a_io @ y[out]
        self.target[ins] = spsolve(lap.tocsc(), rhs).reshape(ins.size, -1)

    def add_into(self, y: np.ndarray, mass: np.ndarray, dt: float, residual: np.ndarray,
                 tangent: np.ndarray) -> None:
        """Add the relaxation to ``residual`` (n, k) and set its order-0 tangent ``tangent``
        (n, k, k; zero outside the relaxed rows) for the state ``y`` and the fluid's lumped mass
        ``mass`` (n, k, k)."""
        tangent[...] = 0.0
        ins = np.nonzero(self.inside)[0]
        if ins.size == 0:
            return
        self.targets(y)
        p, e = self._p, self._energy
        goal = y[ins].copy()
        goal[:, p] = self.target[ins, p]
        if self.rows == "energy":
            goal[:, e] = y[ins, e] * self.target[ins, p] / y[ins, p]
            rows = [e]
        else:
            goal[:, e] = self.target[ins, e]
            rows = [CONTINUITY_ROW, e]
        c = self.rate / dt
        for r in rows:
            k = c * mass[ins, r, :]
            residual[ins, r] += np.einsum("ak,ak->a", k, y[ins] - goal)
            tangent[ins, r, :] = k
