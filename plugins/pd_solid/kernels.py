"""numba kernels of the PD solid: pure functions over CSR bond arrays (2D).

Array layout (see :mod:`.families`): points i = 0..n−1 with positions ``x`` (n, 2) and volumes
``vol`` (n,); directed bonds b = offsets[i]..offsets[i+1]−1 of point i with neighbour
``nbr[b]``, unordered pair ``pair_of[b]`` and reverse bond ``rev[b]``; pairs p with
``pairs[p] = (i, j)``, i < j. Per-bond fields are indexed by b (directed) or p (pair) as named.

Every kernel has a plain-numpy twin of the same name in :mod:`.reference`; the tests check that
they agree. Functions whose names end in ``_into`` write their last argument(s) and allocate
nothing proportional to the problem size.

Parallel loops: each kernel loops over points (gathering its own bonds, so no two iterations
write one place) or over pairs, with ``prange`` from ``PARALLEL_MIN`` items on and a plain loop
below; an item's arithmetic does not depend on which thread runs it, so the results are bitwise
the same for any thread count. ``stress_power``'s sum (once a step) runs serially.

Equations: formulation-notes §c.1 (kernel), §c.2 (moment matrix, gradient weights), §c.3
(bond-associative kinematics), §c.4 (force state); the bond-based PMB force is Silling's
prototype microelastic brittle model with micromodulus c.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

#: number of work chunks in kernels that need per-thread scratch (allocated once per chunk)
_CHUNKS = 64
#: loops shorter than this (points, pairs or directed bonds, as each kernel says) run serially in
#: the caller's thread: a parallel region costs ~5–10 µs on a quiet machine and up to a
#: scheduler time slice (ms) when another process holds a core (docs/benchmarks/pd_solid.md)
PARALLEL_MIN = 4096
#: Jacobi sweeps for the symmetric eigenproblem of the moment matrix
_JACOBI_SWEEPS = 40


@njit(cache=True, nogil=True)
def current_configuration_into(local, disp, jac, vol, x_out, vol_out):
    """Current positions x = X + d (n, 2) and volumes V J (n,) per point."""
    for i in range(local.shape[0]):
        x_out[i, 0] = local[i, 0] + disp[i, 0]
        x_out[i, 1] = local[i, 1] + disp[i, 1]
        vol_out[i] = jac[i] * vol[i]


@njit(cache=True, nogil=True)
def increment_into(disp, disp_n, scale, out):
    """The displacement increment (d − d_n) ``scale`` per entry (n, 2)."""
    for i in range(disp.shape[0]):
        for a in range(disp.shape[1]):
            out[i, a] = (disp[i, a] - disp_n[i, a]) * scale


@njit(cache=True, nogil=True, inline="always")
def cubic_spline(z):
    """Cubic B-spline φ(z), φ(0) = 1, support |z| ≤ 1 (notes §c.1)."""
    z = abs(z)
    if z <= 0.5:
        return 1.0 - 6.0 * z * z + 6.0 * z * z * z
    if z <= 1.0:
        w = 1.0 - z
        return 2.0 * w * w * w
    return 0.0


@njit(cache=True, nogil=True, inline="always")
def _kernel(y0, y1, delta, rect):
    if rect:
        return cubic_spline(y0 / delta) * cubic_spline(y1 / delta)
    return cubic_spline(math.sqrt(y0 * y0 + y1 * y1) / delta)


@njit(cache=True, nogil=True, parallel=True)
def kernel_weights_into(x, offsets, nbr, pair_of, damage, delta, rect, omega0_out, omega_out):
    """ω⁰_b = φ(y_b) and ω_b = (1 − d_p) φ(y_b) for every directed bond, y_b = x_j − x_i.

    ``rect`` True: φ(|y₁|/δ)φ(|y₂|/δ) (rectangular support); False: φ(|y|/δ).
    """
    n = x.shape[0]
    if offsets[n] < PARALLEL_MIN:
        for i in range(n):
            _kernel_weights_at(i, x, offsets, nbr, pair_of, damage, delta, rect, omega0_out,
                               omega_out)
    else:
        for i in prange(n):
            _kernel_weights_at(i, x, offsets, nbr, pair_of, damage, delta, rect, omega0_out,
                               omega_out)


@njit(cache=True, nogil=True, inline="always")
def _kernel_weights_at(i, x, offsets, nbr, pair_of, damage, delta, rect, omega0_out, omega_out):
    for b in range(offsets[i], offsets[i + 1]):
        j = nbr[b]
        w = _kernel(x[j, 0] - x[i, 0], x[j, 1] - x[i, 1], delta, rect)
        omega0_out[b] = w
        omega_out[b] = (1.0 - damage[pair_of[b]]) * w


@njit(cache=True, nogil=True, parallel=True)
def shape_mass_into(omega, vol, offsets, nbr, out):
    """m_i = Σ_j ω_ij V_j (notes §c.4)."""
    n = offsets.shape[0] - 1
    if offsets[n] < PARALLEL_MIN:
        for i in range(n):
            out[i] = _shape_mass_at(i, omega, vol, offsets, nbr)
    else:
        for i in prange(n):
            out[i] = _shape_mass_at(i, omega, vol, offsets, nbr)


@njit(cache=True, nogil=True, inline="always")
def _shape_mass_at(i, omega, vol, offsets, nbr):
    s = 0.0
    for b in range(offsets[i], offsets[i + 1]):
        s += omega[b] * vol[nbr[b]]
    return s


@njit(cache=True, nogil=True, inline="always")
def _basis(y0, y1, delta, k, q):
    """Scaled monomials Q(ξ) without a constant: [ξ1, ξ2, ξ1², ξ1ξ2, ξ2²]/δ^deg (k = 2 or 5)."""
    a = y0 / delta
    c = y1 / delta
    q[0] = a
    q[1] = c
    if k == 5:
        q[2] = a * a
        q[3] = a * c
        q[4] = c * c


@njit(cache=True, nogil=True)
def sym_eig_into(a, v, k):
    """Cyclic Jacobi eigen-decomposition of the symmetric k×k matrix ``a`` in place.

    On return the diagonal of ``a`` holds the eigenvalues and the columns of ``v`` the
    eigenvectors (a_in = v diag(λ) vᵀ).
    """
    for r in range(k):
        for s in range(k):
            v[r, s] = 1.0 if r == s else 0.0
    scale = 0.0
    for r in range(k):
        for s in range(k):
            scale += a[r, s] * a[r, s]
    if scale == 0.0:
        return
    for _ in range(_JACOBI_SWEEPS):
        off = 0.0
        for r in range(k):
            for s in range(r + 1, k):
                off += a[r, s] * a[r, s]
        if off <= 1e-32 * scale:
            return
        for p in range(k):
            for q in range(p + 1, k):
                apq = a[p, q]
                if apq == 0.0:
                    continue
                theta = (a[q, q] - a[p, p]) / (2.0 * apq)
                t = 1.0 / (abs(theta) + math.sqrt(theta * theta + 1.0))
                if theta < 0.0:
                    t = -t
                c = 1.0 / math.sqrt(t * t + 1.0)
                s = t * c
                for r in range(k):
                    arp = a[r, p]
                    arq = a[r, q]
                    a[r, p] = c * arp - s * arq
                    a[r, q] = s * arp + c * arq
                for r in range(k):
                    apr = a[p, r]
                    aqr = a[q, r]
                    a[p, r] = c * apr - s * aqr
                    a[q, r] = s * apr + c * aqr
                for r in range(k):
                    vrp = v[r, p]
                    vrq = v[r, q]
                    v[r, p] = c * vrp - s * vrq
                    v[r, q] = s * vrp + c * vrq


@njit(cache=True, nogil=True, inline="always")
def _spd_inverse_rows(m, k, lower, minv):
    """Rows 0–1 of M⁻¹ into ``minv`` (2, k) by Cholesky; returns (ok, λ_low).

    ``lower`` (k, k) is scratch for L⁻¹ (M = L Lᵀ, so M⁻¹ = L⁻ᵀ L⁻¹). ``ok`` is False when a
    pivot is not positive. λ_low = 1/tr(M⁻¹) is a lower bound of every eigenvalue of M (tr M⁻¹ =
    Σ 1/λ ≥ 1/λ_min): where it exceeds the truncation tolerance, the truncated pseudo-inverse keeps
    every eigenvalue and is this inverse; elsewhere the caller takes the eigen path.
    """
    for r in range(k):
        for s in range(r + 1):
            acc = m[r, s]
            for t in range(s):
                acc -= lower[r, t] * lower[s, t]
            if r == s:
                if acc <= 0.0:
                    return False, 0.0
                lower[r, r] = math.sqrt(acc)
            else:
                lower[r, s] = acc / lower[s, s]
    # L⁻¹ in place, column by column (lower triangular)
    for s in range(k):
        lower[s, s] = 1.0 / lower[s, s]
        for r in range(s + 1, k):
            acc = 0.0
            for t in range(s, r):
                acc -= lower[r, t] * lower[t, s]
            lower[r, s] = acc / lower[r, r]
        for r in range(s):
            lower[r, s] = 0.0
    trace = 0.0
    for r in range(k):
        d = 0.0
        for t in range(r, k):
            d += lower[t, r] * lower[t, r]
        trace += d
    for r in range(2):
        for s in range(k):
            acc = 0.0
            for t in range(max(r, s), k):
                acc += lower[t, r] * lower[t, s]
            minv[r, s] = acc
    return True, 1.0 / trace


@njit(cache=True, nogil=True)
def _truncated_rows(m, v, k, l00, l01, l11, tol, tol_lin, m2, v2, pinv):
    """Rows 0–1 of the truncated pseudo-inverse of M (destroyed) into ``pinv``; the rank kept.

    Where M has fewer than k eigenvalues above ``tol`` the linear basis's 2×2 block
    (l00, l01, l11), truncated at ``tol_lin``, is used instead (see ``rk_gradient_weights_into``).
    """
    sym_eig_into(m, v, k)
    rank = 0
    for r in range(2):
        for s in range(k):
            pinv[r, s] = 0.0
    for e in range(k):
        if m[e, e] > tol:
            rank += 1
    if rank == k:
        for e in range(k):
            lam = m[e, e]
            for r in range(2):
                for s in range(k):
                    pinv[r, s] += v[r, e] * v[s, e] / lam
        return rank
    # rank-deficient family: fall back to the linear basis (the top-left 2×2 block of M),
    # truncated in turn; keeps linear consistency where it can be had
    m2[0, 0] = l00
    m2[0, 1] = l01
    m2[1, 0] = l01
    m2[1, 1] = l11
    sym_eig_into(m2, v2, 2)
    rank = 0
    for e in range(2):
        lam = m2[e, e]
        if lam > tol_lin:
            rank += 1
            for r in range(2):
                for s in range(2):
                    pinv[r, s] += v2[r, e] * v2[s, e] / lam
    return rank


@njit(cache=True, nogil=True, inline="always")
def _moment5_lower_into(i, x, vol, offsets, nbr, omega, delta, m, qbuf):
    """The lower triangle of M_i for the quadratic basis (k = 5), all the Cholesky inverse reads,
    in scalars: ``_moment_into``'s sums term for term in the same order (so the same bits),
    without a load and a store of M per term. The scaled bond vectors ξ/δ go to ``qbuf``
    (one row a bond of i) for ``_phi5_into``: two divisions a bond not made twice."""
    m00 = 0.0
    m10 = 0.0
    m11 = 0.0
    m20 = 0.0
    m21 = 0.0
    m22 = 0.0
    m30 = 0.0
    m31 = 0.0
    m32 = 0.0
    m33 = 0.0
    m40 = 0.0
    m41 = 0.0
    m42 = 0.0
    m43 = 0.0
    m44 = 0.0
    b0 = offsets[i]
    for b in range(b0, offsets[i + 1]):
        j = nbr[b]
        q0 = (x[j, 0] - x[i, 0]) / delta
        q1 = (x[j, 1] - x[i, 1]) / delta
        qbuf[b - b0, 0] = q0
        qbuf[b - b0, 1] = q1
        q2 = q0 * q0
        q3 = q0 * q1
        q4 = q1 * q1
        w = omega[b] * vol[j]
        m00 += w * q0 * q0
        m10 += w * q1 * q0
        m11 += w * q1 * q1
        m20 += w * q2 * q0
        m21 += w * q2 * q1
        m22 += w * q2 * q2
        m30 += w * q3 * q0
        m31 += w * q3 * q1
        m32 += w * q3 * q2
        m33 += w * q3 * q3
        m40 += w * q4 * q0
        m41 += w * q4 * q1
        m42 += w * q4 * q2
        m43 += w * q4 * q3
        m44 += w * q4 * q4
    m[0, 0] = m00
    m[1, 0] = m10
    m[1, 1] = m11
    m[2, 0] = m20
    m[2, 1] = m21
    m[2, 2] = m22
    m[3, 0] = m30
    m[3, 1] = m31
    m[3, 2] = m32
    m[3, 3] = m33
    m[4, 0] = m40
    m[4, 1] = m41
    m[4, 2] = m42
    m[4, 3] = m43
    m[4, 4] = m44


@njit(cache=True, nogil=True, inline="always")
def _moment_into(i, x, vol, offsets, nbr, omega, delta, k, q, m):
    """M_i = Σ_j ω_ij Q(ξ_ij) Q(ξ_ij)ᵀ V_j (k × k), every entry."""
    for r in range(k):
        for s in range(k):
            m[r, s] = 0.0
    for b in range(offsets[i], offsets[i + 1]):
        j = nbr[b]
        _basis(x[j, 0] - x[i, 0], x[j, 1] - x[i, 1], delta, k, q)
        w = omega[b] * vol[j]
        for r in range(k):
            for s in range(k):
                m[r, s] += w * q[r] * q[s]


@njit(cache=True, nogil=True, inline="always")
def _phi5_into(i, offsets, omega, delta, pinv, qbuf, phi_out):
    """φ_b = (ω_b/δ) [M⁺ Q(ξ_b)]_{1:2} for k = 5, M⁺'s two rows held in scalars, the scaled bond
    vectors from ``_moment5_lower_into``'s ``qbuf``."""
    p00 = pinv[0, 0]
    p01 = pinv[0, 1]
    p02 = pinv[0, 2]
    p03 = pinv[0, 3]
    p04 = pinv[0, 4]
    p10 = pinv[1, 0]
    p11 = pinv[1, 1]
    p12 = pinv[1, 2]
    p13 = pinv[1, 3]
    p14 = pinv[1, 4]
    b0 = offsets[i]
    for b in range(b0, offsets[i + 1]):
        q0 = qbuf[b - b0, 0]
        q1 = qbuf[b - b0, 1]
        q2 = q0 * q0
        q3 = q0 * q1
        q4 = q1 * q1
        w = omega[b] / delta
        phi_out[b, 0] = w * (0.0 + p00 * q0 + p01 * q1 + p02 * q2 + p03 * q3 + p04 * q4)
        phi_out[b, 1] = w * (0.0 + p10 * q0 + p11 * q1 + p12 * q2 + p13 * q3 + p14 * q4)


