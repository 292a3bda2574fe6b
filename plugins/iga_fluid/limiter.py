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
* **Limiting**, conservative (:class:`PairFluxLimiter`): the difference m_i (U^H_i − U^L_i)
  is written as antisymmetric pair fluxes f_ij = −f_ji (a graph-Laplacian potential), limited by
  symmetric l_ij = l_ji ∈ [0, 1] from the convex limiting of Guermond, Nazarov, Popov & Tomas
  (SIAM J. Sci. Comput. 40, 2018) so that every point stays in its bounds: ρ, ρe ≥ κ × the
  neighbours' smallest, ρ, E ≤ (1 + slack) × their largest (of U^n and U^L). Σ_i m_i U_i is the
  low-order state's (Zalesak's FCT statement, J. Comput. Phys. 31, 1979); a point whose pairs
  are all unlimited keeps U^H bit for bit, and an iterate inside the U^n bounds needs no U^L.
  The fluid then gives the limited iterate the quadrature totals ∫U(Y_h) of a conservative
  step, ∫U^n + Δt × what the boundaries and couplings add (``IGAFluid._conserve``; U is not
  linear in the control values Y, so Σ m_i U_i and ∫U(Y_h) differ).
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
    z = (gamma - 1.0) / (2.0 * gamma)
    c_l = math.sqrt(gamma * p_l / rho_l)
    c_r = math.sqrt(gamma * p_r / rho_r)
    return _lambda_max_of(u_l, p_l, c_l, p_l ** (-z), u_r, p_r, c_r, p_r ** (-z), gamma)


@njit(cache=True, nogil=True)
def _lambda_max_of(u_l, p_l, c_l, pz_l, u_r, p_r, c_r, pz_r, gamma):
    """:func:`lambda_max` from each side's u, p, sound speed c and p^(−z), z = (γ − 1)/(2γ)."""
    z = (gamma - 1.0) / (2.0 * gamma)
    num = c_l + c_r - 0.5 * (gamma - 1.0) * (u_r - u_l)
    if num <= 0.0:
        p_star = 0.0                                    # the fan opens a vacuum
    else:
        p_star = (num / (c_l * pz_l + c_r * pz_r)) ** (1.0 / z)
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
    """d_ij (nnz,) of the pairs from the states uc (n, 4), made symmetric; 0 on the diagonal.
    Each point's p, c and p^(−z) of :func:`lambda_max` are computed once, not once per pair
    (the same expressions: the same bits; it was a quarter of the limiter's time at 20²).
    Not called by the solver: the per-call form that :func:`.limiter_graph.graph_viscosity_into`
    (set up once) reproduces bit for bit, kept as its test oracle."""
    n = uc.shape[0]
    waves = np.empty((n, 3))          # per point: p, c, p^(−z)
    point_waves_into(uc, gamma, waves)
    for i in range(n):
        for k in range(row_ptr[i], row_ptr[i + 1]):
            j = cols[k]
            if j == i:
                out_d[k] = 0.0
                continue
            norm = math.sqrt(c[k, 0] ** 2 + c[k, 1] ** 2)
            if norm <= 0.0:
                out_d[k] = 0.0
                continue
            out_d[k] = pair_viscosity(uc, i, j, norm, c[k, 0] / norm, c[k, 1] / norm, waves,
                                      gamma)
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
def point_waves_into(uc, gamma, waves):
    """waves (n, 3): each point's p, sound speed c and p^(−z) of :func:`lambda_max`."""
    z = (gamma - 1.0) / (2.0 * gamma)
    for i in range(uc.shape[0]):
        p = _pressure(uc[i], gamma)
        waves[i, 0] = p
        waves[i, 1] = math.sqrt(gamma * p / uc[i, 0])
        waves[i, 2] = p ** (-z)


@njit(cache=True, nogil=True)
def pair_viscosity(uc, i, j, norm, n1, n2, waves, gamma):
    """|c_ij| λ_max(n_ij; U_i, U_j) with n_ij = (n1, n2), from :func:`point_waves_into`'s table."""
    un_i = (uc[i, 1] * n1 + uc[i, 2] * n2) / uc[i, 0]
    un_j = (uc[j, 1] * n1 + uc[j, 2] * n2) / uc[j, 0]
    return norm * _lambda_max_of(un_i, waves[i, 0], waves[i, 1], waves[i, 2], un_j,
                                 waves[j, 0], waves[j, 1], waves[j, 2], gamma)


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


