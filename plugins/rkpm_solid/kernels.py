"""numba kernels of the RKPM solid: RK shape functions, SCNI kinematics and forces.

Pure functions over flat arrays (twins in :mod:`.reference`). Layouts:

* points (m, 2), nodes (n, 2) [m]; neighbour lists in CSR form: ``offsets`` (m + 1,) int64,
  ``nbr`` (nnz,) int64 node indices; values aligned with ``nbr``.
* RK basis H(z), z = (x − x_I)/a: linear [1, z1, z2] (k = 3), quadratic adds
  [z1², z1 z2, z2²] (k = 6).  Ψ_I(x) = H(0)ᵀ M(x)⁻¹ H(z) φ_a, M(x) = Σ_I H Hᵀ φ_a.
* kernel φ: cubic B-spline normalised to φ(0) = 1 (formulation-notes §c.1),
  rectangular φ(|z1|)φ(|z2|) or circular φ(|z|).
* integration cells c: ``offsets`` (n_c + 1,), ``nbr`` node indices, ``grad`` (nnz, 2) the
  smoothed gradients b̃_I(c) = (1/A_c) ∮_{∂Ω_c} Ψ_I n dΓ.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

#: loops shorter than this (cells, or cell–node entries, as each kernel says) run serially in the
#: caller's thread; above it per-cell kernels run as a ``prange`` (each cell writes only its own
#: entries, so the results are bitwise the same for any thread count); ``force_into`` runs per
#: node over the entries grouped by node (:func:`node_entries`), for the same reason.
PARALLEL_MIN = 4096


@njit(cache=True, nogil=True)
def cubic_bspline(z):
    """φ(z) = 1 − 6z² + 6z³ (z ≤ ½), 2(1 − z)³ (½ < z ≤ 1), 0 beyond; z ≥ 0."""
    if z <= 0.5:
        return 1.0 - 6.0 * z * z + 6.0 * z * z * z
    if z <= 1.0:
        t = 1.0 - z
        return 2.0 * t * t * t
    return 0.0


@njit(cache=True, nogil=True)
def kernel_weight(z1, z2, rect):
    if rect:
        return cubic_bspline(abs(z1)) * cubic_bspline(abs(z2))
    return cubic_bspline(math.sqrt(z1 * z1 + z2 * z2))


@njit(cache=True, nogil=True)
def _basis(z1, z2, k, out):
    out[0] = 1.0
    out[1] = z1
    out[2] = z2
    if k == 6:
        out[3] = z1 * z1
        out[4] = z1 * z2
        out[5] = z2 * z2


@njit(cache=True, nogil=True)
def rk_values_into(points, nodes, offsets, nbr, a, rect, k, out, cond_out):
    """Ψ_I(x_p) for every (p, I) pair of the CSR lists into ``out`` (nnz,).

    ``cond_out`` (m,) receives the 1-norm condition estimate |M|₁ |M⁻¹|₁ of each moment matrix
    (inf when singular), for the caller's check.
    """
    m = points.shape[0]
    M = np.zeros((k, k))
    H = np.zeros(k)
    rhs = np.zeros(k)
    for p in range(m):
        for i in range(k):
            for j in range(k):
                M[i, j] = 0.0
        for e in range(offsets[p], offsets[p + 1]):
            node = nbr[e]
            z1 = (points[p, 0] - nodes[node, 0]) / a
            z2 = (points[p, 1] - nodes[node, 1]) / a
            w = kernel_weight(z1, z2, rect)
            _basis(z1, z2, k, H)
            for i in range(k):
                for j in range(k):
                    M[i, j] += w * H[i] * H[j]
        for i in range(k):
            rhs[i] = 0.0
        rhs[0] = 1.0
        try:
            minv = np.linalg.inv(M)
        except Exception:  # singular moment matrix: flag it, leave zeros
            cond_out[p] = np.inf
            for e in range(offsets[p], offsets[p + 1]):
                out[e] = 0.0
            continue
        n1 = 0.0
        n2 = 0.0
        for j in range(k):
            s1 = 0.0
            s2 = 0.0
            for i in range(k):
                s1 += abs(M[i, j])
                s2 += abs(minv[i, j])
            n1 = max(n1, s1)
            n2 = max(n2, s2)
        cond_out[p] = n1 * n2
        # c = M⁻¹ H(0) = first column of M⁻¹ (M symmetric)
        for e in range(offsets[p], offsets[p + 1]):
            node = nbr[e]
            z1 = (points[p, 0] - nodes[node, 0]) / a
            z2 = (points[p, 1] - nodes[node, 1]) / a
            w = kernel_weight(z1, z2, rect)
            _basis(z1, z2, k, H)
            s = 0.0
            for i in range(k):
                s += minv[i, 0] * H[i]
            out[e] = s * w


@njit(cache=True, nogil=True, parallel=True)
def kinematics_into(offsets, nbr, grad, disp, F, jac):
    """Per cell: F = I + Σ_I d_I ⊗ b̃_I(c) and J = det F (2D)."""
    nc = offsets.shape[0] - 1
    if offsets[nc] < PARALLEL_MIN:
        for c in range(nc):
            _kinematics_at(c, offsets, nbr, grad, disp, F, jac)
    else:
        for c in prange(nc):
            _kinematics_at(c, offsets, nbr, grad, disp, F, jac)


@njit(cache=True, nogil=True, inline="always")
def _kinematics_at(c, offsets, nbr, grad, disp, F, jac):
    f00 = 1.0
    f01 = 0.0
    f10 = 0.0
    f11 = 1.0
    for e in range(offsets[c], offsets[c + 1]):
        node = nbr[e]
        b0 = grad[e, 0]
        b1 = grad[e, 1]
        f00 += disp[node, 0] * b0
        f01 += disp[node, 0] * b1
        f10 += disp[node, 1] * b0
        f11 += disp[node, 1] * b1
    jac[c] = f00 * f11 - f01 * f10
    F[c, 0, 0] = f00
    F[c, 0, 1] = f01
    F[c, 1, 0] = f10
    F[c, 1, 1] = f11


@njit(cache=True, nogil=True, parallel=True)
def piola_into(F, jac, cauchy, scale, piola):
    """P = s J σ F⁻ᵀ per cell (2×2 in-plane part), s = 1 − d the stress degradation."""
    nc = F.shape[0]
    if nc < PARALLEL_MIN:
        for c in range(nc):
            _piola_at(c, F, jac, cauchy, scale, piola)
    else:
        for c in prange(nc):
            _piola_at(c, F, jac, cauchy, scale, piola)


@njit(cache=True, nogil=True, inline="always")
def _piola_at(c, F, jac, cauchy, scale, piola):
    det = jac[c]
    i00 = F[c, 1, 1] / det
    i01 = -F[c, 0, 1] / det
    i10 = -F[c, 1, 0] / det
    i11 = F[c, 0, 0] / det
    f = scale[c] * det
    s00 = cauchy[c, 0, 0]
    s01 = cauchy[c, 0, 1]
    s10 = cauchy[c, 1, 0]
    s11 = cauchy[c, 1, 1]
    # (σ F⁻ᵀ)_ij = σ_ik (F⁻¹)_jk
    piola[c, 0, 0] = f * (s00 * i00 + s01 * i01)
    piola[c, 0, 1] = f * (s00 * i10 + s01 * i11)
    piola[c, 1, 0] = f * (s10 * i00 + s11 * i01)
    piola[c, 1, 1] = f * (s10 * i10 + s11 * i11)


def node_entries(offsets, nbr, n_nodes):
    """The cell–node entries grouped by node for :func:`force_into`: ``(node_offsets (n + 1,),
    entries (nnz,), entry_cells (nnz,))``, each node's entries in the order of their cells (a
    stable sort), so that a node sums its cells' terms in the order a scatter over the cells
    would add them. Built once per body (the smoothing cells do not change)."""
    entries = np.argsort(nbr, kind="stable").astype(np.int64)
    cells = np.repeat(np.arange(offsets.shape[0] - 1, dtype=np.int64), np.diff(offsets))
    node_offsets = np.zeros(n_nodes + 1, dtype=np.int64)
    np.cumsum(np.bincount(nbr, minlength=n_nodes), out=node_offsets[1:])
    return node_offsets, entries, cells[entries]


@njit(cache=True, nogil=True, parallel=True)
def force_into(node_offsets, entries, entry_cells, grad, area, piola, out):
    """Internal force f_I = −Σ_c A_c P_c b̃_I(c) (n, 2), overwriting ``out``; the entries by
    node from :func:`node_entries`. Each node gathers its cells' terms in cell order (the
    bits of a scatter over the cells, for any thread count), serially below ``PARALLEL_MIN``
    entries."""
    n = out.shape[0]
    if node_offsets[n] < PARALLEL_MIN:
        for i in range(n):
            _force_at(i, node_offsets, entries, entry_cells, grad, area, piola, out)
    else:
        for i in prange(n):
            _force_at(i, node_offsets, entries, entry_cells, grad, area, piola, out)


@njit(cache=True, nogil=True, inline="always")
def _force_at(i, node_offsets, entries, entry_cells, grad, area, piola, out):
    f0 = 0.0
    f1 = 0.0
    for k in range(node_offsets[i], node_offsets[i + 1]):
        e = entries[k]
        c = entry_cells[k]
        a = area[c]
        b0 = grad[e, 0]
        b1 = grad[e, 1]
        f0 -= a * (piola[c, 0, 0] * b0 + piola[c, 0, 1] * b1)
        f1 -= a * (piola[c, 1, 0] * b0 + piola[c, 1, 1] * b1)
    out[i, 0] = f0
    out[i, 1] = f1


@njit(cache=True, nogil=True, parallel=True)
def interpolate_into(offsets, nbr, values, coef, out):
    """u(x_p) = Σ_I Ψ_I(x_p) d_I for CSR shape-function values (m, k) ← coef (n, k)."""
    m = offsets.shape[0] - 1
    k = coef.shape[1]
    if offsets[m] < PARALLEL_MIN:
        for p in range(m):
            _interpolate_at(p, offsets, nbr, values, coef, out, k)
    else:
        for p in prange(m):
            _interpolate_at(p, offsets, nbr, values, coef, out, k)


@njit(cache=True, nogil=True, inline="always")
def _interpolate_at(p, offsets, nbr, values, coef, out, k):
    for j in range(k):
        s = 0.0
        for e in range(offsets[p], offsets[p + 1]):
            s += values[e] * coef[nbr[e], j]
        out[p, j] = s


@njit(cache=True, nogil=True, parallel=True)
def incremental_gradient_into(F_new, F_old, dt, out):
    """L = (F_new − F_old) F_mid⁻¹ / Δt with F_mid = ½(F_new + F_old) (midpoint rule), per cell.

    The material then advances from the committed state by L Δt = ΔF F_mid⁻¹, so the stress
    belongs to the configuration F_new whatever time level F_new is at.
    """
    nc = F_new.shape[0]
    if nc < PARALLEL_MIN:
        for c in range(nc):
            _incremental_gradient_at(c, F_new, F_old, dt, out)
    else:
        for c in prange(nc):
            _incremental_gradient_at(c, F_new, F_old, dt, out)


@njit(cache=True, nogil=True, inline="always")
def _incremental_gradient_at(c, F_new, F_old, dt, out):
    m00 = 0.5 * (F_new[c, 0, 0] + F_old[c, 0, 0])
    m01 = 0.5 * (F_new[c, 0, 1] + F_old[c, 0, 1])
    m10 = 0.5 * (F_new[c, 1, 0] + F_old[c, 1, 0])
    m11 = 0.5 * (F_new[c, 1, 1] + F_old[c, 1, 1])
    det = (m00 * m11 - m01 * m10) * dt
    i00 = m11 / det
    i01 = -m01 / det
    i10 = -m10 / det
    i11 = m00 / det
    a00 = F_new[c, 0, 0] - F_old[c, 0, 0]
    a01 = F_new[c, 0, 1] - F_old[c, 0, 1]
    a10 = F_new[c, 1, 0] - F_old[c, 1, 0]
    a11 = F_new[c, 1, 1] - F_old[c, 1, 1]
    out[c, 0, 0] = a00 * i00 + a01 * i10
    out[c, 0, 1] = a00 * i01 + a01 * i11
    out[c, 1, 0] = a10 * i00 + a11 * i10
    out[c, 1, 1] = a10 * i01 + a11 * i11