@njit(cache=True, nogil=True, parallel=True)
def rk_gradient_weights_into(x, vol, offsets, nbr, omega, delta, order, tol, phi_out, rank_out):
    """RK gradient weights φ_b (n_dir, 2) with linear (order 1) or quadratic (order 2) consistency.

    M_i = Σ_j ω_ij Q(ξ_ij) Q(ξ_ij)ᵀ V_j;  φ_ij = (ω_ij/δ) [M_i⁺ Q(ξ_ij)]_{1:2}  (notes §c.2),
    M_i⁺ the pseudo-inverse that drops eigenvalues ≤ ``tol[i, 0]`` (truncated SVD: M is
    symmetric positive semi-definite, so its singular values are its eigenvalues); ``tol``
    (n, 2) holds per point the tolerance of the order's basis and of the linear one.
    ``rank_out[i]`` is k for a sound family; where M_i has fewer than k eigenvalues above
    ``tol[i, 0]``, the weights fall back to the linear basis (the leading 2×2 block of M_i,
    truncated at ``tol[i, 1]``) and ``rank_out[i]`` is the rank kept there (0, 1 or 2; 1: a
    gradient along the family's span only; below 2 no 2D gradient is formed): dropping an
    eigenvector of the full M would mix quadratic and linear parts and lose linear consistency
    (and with it the balance of moments).
    """
    n = x.shape[0]
    if offsets[n] < PARALLEL_MIN:
        _rk_gradient_rows(0, n, x, vol, offsets, nbr, omega, delta, order, tol, phi_out,
                          rank_out)
        return
    nchunk = min(n, _CHUNKS)
    for ch in prange(nchunk):
        _rk_gradient_rows(ch * n // nchunk, (ch + 1) * n // nchunk, x, vol, offsets, nbr, omega,
                          delta, order, tol, phi_out, rank_out)


