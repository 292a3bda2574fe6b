"""Bound-preserving correction of the IGA fluid's accepted step (``stabilization.limiter``).

The method (docs/verification/fluid.md §limiter):

* **Low-order update** on the conservative control variables U_i = U(Y_i), the
  invariant-domain-preserving graph-viscosity scheme of Guermond & Popov (SIAM J. Numer. Anal.
  54, 2016) on the B-spline graph: lumped mass m_i = ∫N_i, c_ij = ∫N_i ∇N_j,

      m_i (U_i^L − U_i^n)/Δt = Σ_j −c_ij·F(U_j) + d_ij (U_j − U_i),
      d_ij = max(λ_max(n_ij; U_i, U_j) |c_ij|, λ_max(n_ji; U_j, U_i) |c_ji|),

  λ_max the two-rarefaction bound on the fastest wave of the 1D Riemann problem (Guermond &
  Popov, J. Comput. Phys. 321, 2016; an upper bound for 1 < γ ≤ 5/3). U_i^L is a convex
  combination of U_i and the "bar states" of the pairs, each an average of an exact Riemann
  fan, so it stays admissible when Δt Σ_j 2 d_ij ≤ m_i; the step is split into that many
  forward-Euler sub-steps. Σ_j c_ij = 0 (partition of unity) and d_ij = d_ji, so Σ_i m_i U_i
  changes only by boundary fluxes (at a slip wall, where u·n = 0, only the momentum's p n).
* **Limiting** per control point (Zhang & Shu, J. Comput. Phys. 229, 2010; Guermond,
  Nazarov, Popov & Tomas, SIAM J. Sci. Comput. 40, 2018, convex limiting): where the
  high-order U_i^H of the generalized-α step leaves the set ρ ≥ κ ρ_i^L, ρe ≥ κ (ρe)_i^L, it is
  replaced by U_i^L + θ_i (U_i^H − U_i^L) with the largest θ_i ∈ [0, 1] inside that set
  (convex: ρe(U) = E − |m|²/(2ρ) is concave), found by bisection. Elsewhere nothing changes,
  bit for bit: smooth flow never meets the bound.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

# conservative variables per control point: (ρ, m1, m2, E)


def graph_coefficients(elem_ctrl, elem_tab, tab_N, tab_dN, tab_w, n_ctrl):
    """(row_ptr, cols, c (nnz, 2), lumped mass m (n_ctrl,)) of c_ij = ∫N_i ∇N_j in CSR order
    (every pair of control points sharing an element, the diagonal included; columns sorted)."""
    nloc = elem_ctrl.shape[1]
    # per element: Σ_q w N_a ∇N_b (nel, nloc, nloc, 2)
    loc = np.einsum("tq,tqa,tqbk->tabk", tab_w, tab_N, tab_dN)[elem_tab]
    rows = np.repeat(elem_ctrl, nloc, axis=1).ravel()
    cols = np.tile(elem_ctrl, (1, nloc)).ravel()
    keys, inverse = np.unique(rows * n_ctrl + cols, return_inverse=True)
    c = np.zeros((keys.size, 2))
    np.add.at(c, inverse, loc.reshape(-1, 2))
    row_ptr = np.searchsorted(keys // n_ctrl, np.arange(n_ctrl + 1)).astype(np.int64)
    mass = np.zeros(n_ctrl)
    np.add.at(mass, elem_ctrl.ravel(),
              np.einsum("tq,tqa->ta", tab_w, tab_N)[elem_tab].ravel())
    return row_ptr, (keys % n_ctrl).astype(np.int64), c, mass


@njit(cache=True, nogil=True)
def lambda_max(rho_l, u_l, p_l, rho_r, u_r, p_r, gamma):
    """Upper bound on the fastest wave speed of the 1D Riemann problem (left, right) [m/s]:
    the two-rarefaction p* (an upper bound on the exact p* for 1 < γ ≤ 5/3) in the
    shock/rarefaction speeds u_l − c_l ϕ_l, u_r + c_r ϕ_r."""
    c_l = math.sqrt(gamma * p_l / rho_l)
    c_r = math.sqrt(gamma * p_r / rho_r)
    z = (gamma - 1.0) / (2.0 * gamma)
    num = c_l + c_r - 0.5 * (gamma - 1.0) * (u_r - u_l)
    if num <= 0.0:
        p_star = 0.0                                    # the fan opens a vacuum
    else:
        p_star = (num / (c_l * p_l ** (-z) + c_r * p_r ** (-z))) ** (1.0 / z)
    f = 0.5 * (gamma + 1.0) / gamma
    lam_l = u_l - c_l * math.sqrt(1.0 + f * max(0.0, (p_star - p_l) / p_l))
    lam_r = u_r + c_r * math.sqrt(1.0 + f * max(0.0, (p_star - p_r) / p_r))
    return max(abs(lam_l), abs(lam_r))


@njit(cache=True, nogil=True)
def _pressure(u, gamma):
    rho = u[0]
    return (gamma - 1.0) * (u[3] - 0.5 * (u[1] * u[1] + u[2] * u[2]) / rho)


@njit(cache=True, nogil=True)
def graph_viscosity_into(uc, row_ptr, cols, c, gamma, out_d):
    """d_ij (nnz,) of the pairs from the states uc (n, 4), made symmetric; 0 on the diagonal."""
    n = uc.shape[0]
    for i in range(n):
        rho_i = uc[i, 0]
        p_i = _pressure(uc[i], gamma)
        for k in range(row_ptr[i], row_ptr[i + 1]):
            j = cols[k]
            if j == i:
                out_d[k] = 0.0
                continue
            norm = math.sqrt(c[k, 0] ** 2 + c[k, 1] ** 2)
            if norm <= 0.0:
                out_d[k] = 0.0
                continue
            n1 = c[k, 0] / norm
            n2 = c[k, 1] / norm
            rho_j = uc[j, 0]
            p_j = _pressure(uc[j], gamma)
            un_i = (uc[i, 1] * n1 + uc[i, 2] * n2) / rho_i
            un_j = (uc[j, 1] * n1 + uc[j, 2] * n2) / rho_j
            out_d[k] = norm * lambda_max(rho_i, un_i, p_i, rho_j, un_j, p_j, gamma)
    # symmetric: d_ij = max(d_ij, d_ji) (the pattern is symmetric)
    for i in range(n):
        for k in range(row_ptr[i], row_ptr[i + 1]):
            j = cols[k]
            if j <= i:
                continue
            lo = row_ptr[j]
            hi = row_ptr[j + 1] - 1
            while lo < hi:                                # cols sorted within a row
                mid = (lo + hi) // 2
                if cols[mid] < i:
                    lo = mid + 1
                else:
                    hi = mid
            d = max(out_d[k], out_d[lo])
            out_d[k] = d
            out_d[lo] = d


@njit(cache=True, nogil=True)
def _flux(u, gamma, out):
    """Euler flux F (2, 4) of the conservative state u (4,)."""
    rho = u[0]
    v1 = u[1] / rho
    v2 = u[2] / rho
    p = _pressure(u, gamma)
    out[0, 0] = u[1]
    out[0, 1] = u[1] * v1 + p
    out[0, 2] = u[1] * v2
    out[0, 3] = (u[3] + p) * v1
    out[1, 0] = u[2]
    out[1, 1] = u[2] * v1
    out[1, 2] = u[2] * v2 + p
    out[1, 3] = (u[3] + p) * v2


@njit(cache=True, nogil=True)
def low_order_step_into(uc, row_ptr, cols, c, mass, d, fluxes, dt, out):
    """One forward-Euler step of the graph-viscosity scheme: out = uc + dt/m_i Σ_j (−c_ij·F_j +
    d_ij (U_j − U_i)); ``fluxes`` (n, 2, 4) hold F(uc)."""
    for i in range(uc.shape[0]):
        f = dt / mass[i]
        for r in range(4):
            acc = 0.0
            for k in range(row_ptr[i], row_ptr[i + 1]):
                j = cols[k]
                acc += (-(c[k, 0] * fluxes[j, 0, r] + c[k, 1] * fluxes[j, 1, r])
                        + d[k] * (uc[j, r] - uc[i, r]))
            out[i, r] = uc[i, r] + f * acc


@njit(cache=True, nogil=True)
def fluxes_into(uc, gamma, out):
    """Euler fluxes (n, 2, 4) of the states uc (n, 4)."""
    for i in range(uc.shape[0]):
        _flux(uc[i], gamma, out[i])


@njit(cache=True, nogil=True)
def idp_dt(row_ptr, cols, mass, d):
    """Largest forward-Euler step that keeps the low-order update a convex combination:
    min_i m_i / (2 Σ_{j≠i} d_ij) [s] (inf without waves)."""
    best = math.inf
    for i in range(mass.shape[0]):
        s = 0.0
        for k in range(row_ptr[i], row_ptr[i + 1]):
            s += d[k]
        if s > 0.0:
            best = min(best, mass[i] / (2.0 * s))
    return best


@njit(cache=True, nogil=True)
def _rho_e(rho, m1, m2, e_tot):
    return e_tot - 0.5 * (m1 * m1 + m2 * m2) / rho


@njit(cache=True, nogil=True)
def _blend_ok(uh, ul, theta, rmin, emin):
    r = ul[0] + theta * (uh[0] - ul[0])
    if not r >= rmin:
        return False
    e = _rho_e(r, ul[1] + theta * (uh[1] - ul[1]), ul[2] + theta * (uh[2] - ul[2]),
               ul[3] + theta * (uh[3] - ul[3]))
    return e >= emin


@njit(cache=True, nogil=True)
def local_max_into(u_low, row_ptr, cols, slack, out):
    """(1 + slack) × the largest ρ and E (columns 0, 1 of ``out`` (n, 2)) of the low-order
    states over each control point's graph neighbours (itself included)."""
    for i in range(u_low.shape[0]):
        rmax = 0.0
        emax = 0.0
        for k in range(row_ptr[i], row_ptr[i + 1]):
            j = cols[k]
            rmax = max(rmax, u_low[j, 0])
            emax = max(emax, u_low[j, 3])
        out[i, 0] = (1.0 + slack) * rmax
        out[i, 1] = (1.0 + slack) * emax