# -- bounds -----------------------------------------------------------------------------------
# per control point: (ρ_min, (ρe)_min, ρ_max, E_max)
N_BOUNDS = 4


@njit(cache=True, nogil=True)
def _rho_e(rho, m1, m2, e_tot):
    return e_tot - 0.5 * (m1 * m1 + m2 * m2) / rho


@njit(cache=True, nogil=True)
def neighbour_bounds_into(u, row_ptr, cols, kappa, slack, out):
    """out (n, 4): κ × the smallest ρ and ρe, (1 + slack) × the largest ρ and E of the states
    ``u`` over each control point's graph neighbours (itself included)."""
    for i in range(u.shape[0]):
        rmin = math.inf
        emin = math.inf
        rmax = -math.inf
        emax = -math.inf
        for k in range(row_ptr[i], row_ptr[i + 1]):
            j = cols[k]
            rmin = min(rmin, u[j, 0])
            emin = min(emin, _rho_e(u[j, 0], u[j, 1], u[j, 2], u[j, 3]))
            rmax = max(rmax, u[j, 0])
            emax = max(emax, u[j, 3])
        out[i, 0] = kappa * rmin
        out[i, 1] = kappa * emin
        out[i, 2] = (1.0 + slack) * rmax
        out[i, 3] = (1.0 + slack) * emax


@njit(cache=True, nogil=True)
def _inside(r, m1, m2, e_tot, b):
    if not (r >= b[0] and r > 0.0 and r <= b[2] and e_tot <= b[3]):
        return False
    return _rho_e(r, m1, m2, e_tot) >= b[1]


@njit(cache=True, nogil=True)
def outside_into(u, bounds, out):
    """out[i] = True where the state u_i (n, 4) is outside its bounds (or not finite); returns
    the count."""
    n_out = 0
    for i in range(u.shape[0]):
        bad = not _inside(u[i, 0], u[i, 1], u[i, 2], u[i, 3], bounds[i])
        out[i] = bad
        n_out += bad
    return n_out


@njit(cache=True, nogil=True)
def element_totals(y, elem_ctrl, elem_tab, tab_N, tab_w, elems, gas_r, cv):
    """∫U(Y_h) (ρ, ρu1, ρu2, ρE) over the elements ``elems`` by the residual's quadrature, for
    the ideal gas (ρ = p/(R T), e = c_v T) and the control-point states ``y`` (n, 4) = (p, u1,
    u2, T): the part of the totals a change of the control points inside them can move."""
    out = np.empty(4)
    element_totals_into(y, elem_ctrl, elem_tab, tab_N, tab_w, elems, gas_r, cv, out)
    return out


@njit(cache=True, nogil=True)
def qp_state(y, elem_ctrl, e, basis):
    """Y = (p, u1, u2, T) of the control-point states ``y`` at a quadrature point of element
    e with the basis values ``basis`` (n_local,): Σ_a N_a Y_a from 0, in the local order."""
    p = u1 = u2 = temp = 0.0
    for a in range(elem_ctrl.shape[1]):
        nv = basis[a]
        c = elem_ctrl[e, a]
        p += nv * y[c, 0]
        u1 += nv * y[c, 1]
        u2 += nv * y[c, 2]
        temp += nv * y[c, 3]
    return p, u1, u2, temp


@njit(cache=True, nogil=True)
def element_totals_into(y, elem_ctrl, elem_tab, tab_N, tab_w, elems, gas_r, cv, out):
    """:func:`element_totals` into ``out`` (4,)."""
    out[:] = 0.0
    nq = tab_N.shape[1]
    for e in elems:
        t = elem_tab[e]
        for q in range(nq):
            p, u1, u2, temp = qp_state(y, elem_ctrl, e, tab_N[t, q])
            wr = tab_w[t, q] * p / (gas_r * temp)
            out[0] += wr
            out[1] += wr * u1
            out[2] += wr * u2
            out[3] += wr * (cv * temp + 0.5 * (u1 * u1 + u2 * u2))


# -- convex limiting of antisymmetric pair fluxes ----------------------------------------------