@njit(cache=True, nogil=True)
def _rk_gradient_rows(lo, hi, x, vol, offsets, nbr, omega, delta, order, tol, phi_out,
                      rank_out):
    """Points lo..hi−1 of ``rk_gradient_weights_into``, with this chunk's scratch."""
    k = 2 if order == 1 else 5
    m = np.empty((k, k))
    v = np.empty((k, k))
    pinv = np.empty((2, k))
    q = np.empty(k)
    m2 = np.empty((2, 2))
    v2 = np.empty((2, 2))
    most = 0
    for i in range(lo, hi):
        most = max(most, offsets[i + 1] - offsets[i])
    qbuf = np.empty((most, 2))
    for i in range(lo, hi):
        if k == 5:
            _moment5_lower_into(i, x, vol, offsets, nbr, omega, delta, m, qbuf)
        else:
            _moment_into(i, x, vol, offsets, nbr, omega, delta, k, q, m)
        # a sound family (nearly all of them): the inverse by Cholesky, about 5× cheaper
        # than the eigen-decomposition, whose truncation would keep every eigenvalue
        sound, lam_bound = _spd_inverse_rows(m, k, v, pinv)
        if sound and lam_bound > tol[i, 0]:
            rank = k
        else:
            if k == 5:  # the eigen path reads the whole M: assemble it (rare: weak families)
                _moment_into(i, x, vol, offsets, nbr, omega, delta, k, q, m)
            rank = _truncated_rows(m, v, k, m[0, 0], m[0, 1], m[1, 1], tol[i, 0], tol[i, 1],
                                   m2, v2, pinv)
        rank_out[i] = rank
        if k == 5:
            _phi5_into(i, offsets, omega, delta, pinv, qbuf, phi_out)
            continue
        for b in range(offsets[i], offsets[i + 1]):
            j = nbr[b]
            _basis(x[j, 0] - x[i, 0], x[j, 1] - x[i, 1], delta, k, q)
            w = omega[b] / delta
            for r in range(2):
                acc = 0.0
                for s in range(k):
                    acc += pinv[r, s] * q[s]
                phi_out[b, r] = w * acc


