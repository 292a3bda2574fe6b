"""RK shape functions at arbitrary points and the SCNI smoothed gradients (construction only).

:func:`neighbours` finds the nodes whose kernel support covers each point (a k-d tree);
:func:`shape_values` evaluates Ψ_I there (numba kernel); :func:`smoothed_gradients` integrates
Ψ_I n over the cell edges. All of this runs once, when a body is built.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse
import scipy.spatial

from blastfsi.core.errors import SceneError

from . import kernels

#: number of RK basis terms by order
BASIS_SIZE = {1: 3, 2: 6}


def neighbours(points: np.ndarray, nodes: np.ndarray, a: float, rect: bool,
               tree: scipy.spatial.cKDTree | None = None):
    """CSR lists (offsets (m+1,), nbr (nnz,)) of nodes with φ_a(x_p − x_I) > 0."""
    tree = tree or scipy.spatial.cKDTree(nodes)
    radius = a * np.sqrt(2.0) if rect else a
    ptree = scipy.spatial.cKDTree(points)
    pairs = ptree.sparse_distance_matrix(tree, radius * (1 + 1e-12), output_type="ndarray")
    rows = pairs["i"].astype(np.int64)
    nbr = pairs["j"].astype(np.int64)
    z = (points[rows] - nodes[nbr]) / a
    keep = (np.abs(z).max(axis=1) < 1.0) if rect else (np.linalg.norm(z, axis=1) < 1.0)
    rows, nbr = rows[keep], nbr[keep]
    order = np.lexsort((nbr, rows))
    rows, nbr = rows[order], nbr[order]
    offsets = np.zeros(len(points) + 1, dtype=np.int64)
    np.add.at(offsets, rows + 1, 1)
    return np.cumsum(offsets), np.ascontiguousarray(nbr)


def shape_values(points, nodes, a, rect, order, path="solid", tree=None, cond_limit=1e7):
    """(offsets, nbr, values) of Ψ_I(x_p); SceneError if a moment matrix is singular."""
    k = BASIS_SIZE[order]
    points = np.ascontiguousarray(points, dtype=float)
    offsets, nbr = neighbours(points, nodes, a, rect, tree)
    values = np.empty(len(nbr))
    cond = np.empty(len(points))
    kernels.rk_values_into(points, np.ascontiguousarray(nodes, float), offsets, nbr, float(a),
                           bool(rect), k, values, cond)
    bad = ~(cond < cond_limit)
    if bad.any():
        p = int(np.argmax(bad))
        raise SceneError(f"{path}.support_factor",
                         f"the RK moment matrix at x = {points[p]} is singular or ill-conditioned "
                         f"(condition {cond[p]:.3g}, {offsets[p + 1] - offsets[p]} nodes cover "
                         f"it, a {'linear' if order == 1 else 'quadratic'} basis needs at least "
                         f"{k} in general position)", value=a,
                         hint="increase support_factor (2.5 is the default) or use basis = "
                              "'linear'")
    return offsets, nbr, values


def smoothed_gradients(quad, n_cells: int, areas: np.ndarray, nodes, a, rect, order,
                       path="solid", tree=None):
    """CSR (offsets, nbr, grad (nnz, 2)) of b̃_I(c) = (1/A_c) Σ_q Ψ_I(x_q) (w n)_q.

    Also returns the shape-function CSR at the quadrature points (for boundary loads).
    """
    q_off, q_nbr, q_val = shape_values(quad.points, nodes, a, rect, order, path, tree)
    rows = np.repeat(quad.cell, np.diff(q_off))
    wn = quad.wn[np.repeat(np.arange(len(quad.points)), np.diff(q_off))]
    # one complex sparse matrix keeps the x and y parts on one sparsity pattern
    data = q_val * (wn[:, 0] + 1j * wn[:, 1]) / areas[rows]
    mat = scipy.sparse.coo_matrix((data, (rows, q_nbr)), shape=(n_cells, len(nodes))).tocsr()
    mat.sum_duplicates()
    mat.sort_indices()
    grad = np.column_stack([mat.data.real, mat.data.imag])
    return ((mat.indptr.astype(np.int64), mat.indices.astype(np.int64),
             np.ascontiguousarray(grad)), (q_off, q_nbr, q_val))