@njit(cache=True, nogil=True)
def _first_root(a, q, c, t):
    """The smallest root in (0, t] of a s² + q s + c with c ≥ 0, shrunk by a few ulps so the
    state there is inside (0 where none is found: the caller bisects)."""
    best = 0.0
    if abs(a) <= 1e-14 * (abs(q) + abs(c)):
        if q < 0.0:
            best = -c / q
    else:
        disc = q * q - 4.0 * a * c
        if disc >= 0.0:
            sq = math.sqrt(disc)
            # the stable pair of roots: r1 = (−q − sign(q)√disc)/(2a), r2 = c/(a r1)
            w = -0.5 * (q + sq) if q >= 0.0 else -0.5 * (q - sq)
            best = math.inf
            for r in (w / a, c / w if w != 0.0 else math.inf):
                if 0.0 < r < best:
                    best = r
            if best == math.inf:
                best = 0.0
    if best <= 0.0 or best > t:
        return 0.0
    return best * (1.0 - 4e-16)


@njit(cache=True, nogil=True)
def _largest_step(base, g, b):
    """Largest t ∈ [0, 1] with base + t g inside the bounds b (0 if base is outside). The set
    is convex (ρe(U) is concave) and holds t = 0, so the admissible t form an interval."""
    if not _inside(base[0], base[1], base[2], base[3], b):
        return 0.0
    t = 1.0
    if g[0] < 0.0:
        t = min(t, (b[0] - base[0]) / g[0])
    elif g[0] > 0.0:
        t = min(t, (b[2] - base[0]) / g[0])
    if g[3] > 0.0:
        t = min(t, (b[3] - base[3]) / g[3])
    t = max(t, 0.0)
    if _rho_e(base[0] + t * g[0], base[1] + t * g[1], base[2] + t * g[2],
              base[3] + t * g[3]) >= b[1]:
        return t
    # ρ (ρe − b) is a quadratic a s² + q s + c in s with the sign of ρe − b (ρ > 0 on [0, t]);
    # ρe − b is concave along the line, so its first root in (0, t) ends the interval
    a = g[0] * g[3] - 0.5 * (g[1] * g[1] + g[2] * g[2])
    q = base[0] * g[3] + g[0] * base[3] - base[1] * g[1] - base[2] * g[2] - b[1] * g[0]
    c = base[0] * base[3] - 0.5 * (base[1] * base[1] + base[2] * base[2]) - b[1] * base[0]
    root = _first_root(a, q, c, t)
    if root > 0.0 and _rho_e(base[0] + root * g[0], base[1] + root * g[1],
                             base[2] + root * g[2], base[3] + root * g[3]) >= b[1]:
        return root
    lo = 0.0
    hi = t
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        if _rho_e(base[0] + mid * g[0], base[1] + mid * g[1], base[2] + mid * g[2],
                  base[3] + mid * g[3]) >= b[1]:
            lo = mid
        else:
            hi = mid
    return lo


@njit(cache=True, nogil=True)
def pair_direction(flux, k, s, g):
    """g = s f_k; whether f_k = 0 (the pair then needs no limit)."""
    zero = True
    for r in range(4):
        g[r] = s * flux[k, r]
        zero = zero and flux[k, r] == 0.0
    return zero


@njit(cache=True, nogil=True)
def pair_steps_into(base, u_high, flux, mass, row_ptr, cols, bounds, out_t, out_back):
    """Per pair k = (i, j), with n_i the number of i's neighbours: out_t[k], the largest
    t ∈ [0, 1] with base_i + t n_i f_ij / m_i inside i's bounds, and out_back[k], the largest
    with U^H_i − t n_i f_ij / m_i inside them (1 on the diagonal and where f_ij = 0).
    Not called by the solver (nor :func:`pair_limits_into`): the eager definition that
    :func:`.limiter_pairs.lazy_pair_limits_into` reproduces bit for bit, kept as its oracle."""
    g = np.empty(4)
    for i in range(base.shape[0]):
        n_i = row_ptr[i + 1] - row_ptr[i] - 1
        s = n_i / mass[i]
        for k in range(row_ptr[i], row_ptr[i + 1]):
            zero = pair_direction(flux, k, s, g)
            if cols[k] == i or zero:
                out_t[k] = 1.0
                out_back[k] = 1.0
                continue
            out_t[k] = _largest_step(base[i], g, bounds[i])
            for r in range(4):
                g[r] = -g[r]
            out_back[k] = _largest_step(u_high[i], g, bounds[i])