@njit(cache=True, nogil=True)
def moment_eigen_min_into(x, vol, offsets, nbr, omega, delta, order, out):
    """The smallest eigenvalue of M_i (``rk_gradient_weights_into``) for the order's basis and
    for the linear one, per point (n, 2). Once per body, on the intact families: serial."""
    k = 2 if order == 1 else 5
    m = np.empty((k, k))
    v = np.empty((k, k))
    q = np.empty(k)
    m2 = np.empty((2, 2))
    v2 = np.empty((2, 2))
    for i in range(offsets.shape[0] - 1):
        _moment_into(i, x, vol, offsets, nbr, omega, delta, k, q, m)
        m2[0, 0] = m[0, 0]
        m2[0, 1] = m[0, 1]
        m2[1, 0] = m[0, 1]
        m2[1, 1] = m[1, 1]
        sym_eig_into(m, v, k)
        sym_eig_into(m2, v2, 2)
        low = m[0, 0]
        for e in range(1, k):
            low = min(low, m[e, e])
        out[i, 0] = low
        out[i, 1] = min(m2[0, 0], m2[1, 1])


@njit(cache=True, nogil=True)
def damaged_family_tolerance_into(offsets, pair_of, damage, damage0, judged, floor, out):
    """Per point (n, 2): the row of ``judged`` where a bond of its family has more damage than
    ``damage0`` (the start's), else ``floor`` (a scalar). Serial: once per damage change."""
    for i in range(offsets.shape[0] - 1):
        hit = False
        for b in range(offsets[i], offsets[i + 1]):
            if damage[pair_of[b]] > damage0[pair_of[b]]:
                hit = True
                break
        out[i, 0] = judged[i, 0] if hit else floor
        out[i, 1] = judged[i, 1] if hit else floor


@njit(cache=True, nogil=True, parallel=True)
def nodal_gradient_into(values, vol, offsets, nbr, phi, out):
    """G_i = Σ_j (u_j − u_i) ⊗ φ_ij V_j (n, 2, 2): F_i from positions, Ḟ_i or L_i from
    velocities."""
    n = offsets.shape[0] - 1
    if offsets[n] < PARALLEL_MIN:
        for i in range(n):
            _nodal_gradient_at(i, values, vol, offsets, nbr, phi, out)
    else:
        for i in prange(n):
            _nodal_gradient_at(i, values, vol, offsets, nbr, phi, out)


@njit(cache=True, nogil=True, inline="always")
def _nodal_gradient_at(i, values, vol, offsets, nbr, phi, out):
    g00 = 0.0
    g01 = 0.0
    g10 = 0.0
    g11 = 0.0
    for b in range(offsets[i], offsets[i + 1]):
        j = nbr[b]
        w = vol[j]
        d0 = (values[j, 0] - values[i, 0]) * w
        d1 = (values[j, 1] - values[i, 1]) * w
        g00 += d0 * phi[b, 0]
        g01 += d0 * phi[b, 1]
        g10 += d1 * phi[b, 0]
        g11 += d1 * phi[b, 1]
    out[i, 0, 0] = g00
    out[i, 0, 1] = g01
    out[i, 1, 0] = g10
    out[i, 1, 1] = g11


