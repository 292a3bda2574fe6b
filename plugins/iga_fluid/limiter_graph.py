"""The low-order update's fixed per-call work moved to set-up: the pairs' unit normals and the
transpose index of the graph, and the per-point wave table, allocated once
(:func:`graph_work`), for :func:`graph_viscosity_into`; the imposed rows of a sub-step as a
kernel (:func:`impose_rows_into`).

:func:`.limiter.graph_viscosity_into` formed n_ij = c_ij/|c_ij| at every call (three low-order
sub-steps a step), found each pair's transpose by bisection and allocated its (n, 3) wave table;
this kernel reads them, computed by the same expressions, so d_ij has its bits
(tests/plugins/iga_fluid/test_limiter_work.py). Its numpy twin is
:func:`.reference.graph_viscosity_into`, that of the imposed rows :func:`impose_rows`.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np
from numba import njit

from .limiter import pair_viscosity, point_waves_into

#: per pair k = (i, j): |c_ij| (nnz,), n_ij = c_ij/|c_ij| (nnz, 2; 0 where |c_ij| = 0), the index
#: of (j, i) (nnz,); per point: p, c and p^(−z) (n, 3) of the current call
GraphWork = namedtuple("GraphWork", ("norm", "normal", "transpose", "waves"))


@njit(cache=True, nogil=True)
def _normals_into(c, out_norm, out_normal):
    for k in range(c.shape[0]):
        norm = math.sqrt(c[k, 0] ** 2 + c[k, 1] ** 2)
        out_norm[k] = norm
        if norm <= 0.0:
            out_normal[k, 0] = out_normal[k, 1] = 0.0
            continue
        out_normal[k, 0] = c[k, 0] / norm
        out_normal[k, 1] = c[k, 1] / norm


def graph_work(row_ptr, cols, c, transpose) -> GraphWork:
    """The graph's normals, its ``transpose`` (:func:`.limiter.transpose_index`), and the wave
    table, for :func:`graph_viscosity_into`."""
    norm, normal = np.empty(cols.size), np.empty((cols.size, 2))
    _normals_into(c, norm, normal)
    return GraphWork(norm, normal, transpose, np.empty((row_ptr.size - 1, 3)))


@njit(cache=True, nogil=True)
def graph_viscosity_into(uc, row_ptr, cols, work, gamma, out_d):
    """d_ij (nnz,) of the pairs from the states uc (n, 4), made symmetric; 0 on the diagonal
    (:func:`.limiter.graph_viscosity_into`, bit for bit, from the set-up of ``work``)."""
    n = uc.shape[0]
    waves, norms, normal = work.waves, work.norm, work.normal
    point_waves_into(uc, gamma, waves)
    for i in range(n):
        for k in range(row_ptr[i], row_ptr[i + 1]):
            j = cols[k]
            norm = norms[k]
            if j == i or norm <= 0.0:
                out_d[k] = 0.0
                continue
            out_d[k] = pair_viscosity(uc, i, j, norm, normal[k, 0], normal[k, 1], waves, gamma)
    transpose = work.transpose
    for i in range(n):                     # symmetric: d_ij = max(d_ij, d_ji)
        for k in range(row_ptr[i], row_ptr[i + 1]):
            if cols[k] <= i:
                continue
            kt = transpose[k]
            d = max(out_d[k], out_d[kt])
            out_d[k] = d
            out_d[kt] = d


@njit(cache=True, nogil=True)
def impose_rows_into(u, y_imposed, fixed_u1, fixed_u2, fixed_all, u_imposed, out):
    """out = u, with the imposed rows of a low-order sub-step: at the rows ``fixed_u1``,
    ``fixed_u2`` the momentum of the imposed velocity component (ρ kept, energy kept: the
    internal energy can only grow), at ``fixed_all`` (inflow) the imposed state ``u_imposed``."""
    for i in range(u.shape[0]):
        for r in range(4):
            out[i, r] = u[i, r]
    for s in range(fixed_u1.shape[0]):
        i = fixed_u1[s]
        out[i, 1] = u[i, 0] * y_imposed[i, 1]
    for s in range(fixed_u2.shape[0]):
        i = fixed_u2[s]
        out[i, 2] = u[i, 0] * y_imposed[i, 2]
    for s in range(fixed_all.shape[0]):
        i = fixed_all[s]
        for r in range(4):
            out[i, r] = u_imposed[i, r]


def impose_rows(u, y_imposed, fixed_u1, fixed_u2, fixed_all, u_imposed):
    """Plain-numpy twin of :func:`impose_rows_into`."""
    out = u.copy()
    for k, rows in ((1, fixed_u1), (2, fixed_u2)):
        out[rows, k] = u[rows, 0] * y_imposed[rows, k]
    out[fixed_all] = u_imposed[fixed_all]
    return out
