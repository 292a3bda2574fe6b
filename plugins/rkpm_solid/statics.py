"""Linear static solutions with the RKPM discretisation (verification, quasi-static problems).

Essential boundary conditions are collocated with Lagrange multipliers: u^h(x_k) =
Σ_I Ψ_I(x_k) d_I = g(x_k) at given points (RK shape functions are not interpolating, so the
coefficients cannot be set directly). Tractions are integrated on the SCNI boundary edge
quadrature (:meth:`RKPMSolid.boundary_force`).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse
import scipy.sparse.linalg

from blastfsi.core.errors import SceneError


def solve_linear_static(solid, traction=None, points=None, values=None):
    """RK coefficients d (n, 2) of K d = f subject to u^h(points) = values.

    ``traction(points, normals) -> (m, 2)`` [Pa] on the boundary (None: traction free);
    ``points`` (k, 2) and ``values`` (k, 2) the collocated displacements [m]. Without points
    the problem must be free of rigid motion by itself (it never is: give at least 2 points).
    """
    k = solid.linear_stiffness()
    n = solid.n
    f = np.zeros(2 * n) if traction is None else solid.boundary_force(traction).ravel()
    if points is None or len(points) == 0:
        raise SceneError("dirichlet", "a static problem needs essential conditions to remove "
                         "rigid motion", hint="collocate the displacement at two points or more")
    points = np.asarray(points, float)
    values = np.asarray(values, float)
    if values.shape != points.shape:
        raise SceneError("dirichlet", f"values must have the shape of points {points.shape}",
                         value=values.shape)
    g = scipy.sparse.kron(solid.shape_matrix(points), scipy.sparse.eye(2)).tocsr()
    a = scipy.sparse.bmat([[k, g.T], [g, None]]).tocsc()
    sol = scipy.sparse.linalg.spsolve(a, np.concatenate([f, values.ravel()]))
    if not np.all(np.isfinite(sol)):
        raise SceneError("dirichlet", "the constrained system is singular",
                         hint="collocate at fewer points (at most one per node row along an "
                              "edge)")
    return sol[: 2 * n].reshape(n, 2)