@njit(cache=True, nogil=True, inline="always")
def _inverse_square(y0, y1):
    """1/|ξ|², and 0 for a zero-length ξ (two points at one place)."""
    length2 = y0 * y0 + y1 * y1
    return 1.0 / length2 if length2 > 0.0 else 0.0


@njit(cache=True, nogil=True, parallel=True)
def bond_gradient_into(values, x, pairs, g_node, out):
    """Bond-associative gradient per pair (notes §c.3).

    Ḡ = ½(G_i + G_j);  G_p = Ḡ + (u_j − u_i − Ḡ ξ) ⊗ ξ/|ξ|²,  ξ = x_j − x_i, so G_p ξ = u_j − u_i.
    Two points at the same place (debris has no contact) leave ξ no direction: their pair gets
    Ḡ alone, where 1/|ξ|² would make it NaN and the NaN reach the force through the broken
    bond's zero weight.
    """
    npair = pairs.shape[0]
    if npair < PARALLEL_MIN:
        for p in range(npair):
            _bond_gradient_at(p, values, x, pairs, g_node, out)
    else:
        for p in prange(npair):
            _bond_gradient_at(p, values, x, pairs, g_node, out)


@njit(cache=True, nogil=True, inline="always")
def _bond_gradient_at(p, values, x, pairs, g_node, out):
    i = pairs[p, 0]
    j = pairs[p, 1]
    y0 = x[j, 0] - x[i, 0]
    y1 = x[j, 1] - x[i, 1]
    inv = _inverse_square(y0, y1)
    a00 = 0.5 * (g_node[i, 0, 0] + g_node[j, 0, 0])
    a01 = 0.5 * (g_node[i, 0, 1] + g_node[j, 0, 1])
    a10 = 0.5 * (g_node[i, 1, 0] + g_node[j, 1, 0])
    a11 = 0.5 * (g_node[i, 1, 1] + g_node[j, 1, 1])
    r0 = values[j, 0] - values[i, 0] - (a00 * y0 + a01 * y1)
    r1 = values[j, 1] - values[i, 1] - (a10 * y0 + a11 * y1)
    out[p, 0, 0] = a00 + r0 * y0 * inv
    out[p, 0, 1] = a01 + r0 * y1 * inv
    out[p, 1, 0] = a10 + r1 * y0 * inv
    out[p, 1, 1] = a11 + r1 * y1 * inv


@njit(cache=True, nogil=True, parallel=True)
def tl_velocity_gradient_into(f, fdot, l_out, j_out):
    """L = Ḟ F⁻¹ and J = det F per pair (2×2, plane strain F₃₃ = 1)."""
    npair = f.shape[0]
    if npair < PARALLEL_MIN:
        for p in range(npair):
            _tl_velocity_gradient_at(p, f, fdot, l_out, j_out)
    else:
        for p in prange(npair):
            _tl_velocity_gradient_at(p, f, fdot, l_out, j_out)


@njit(cache=True, nogil=True, inline="always")
def _tl_velocity_gradient_at(p, f, fdot, l_out, j_out):
    det = f[p, 0, 0] * f[p, 1, 1] - f[p, 0, 1] * f[p, 1, 0]
    j_out[p] = det
    inv = 1.0 / det
    i00 = f[p, 1, 1] * inv
    i01 = -f[p, 0, 1] * inv
    i10 = -f[p, 1, 0] * inv
    i11 = f[p, 0, 0] * inv
    for r in range(2):
        l_out[p, r, 0] = fdot[p, r, 0] * i00 + fdot[p, r, 1] * i10
        l_out[p, r, 1] = fdot[p, r, 0] * i01 + fdot[p, r, 1] * i11


@njit(cache=True, nogil=True, parallel=True)
def midpoint_rate_into(g, c, dt, out):
    """Velocity gradient of the step from an increment gradient (Hughes–Winget midpoint).

    ``g`` (n_pairs, 2, 2) is G = ∂Δd/∂x_α, the gradient of the step's displacement increment in
    the configuration where the weights live (x_α = x_n + α_f Δd). With c = α_f − ½ the midpoint
    configuration is x_mid = x_α − c Δd, and L = (1/Δt) ∂Δd/∂x_mid = (1/Δt) G (I − c G)⁻¹.
    A rigid rotation gives a skew L exactly (the Cayley transform), and for small strains the
    stress increment is C : sym(Δε) of the true increment, so no energy is made or lost.
    """
    npair = g.shape[0]
    inv_dt = 1.0 / dt
    if npair < PARALLEL_MIN:
        for p in range(npair):
            _midpoint_rate_at(p, g, c, out, inv_dt)
    else:
        for p in prange(npair):
            _midpoint_rate_at(p, g, c, out, inv_dt)


@njit(cache=True, nogil=True, inline="always")
def _midpoint_rate_at(p, g, c, out, inv_dt):
    a00 = 1.0 - c * g[p, 0, 0]
    a01 = -c * g[p, 0, 1]
    a10 = -c * g[p, 1, 0]
    a11 = 1.0 - c * g[p, 1, 1]
    det = a00 * a11 - a01 * a10
    i00 = a11 / det
    i01 = -a01 / det
    i10 = -a10 / det
    i11 = a00 / det
    for r in range(2):
        g0 = g[p, r, 0]
        g1 = g[p, r, 1]
        out[p, r, 0] = (g0 * i00 + g1 * i10) * inv_dt
        out[p, r, 1] = (g0 * i01 + g1 * i11) * inv_dt