@njit(cache=True, nogil=True)
def limits_of_into(steps, row_ptr, cols, transpose, limited, out_l):
    """out_l[k], k = (i, j): the smallest of steps[k] (if i is in S, ``limited``) and of
    steps of (j, i) (if j is), 1 if neither."""
    for i in range(row_ptr.size - 1):
        for k in range(row_ptr[i], row_ptr[i + 1]):
            lim = 1.0
            if limited[i]:
                lim = steps[k]
            if limited[cols[k]]:
                lim = min(lim, steps[transpose[k]])
            out_l[k] = lim


@njit(cache=True, nogil=True)
def pair_limits_into(steps, back, row_ptr, cols, transpose, limited, out_l):
    """Symmetric limiters l_ij = l_ji ∈ [0, 1] (convex limiting, Guermond, Nazarov, Popov &
    Tomas 2018) from the pair steps of :func:`pair_steps_into`. A point i in the set S
    (``limited``, on entry the points whose U^H is outside its bounds) is written from its base,
    base_i + Σ_j l_ij f_ij / m_i = Σ_j (1/n_i)(base_i + l_ij n_i f_ij / m_i), and needs
    l_ij ≤ steps; a point outside S from its high-order state, U^H_i − Σ_j (1 − l_ij) f_ij / m_i
    = Σ_j (1/n_i)(U^H_i − (1 − l_ij) n_i f_ij / m_i), and needs 1 − l_ij ≤ back. Either way the
    point is a convex combination of states inside its (convex) bounds. l_ij is the smallest
    step of its ends in S (1 if none); a point outside S whose need fails joins S, until none
    does. Returns the size of S. The solver runs the same algorithm as
    :func:`.limiter_pairs.lazy_pair_limits_into`."""
    n = row_ptr.size - 1
    while True:
        limits_of_into(steps, row_ptr, cols, transpose, limited, out_l)
        grown = False
        for i in range(n):
            if limited[i]:
                continue
            for k in range(row_ptr[i], row_ptr[i + 1]):
                if 1.0 - out_l[k] > back[k]:
                    limited[i] = True
                    grown = True
                    break
        if not grown:
            break
    size = 0
    for i in range(n):
        size += limited[i]
    return size


@njit(cache=True, nogil=True)
def apply_limits_into(u_high, flux, limits, mass, row_ptr, cols, out, out_changed):
    """out_i = U^H_i − Σ_j (1 − l_ij) f_ij / m_i: the limited state, U^H_i bit for bit where
    every l_ij = 1. Σ_i m_i out_i = Σ_i m_i U^H_i (f antisymmetric, l symmetric). Returns the
    number of changed points (flagged in ``out_changed``)."""
    n_changed = 0
    for i in range(u_high.shape[0]):
        changed = False
        for r in range(4):
            out[i, r] = u_high[i, r]
        for k in range(row_ptr[i], row_ptr[i + 1]):
            w = 1.0 - limits[k]
            if w > 0.0:
                changed = True
                for r in range(4):
                    out[i, r] -= w * flux[k, r] / mass[i]
        out_changed[i] = changed
        n_changed += changed
    return n_changed


@njit(cache=True, nogil=True)
def potential_fluxes_into(phi, row_ptr, cols, out):
    """f_ij = φ_i − φ_j (nnz, 4): exactly antisymmetric."""
    for i in range(phi.shape[0]):
        for k in range(row_ptr[i], row_ptr[i + 1]):
            j = cols[k]
            for r in range(4):
                out[k, r] = phi[i, r] - phi[j, r]


def transpose_index(row_ptr, cols):
    """For each pair k = (i, j) of the (structurally symmetric) CSR pattern, the index of (j, i)."""
    n = row_ptr.size - 1
    rows = np.repeat(np.arange(n), np.diff(row_ptr))
    keys = rows * n + cols
    return np.searchsorted(keys, cols * n + rows).astype(np.int64)


