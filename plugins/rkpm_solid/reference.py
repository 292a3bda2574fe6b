"""Plain-numpy twins of :mod:`.kernels` (loops over points, dense solves, scipy sparse)."""

from __future__ import annotations

import numpy as np
import scipy.sparse


def cubic_bspline(z):
    z = np.abs(np.asarray(z, float))
    return np.where(z <= 0.5, 1 - 6 * z**2 + 6 * z**3, np.where(z <= 1, 2 * (1 - z) ** 3, 0.0))


def kernel_weight(z, rect):
    """z (..., 2)."""
    if rect:
        return cubic_bspline(z[..., 0]) * cubic_bspline(z[..., 1])
    return cubic_bspline(np.linalg.norm(z, axis=-1))


def basis(z, k):
    cols = [np.ones(z.shape[:-1]), z[..., 0], z[..., 1]]
    if k == 6:
        cols += [z[..., 0] ** 2, z[..., 0] * z[..., 1], z[..., 1] ** 2]
    return np.stack(cols, axis=-1)


def rk_values(points, nodes, offsets, nbr, a, rect, k):
    out = np.zeros(len(nbr))
    for p in range(len(points)):
        sl = slice(offsets[p], offsets[p + 1])
        z = (points[p] - nodes[nbr[sl]]) / a
        w = kernel_weight(z, rect)
        H = basis(z, k)
        M = (H * w[:, None]).T @ H
        c = np.linalg.solve(M, np.eye(k)[0])
        out[sl] = (H @ c) * w
    return out


def gradient_matrices(offsets, nbr, grad, n_nodes):
    """Sparse (n_c, n) matrices Bx, By of the smoothed gradients."""
    nc = len(offsets) - 1
    rows = np.repeat(np.arange(nc), np.diff(offsets))
    bx = scipy.sparse.csr_matrix((grad[:, 0], (rows, nbr)), shape=(nc, n_nodes))
    by = scipy.sparse.csr_matrix((grad[:, 1], (rows, nbr)), shape=(nc, n_nodes))
    return bx, by


def kinematics(offsets, nbr, grad, disp):
    """(F, J) per cell."""
    bx, by = gradient_matrices(offsets, nbr, grad, disp.shape[0])
    gu = np.stack([np.stack([bx @ disp[:, i], by @ disp[:, i]], -1) for i in range(2)], 1)
    F = np.eye(2) + gu
    return F, np.linalg.det(F)


def force(offsets, nbr, grad, area, F, cauchy, scale):
    bx, by = gradient_matrices(offsets, nbr, grad, grad.shape[0] and int(nbr.max()) + 1)
    J = np.linalg.det(F)
    P = (scale * J)[:, None, None] * cauchy[:, :2, :2] @ np.linalg.inv(F).transpose(0, 2, 1)
    fx = -(bx.T @ (area * P[:, 0, 0]) + by.T @ (area * P[:, 0, 1]))
    fy = -(bx.T @ (area * P[:, 1, 0]) + by.T @ (area * P[:, 1, 1]))
    return np.column_stack([fx, fy])


def incremental_gradient(F_new, F_old, dt):
    return (F_new - F_old) @ np.linalg.inv(0.5 * (F_new + F_old)) / dt