@njit(cache=True, nogil=True, parallel=True)
def jacobian_ratio_into(g, alpha, rank, out):
    """J_{n+1}/J_n = det(I + (1 − α) G) / det(I − α G) per point, G = ∂Δd/∂x_α (n, 2, 2).

    Points with ``rank`` < 2 (a family that no longer spans the plane) get 1.
    """
    n = g.shape[0]
    if n < PARALLEL_MIN:
        for i in range(n):
            _jacobian_ratio_at(i, g, alpha, rank, out)
    else:
        for i in prange(n):
            _jacobian_ratio_at(i, g, alpha, rank, out)


@njit(cache=True, nogil=True, inline="always")
def _jacobian_ratio_at(i, g, alpha, rank, out):
    if rank[i] < 2:
        out[i] = 1.0
        return
    b = 1.0 - alpha
    num = (1.0 + b * g[i, 0, 0]) * (1.0 + b * g[i, 1, 1]) - b * b * g[i, 0, 1] * g[i, 1, 0]
    den = ((1.0 - alpha * g[i, 0, 0]) * (1.0 - alpha * g[i, 1, 1])
           - alpha * alpha * g[i, 0, 1] * g[i, 1, 0])
    out[i] = num / den


@njit(cache=True, nogil=True, parallel=True)
def level_stress_into(cauchy_old, cauchy_new, alpha, out):
    """In-plane Cauchy stress at the α-level, σ_n + α (σ_{n+1} − σ_n), per pair (n_pairs, 2, 2).

    The material advances σ over the whole step; the force is wanted at t_n + α_f Δt, where the
    displacement is d_n + α_f (d_{n+1} − d_n). Using σ_{n+1} there instead acts like a backward
    step on the stiffness and damps every mode at first order in ωΔt.
    """
    npair = cauchy_new.shape[0]
    if npair < PARALLEL_MIN:
        for p in range(npair):
            _level_stress_at(p, cauchy_old, cauchy_new, alpha, out)
    else:
        for p in prange(npair):
            _level_stress_at(p, cauchy_old, cauchy_new, alpha, out)


@njit(cache=True, nogil=True, inline="always")
def _level_stress_at(p, cauchy_old, cauchy_new, alpha, out):
    for a in range(2):
        for b in range(2):
            o = cauchy_old[p, a, b]
            out[p, a, b] = o + alpha * (cauchy_new[p, a, b] - o)


@njit(cache=True, nogil=True, parallel=True)
def piola_into(cauchy, f, jac, out):
    """First Piola–Kirchhoff stress P = J σ F⁻ᵀ per pair (in-plane block; plane strain).

    ``cauchy`` may be (n_pairs, 3, 3) or its in-plane block (n_pairs, 2, 2).
    """
    npair = f.shape[0]
    if npair < PARALLEL_MIN:
        for p in range(npair):
            _piola_at(p, cauchy, f, jac, out)
    else:
        for p in prange(npair):
            _piola_at(p, cauchy, f, jac, out)


@njit(cache=True, nogil=True, inline="always")
def _piola_at(p, cauchy, f, jac, out):
    det = jac[p]
    inv = 1.0 / det
    # F^-T
    t00 = f[p, 1, 1] * inv
    t01 = -f[p, 1, 0] * inv
    t10 = -f[p, 0, 1] * inv
    t11 = f[p, 0, 0] * inv
    s00 = cauchy[p, 0, 0]
    s01 = cauchy[p, 0, 1]
    s10 = cauchy[p, 1, 0]
    s11 = cauchy[p, 1, 1]
    out[p, 0, 0] = det * (s00 * t00 + s01 * t10)
    out[p, 0, 1] = det * (s00 * t01 + s01 * t11)
    out[p, 1, 0] = det * (s10 * t00 + s11 * t10)
    out[p, 1, 1] = det * (s10 * t01 + s11 * t11)


@njit(cache=True, nogil=True, parallel=True)
def bond_force_into(stress, x, vol, offsets, nbr, pair_of, rev, omega, m, phi, pairs, pair_dir,
                    pair_work, n_work, out):
    """Bond-associative correspondence force per point (n, 2) [N] (notes §c.4).

    ``stress`` (n_pairs, 2, 2) is P (total Lagrangian: x, vol, φ, m of the reference) or σ
    (semi-Lagrangian: current x, current volumes, current φ, undamaged m):

        N_i = Σ_k ω_ik (1/(2m_i) + 1/(2m_k)) S_ik (I − ξ̂⊗ξ̂) V_k
        T_i⟨ξ_ij⟩ = (ω_ij/m_i) S_ij ξ_ij/|ξ_ij|² + N_i φ_ij
        f_i = V_i Σ_j (T_i⟨ξ_ij⟩ − T_j⟨ξ_ji⟩) V_j

    ``pairs`` and ``pair_dir`` (the bond i→j, i < j, of each pair) as in ``stress_power``;
    ``pair_work`` (n_pairs, 6) receives per pair S (I − ξ̂⊗ξ̂) and ω (1/m_i + 1/m_j) S ξ/|ξ|²,
    the same at both ends (to the bit: ξ and −ξ give them alike, ω and the sum of 1/m are
    symmetric), so each is made once, not once a directed bond in each pass; ``n_work`` (n, 2, 2)
    receives N_i. Points with m_i = 0 (no bonds) get zero force, broken bonds (ω = 0) are
    skipped (their stress may be anything, NaN included: debris points can meet, see
    ``bond_gradient_into``), and a zero-length bond has no ξ/|ξ|² term.
    """
    n = offsets.shape[0] - 1
    npair = pairs.shape[0]
    if npair < PARALLEL_MIN:
        for p in range(npair):
            _bond_pair_at(p, stress, x, pairs, pair_dir, omega, m, pair_work)
    else:
        for p in prange(npair):
            _bond_pair_at(p, stress, x, pairs, pair_dir, omega, m, pair_work)
    if offsets[n] < PARALLEL_MIN:
        for i in range(n):
            _bond_n_at(i, vol, offsets, nbr, pair_of, omega, m, pair_work, n_work)
        for i in range(n):
            _bond_force_at(i, vol, offsets, nbr, pair_of, rev, omega, m, phi, pair_work, n_work,
                           out)
    else:
        for i in prange(n):
            _bond_n_at(i, vol, offsets, nbr, pair_of, omega, m, pair_work, n_work)
        for i in prange(n):
            _bond_force_at(i, vol, offsets, nbr, pair_of, rev, omega, m, phi, pair_work, n_work,
                           out)


