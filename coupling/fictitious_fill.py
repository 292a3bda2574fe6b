"""The gas state the strong coupling's ``fictitious_state = "extend"`` gives the control points a
body covers (coupling/strong.py): next to the outside the nearest outside point's, deeper inside
the graph-harmonic interpolation of log Y between those.

Which points are covered changes only when a body's cover crosses a control point's ½ threshold
(every few steps of a moving body, never for one at rest), so the nearest-neighbour map and the
factorised graph Laplacian are built for one cover and reused at every pass while it holds;
each pass then costs a gather and two triangular solves.
"""

from __future__ import annotations

import functools
import math

import numpy as np
from scipy import sparse
from scipy.interpolate import BSpline
from scipy.sparse.linalg import splu
from scipy.spatial import cKDTree


class FictitiousFill:
    """The covered points' target state for a cover (a boolean mask over the control points).

    ``scaled_ctrl`` (n_ctrl, d): the control points over their spacing per axis, so that a
    neighbour is within max-norm distance 1.
    """

    def __init__(self, scaled_ctrl: np.ndarray):
        self.ctrl = scaled_ctrl
        self._cover = None      # the mask the maps below were built for
        self._near = None       # (n_covered,) index of each covered point's nearest outside one
        self._deep = None       # (n_deep,) positions among the covered of the deeper ones
        self._rim = None        # (n_rim,) positions of those next to the outside
        self._coupling = None   # adjacency deep ← rim (n_deep, n_rim)
        self._lu = None         # the factorised Laplacian over the deeper points
        self.builds = 0         # how many covers were built (a diagnostic for the tests)

    def target(self, inside: np.ndarray, gas: np.ndarray,
               lean: np.ndarray | None = None) -> np.ndarray:
        """(n_covered, k) targets for the covered points ``inside`` from ``gas`` (n_ctrl, k),
        all > 0 (the order of ``np.flatnonzero(inside)``). ``lean`` (n_covered,) in [0, 1], read
        at the points next to the outside: a deeper point beside them leans (in log Y) from its
        harmonic value to its nearest outside point's state by their largest (None: not at
        all)."""
        if self._cover is None or not np.array_equal(inside, self._cover):
            self._build(inside)
        target = gas[self._near]
        if self._lu is None:
            return target
        rhs = self._coupling @ np.log(target[self._rim])
        log_deep = self._lu.solve(np.asarray(rhs))
        if lean is not None:
            w = self._coupling.multiply(lean[self._rim][None, :]).max(axis=1).toarray()
            log_deep = (1.0 - w) * log_deep + w * np.log(target[self._deep])
        target[self._deep] = np.exp(log_deep)
        return target

    def _build(self, inside: np.ndarray) -> None:
        self._cover = inside.copy()
        self.builds += 1
        ctrl = self.ctrl
        rows, outside = np.flatnonzero(inside), np.flatnonzero(~inside)
        tree = cKDTree(ctrl[outside])
        self._near = outside[tree.query(ctrl[rows])[1]]
        deep = tree.query(ctrl[rows], p=np.inf)[0] > 1.0 + 1e-6
        self._lu = None
        if not deep.any():
            return
        # graph Laplacian over the covered points (neighbours: max-norm distance ≤ 1 spacing)
        pairs = cKDTree(ctrl[rows]).query_pairs(1.0 + 1e-6, p=np.inf, output_type="ndarray")
        n = len(rows)
        adj = sparse.coo_matrix((np.ones(2 * len(pairs)), (np.r_[pairs[:, 0], pairs[:, 1]],
                                                           np.r_[pairs[:, 1], pairs[:, 0]])),
                                shape=(n, n)).tocsr()
        lap = sparse.diags(np.asarray(adj.sum(axis=1)).ravel()) - adj
        self._deep, self._rim = np.flatnonzero(deep), np.flatnonzero(~deep)
        self._coupling = adj[self._deep][:, self._rim]
        self._lu = splu(lap[self._deep][:, self._deep].tocsc())


def lean(gas_share: np.ndarray, degree: int) -> np.ndarray:
    """How far the deeper points beside each covered point lean to the outside state
    (:meth:`FictitiousFill.target`), from its basis function's share in the gas: 0 when it has
    just become the one next to the outside (the face one knot span short of its Greville
    abscissa), 1 by the time the face reaches the deeper points' supports (its share then
    1/(p+1)!, a uniform degree-p B-spline's outer knot span), linear between. So a deeper point
    holds the gas's state all the while its support holds the face, and when it becomes the one
    next to the outside. Measured: leaning only from 1/(p+1)! to ½, the deeper point's low value
    still entered the field at the face (a free piston's back face 3 % below the closed form's
    as it neared each control point at level 1, 11 % with no lean; the slab's M A 1.8 % below
    the closed form's load at its own velocity, 0.8 % with this ramp: docs/verification/
    free_piston.md §8.1, §8.4)."""
    first, reach = _lean_shares(degree)
    if reach >= 0.5:  # degree 1: a deeper point's support never reaches the face
        return np.zeros_like(gas_share)
    return np.clip((gas_share - first) / (reach - first), 0.0, 1.0)


@functools.cache
def _lean_shares(degree: int) -> tuple[float, float]:
    """(the share in the gas of a uniform degree-p B-spline when the face is one knot span
    short of its Greville abscissa, that when it is one span into its support, 1/(p+1)!). From
    degree 3 on the face is already in the deeper point's support at the first: the ramp then
    starts at 0."""
    basis = BSpline.basis_element(np.arange(degree + 2.0), extrapolate=False)
    reach = 1.0 / math.factorial(degree + 1)
    first = float(basis.integrate(0.0, 0.5 * (degree - 1))) if degree > 1 else 0.0
    return (first if first < reach else 0.0), reach