@njit(cache=True, nogil=True)
def limit_into(u_high, u_low, kappa, upper, out, out_theta):
    """Per control point: out = U^L + θ (U^H − U^L), θ ∈ [0, 1] the largest with ρ ≥ κ ρ^L and
    ρe ≥ κ (ρe)^L (θ = 1 where U^H satisfies both). Returns the number of limited points."""
    n_limited = 0
    for i in range(u_high.shape[0]):
        rl = u_low[i, 0]
        el = _rho_e(rl, u_low[i, 1], u_low[i, 2], u_low[i, 3])
        rmin = kappa * rl
        emin = kappa * el
        rh = u_high[i, 0]
        ok = rh >= rmin and rh > 0.0 and rh <= upper[i, 0] and u_high[i, 3] <= upper[i, 1]
        if ok:
            ok = _rho_e(rh, u_high[i, 1], u_high[i, 2], u_high[i, 3]) >= emin
        if ok and math.isfinite(rh) and math.isfinite(u_high[i, 3]):
            out_theta[i] = 1.0
            for k in range(4):
                out[i, k] = u_high[i, k]
            continue
        n_limited += 1
        # density: linear in θ
        theta = 1.0
        if not math.isfinite(rh) or not math.isfinite(u_high[i, 3]):
            theta = 0.0
        else:
            if rh < rmin:
                theta = (rl - rmin) / (rl - rh)
            elif rh > upper[i, 0]:
                theta = (upper[i, 0] - rl) / (rh - rl)
            eh = u_high[i, 3]
            if eh > upper[i, 1]:
                theta = min(theta, (upper[i, 1] - u_low[i, 3]) / (eh - u_low[i, 3]))
            theta = max(theta, 0.0)
        # internal energy: concave along the segment and satisfied at θ = 0, so the admissible
        # θ form an interval [0, θ*]: bisect for its end
        lo = 0.0
        hi = theta
        if _blend_ok(u_high[i], u_low[i], hi, rmin, emin):
            lo = hi
        else:
            for _ in range(40):
                mid = 0.5 * (lo + hi)
                if _blend_ok(u_high[i], u_low[i], mid, rmin, emin):
                    lo = mid
                else:
                    hi = mid
        theta = lo
        out_theta[i] = theta
        for k in range(4):
            out[i, k] = u_low[i, k] + theta * (u_high[i, k] - u_low[i, k])
    return n_limited