@njit(cache=True, nogil=True, inline="always")
def _bond_pair_at(p, stress, x, pairs, pair_dir, omega, m, pair_work):
    """The pair terms of ``bond_force_into``, seen from i (ξ = x_j − x_i)."""
    i = pairs[p, 0]
    j = pairs[p, 1]
    y0 = x[j, 0] - x[i, 0]
    y1 = x[j, 1] - x[i, 1]
    inv = _inverse_square(y0, y1)
    s00 = stress[p, 0, 0]
    s01 = stress[p, 0, 1]
    s10 = stress[p, 1, 0]
    s11 = stress[p, 1, 1]
    t0 = s00 * y0 + s01 * y1
    t1 = s10 * y0 + s11 * y1
    # S (I - y y^T/|y|^2) = S - (S y) y^T/|y|^2
    sy0 = t0 * inv
    sy1 = t1 * inv
    pair_work[p, 0] = s00 - sy0 * y0
    pair_work[p, 1] = s01 - sy0 * y1
    pair_work[p, 2] = s10 - sy1 * y0
    pair_work[p, 3] = s11 - sy1 * y1
    mi = m[i]
    mj = m[j]
    inv_m = (1.0 / mi if mi > 0.0 else 0.0) + (1.0 / mj if mj > 0.0 else 0.0)
    c = omega[pair_dir[p]] * inv_m * inv
    pair_work[p, 4] = c * t0
    pair_work[p, 5] = c * t1


@njit(cache=True, nogil=True, inline="always")
def _bond_n_at(i, vol, offsets, nbr, pair_of, omega, m, pair_work, n_work):
    """N_i of ``bond_force_into``."""
    n00 = 0.0
    n01 = 0.0
    n10 = 0.0
    n11 = 0.0
    mi = m[i]
    if mi > 0.0:
        for b in range(offsets[i], offsets[i + 1]):
            if omega[b] == 0.0:  # a broken bond: no force, whatever its stress holds
                continue
            j = nbr[b]
            p = pair_of[b]
            mj = m[j]
            inv_mj = 1.0 / mj if mj > 0.0 else 0.0
            c = omega[b] * (0.5 / mi + 0.5 * inv_mj) * vol[j]
            n00 += c * pair_work[p, 0]
            n01 += c * pair_work[p, 1]
            n10 += c * pair_work[p, 2]
            n11 += c * pair_work[p, 3]
    n_work[i, 0, 0] = n00
    n_work[i, 0, 1] = n01
    n_work[i, 1, 0] = n10
    n_work[i, 1, 1] = n11


@njit(cache=True, nogil=True, inline="always")
def _bond_force_at(i, vol, offsets, nbr, pair_of, rev, omega, m, phi, pair_work, n_work, out):
    """f_i of ``bond_force_into`` from N of i and its neighbours."""
    f0 = 0.0
    f1 = 0.0
    if m[i] > 0.0:
        a00 = n_work[i, 0, 0]
        a01 = n_work[i, 0, 1]
        a10 = n_work[i, 1, 0]
        a11 = n_work[i, 1, 1]
        for b in range(offsets[i], offsets[i + 1]):
            if omega[b] == 0.0:  # broken both ways (damage is per pair): φ_b = φ_r = 0
                continue
            j = nbr[b]
            p = pair_of[b]
            r = rev[b]
            # the pair's term is made from i's end (i < j); from j's end ξ is −ξ: its negative
            t0 = pair_work[p, 4]
            t1 = pair_work[p, 5]
            if j < i:
                t0 = -t0
                t1 = -t1
            t0 += a00 * phi[b, 0] + a01 * phi[b, 1]
            t1 += a10 * phi[b, 0] + a11 * phi[b, 1]
            t0 -= n_work[j, 0, 0] * phi[r, 0] + n_work[j, 0, 1] * phi[r, 1]
            t1 -= n_work[j, 1, 0] * phi[r, 0] + n_work[j, 1, 1] * phi[r, 1]
            f0 += t0 * vol[j]
            f1 += t1 * vol[j]
    out[i, 0] = vol[i] * f0
    out[i, 1] = vol[i] * f1