class PairFluxLimiter:
    """Conservative limiting of a high-order state U^H towards a low-order U^L on the control
    points' graph (the pairs that share an element).

    The difference m_i (U^H_i − U^L_i) is written as antisymmetric pair fluxes f_ij = φ_i − φ_j
    plus a remainder s_i: φ solves the graph Laplacian L φ = m (U^H − U^L) − s (unit weights,
    factorised once), the minimum-norm flux field with that divergence. s is the total
    G = Σ_i m_i (U^H_i − U^L_i), spread in proportion to m_i over the set O of points whose U^H
    is outside its bounds, and dropped: the limited state is U^L_i + Σ_j l_ij f_ij / m_i, so
    Σ_i m_i U_i is the low-order state's to round-off (which, in a closed box, is the start of the
    step's: the classic FCT statement, Zalesak 1979, Kuzmin 2012). Dropping G where the iterate
    is outside does not reach the bounds: those points are written from U^L. The fluxes are
    limited pair by pair (:func:`pair_limits_into`); only pairs next to a point that needs it
    change, elsewhere U_i = U^H_i bit for bit.
    """

    def __init__(self, row_ptr, cols, mass):
        import scipy.sparse as sps
        from scipy.sparse.linalg import splu

        from .limiter_pairs import lazy_pair_limits_into  # it imports this module's kernels

        self._pair_limits_into = lazy_pair_limits_into
        n = mass.size
        self.row_ptr, self.cols, self.mass = row_ptr, cols, mass
        self.transpose = transpose_index(row_ptr, cols)
        self.none_exempt = np.zeros(n, dtype=np.bool_)
        rows = np.repeat(np.arange(n), np.diff(row_ptr))
        off = rows != cols
        adj = sps.csr_matrix((np.ones(int(off.sum())), (rows[off], cols[off])), shape=(n, n))
        lap = sps.diags(np.asarray(adj.sum(axis=1)).ravel()) - adj
        # φ_0 = 0 grounds the constant null space; the right side sums to zero
        self._solve = splu(lap[1:, 1:].tocsc()).solve
        nnz = cols.size
        self.phi = np.zeros((n, 4))
        self.flux = np.empty((nnz, 4))
        self.limits = np.empty(nnz)
        self.steps = np.empty(nnz)
        self.back = np.empty(nnz)
        self.have_steps = np.empty(n, dtype=np.bool_)
        self.have_back = np.empty(nnz, dtype=np.bool_)
        self.limited = np.empty(n, dtype=np.bool_)
        self.n_limited = 0
        self.replaced = 0
        self.outside = np.empty(n, dtype=np.bool_)
        self.changed = np.empty(n, dtype=np.bool_)

    def limit_into(self, u_high, u_low, bounds, out, exempt=None) -> int:
        """out: the limited state; returns the number of changed points (``self.changed``).
        A non-finite U^H_i is replaced by U^L_i first (counted in ``self.replaced``). The points
        ``exempt`` (n,) bool (a coupling's sources act there, ``IGAFluid.mark_source_points``)
        are held to no bounds: never in the set S, their pairs limited only by the other end's
        need; a non-finite one leaves the state unlimited (the check stops the run there)."""
        m = self.mass
        if exempt is None:
            exempt = self.none_exempt
        bad = ~np.isfinite(u_high).all(axis=1)
        if (bad & exempt).any():
            np.copyto(out, u_high)
            self.changed[:] = False
            self.n_limited = 0
            return 0
        self.replaced = int(bad.sum())
        if self.replaced:
            u_high = np.where(bad[:, None], u_low, u_high)
        outside_into(u_high, bounds, self.outside)
        self.outside &= ~exempt
        if not self.outside.any():
            np.copyto(out, u_high)
            self.changed[:] = False
            self.n_limited = 0
            return 0
        diff = m[:, None] * (u_high - u_low)
        # the remainder s: the total, taken from the points outside their bounds
        share = np.where(self.outside, m, 0.0)
        remainder = share[:, None] * (diff.sum(axis=0) / share.sum())
        diff -= remainder
        self.phi[1:] = self._solve(diff[1:])
        potential_fluxes_into(self.phi, self.row_ptr, self.cols, self.flux)
        np.copyto(self.limited, self.outside)
        # the pair steps (the pairs of exempt i at 1) where pair_limits_into reads them
        self.n_limited = self._pair_limits_into(
            u_low, u_high, self.flux, m, self.row_ptr, self.cols, bounds, self.transpose, exempt,
            self.limited, self.steps, self.back, self.have_steps, self.have_back, self.limits)
        apply_limits_into(u_high, self.flux, self.limits, m, self.row_ptr, self.cols, out,
                          self.changed)
        out[self.outside] -= remainder[self.outside] / m[self.outside, None]
        self.changed |= self.outside
        return int(self.changed.sum())