@njit(cache=True, nogil=True, parallel=True)
def pmb_force_into(x, offsets, nbr, intact, inv_length, c, surface, vol, out):
    """Bond-based PMB force per point (n, 2) [N]: f_i = V_i Σ_j c ½(g_i + g_j) μ_b s_b ŷ_b V_j.

    μ_b = ``intact[b]`` (uint8, 1 intact, 0 broken), ``inv_length[b]`` = 1/|ξ_b|, stretch
    s = |y|/|ξ| − 1, g = ``surface`` the per-point surface correction (1 in the bulk): 13 bytes
    per bond stream from memory (x_j, g_j and V_j are mostly cached).
    """
    n = offsets.shape[0] - 1
    if offsets[n] < PARALLEL_MIN:
        for i in range(n):
            _pmb_force_at(i, x, offsets, nbr, intact, inv_length, c, surface, vol, out)
    else:
        for i in prange(n):
            _pmb_force_at(i, x, offsets, nbr, intact, inv_length, c, surface, vol, out)


@njit(cache=True, nogil=True, inline="always")
def _pmb_force_at(i, x, offsets, nbr, intact, inv_length, c, surface, vol, out):
    f0 = 0.0
    f1 = 0.0
    xi0 = x[i, 0]
    xi1 = x[i, 1]
    gi = surface[i]
    for b in range(offsets[i], offsets[i + 1]):
        if intact[b] == 0:
            continue
        j = nbr[b]
        y0 = x[j, 0] - xi0
        y1 = x[j, 1] - xi1
        r = math.sqrt(y0 * y0 + y1 * y1)
        # c ½(g_i + g_j) s / r V_j, with s = r/L - 1
        w = vol[j] * (gi + surface[j]) * (inv_length[b] - 1.0 / r)
        f0 += w * y0
        f1 += w * y1
    out[i, 0] = 0.5 * c * vol[i] * f0
    out[i, 1] = 0.5 * c * vol[i] * f1


@njit(cache=True, nogil=True)
def stress_power(cauchy_old, cauchy_new, rate, pairs, pair_dir, omega, m, vol, jac):
    """Σ_p C_p J_p ½(σ_n + σ_{n+1}) : L_p, C_p = V_i V_j ω_p (1/m_i + 1/m_j) [W/m].

    ``omega`` per directed bond (``pair_dir[p]`` is the bond i→j of pair p), ``jac`` per pair
    (ones for the semi-Lagrangian form). A serial sum in pair order, once a step: the total does
    not depend on the thread count (a prange reduction's did) and keeps the serial rounding.
    """
    total = 0.0
    for p in range(pairs.shape[0]):
        i = pairs[p, 0]
        j = pairs[p, 1]
        inv = 0.0
        if m[i] > 0.0:
            inv += 1.0 / m[i]
        if m[j] > 0.0:
            inv += 1.0 / m[j]
        c = vol[i] * vol[j] * omega[pair_dir[p]] * inv * jac[p]
        if c == 0.0:  # a broken bond does no work, whatever its stress holds
            continue
        acc = 0.0
        for a in range(2):
            for b in range(2):
                acc += 0.5 * (cauchy_old[p, a, b] + cauchy_new[p, a, b]) * rate[p, a, b]
        total += c * acc
    return total


@njit(cache=True, nogil=True, parallel=True)
def pair_stretch_into(x, pairs, length, out):
    """Bond stretch s_p = |y_p|/|ξ_p| − 1 per pair."""
    npair = pairs.shape[0]
    if npair < PARALLEL_MIN:
        for p in range(npair):
            _pair_stretch_at(p, x, pairs, length, out)
    else:
        for p in prange(npair):
            _pair_stretch_at(p, x, pairs, length, out)


@njit(cache=True, nogil=True, inline="always")
def _pair_stretch_at(p, x, pairs, length, out):
    i = pairs[p, 0]
    j = pairs[p, 1]
    y0 = x[j, 0] - x[i, 0]
    y1 = x[j, 1] - x[i, 1]
    out[p] = math.sqrt(y0 * y0 + y1 * y1) / length[p] - 1.0


@njit(cache=True, nogil=True, parallel=True)
def point_average_into(omega0, vol, offsets, nbr, pair_of, values, m0, out):
    """Kernel-weighted point average of a per-pair scalar: Σ_j ω⁰_ij v_p V_j / m⁰_i."""
    n = offsets.shape[0] - 1
    if offsets[n] < PARALLEL_MIN:
        for i in range(n):
            _point_average_at(i, omega0, vol, offsets, nbr, pair_of, values, m0, out)
    else:
        for i in prange(n):
            _point_average_at(i, omega0, vol, offsets, nbr, pair_of, values, m0, out)


@njit(cache=True, nogil=True, inline="always")
def _point_average_at(i, omega0, vol, offsets, nbr, pair_of, values, m0, out):
    s = 0.0
    for b in range(offsets[i], offsets[i + 1]):
        s += omega0[b] * values[pair_of[b]] * vol[nbr[b]]
    out[i] = s / m0[i] if m0[i] > 0.0 else 0.0


@njit(cache=True, nogil=True, parallel=True)
def broken_fraction_into(offsets, pair_of, damage, threshold, out):
    """Fraction of each point's bonds with damage ≥ threshold (1 for a point without bonds)."""
    n = offsets.shape[0] - 1
    if offsets[n] < PARALLEL_MIN:
        for i in range(n):
            _broken_fraction_at(i, offsets, pair_of, damage, threshold, out)
    else:
        for i in prange(n):
            _broken_fraction_at(i, offsets, pair_of, damage, threshold, out)


@njit(cache=True, nogil=True, inline="always")
def _broken_fraction_at(i, offsets, pair_of, damage, threshold, out):
    cnt = offsets[i + 1] - offsets[i]
    broken = 0
    for b in range(offsets[i], offsets[i + 1]):
        if damage[pair_of[b]] >= threshold:
            broken += 1
    out[i] = broken / cnt if cnt > 0 else 1.0
