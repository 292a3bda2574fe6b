"""numba kernels of the finite-volume fluid: pure functions over flat arrays.

Data layout. Cells are numbered ``c = i + nx j`` (i along x, j along y), as the IGA fluid numbers
its control points. Per cell: conservation variables U = (ρ, ρu, ρv, ρE) [kg/m³, kg/(m² s),
J/m³], primitive variables W = (ρ, u, v, p), and the block's Y = (p, u, v, T). x-faces are
numbered ``f = i + (nx + 1) j`` (i = 0..nx), y-faces ``g = i + nx j`` (j = 0..ny); face fluxes
are (mass, x-momentum, y-momentum, energy) per unit face length.

Sides are numbered as :data:`SIDES` (left, right, bottom, top); ``bc`` (4,) holds one of the
``BC_*`` codes per side and ``ext`` (4, 4) the exterior primitive state W of farfield and
inflow sides. Limiters are chosen by ``LIM_*`` codes. Each kernel has a numpy twin in
:mod:`.reference`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

SIDES = ("left", "right", "bottom", "top")
BC_SLIP, BC_OUTFLOW, BC_FARFIELD, BC_INFLOW = 0, 1, 2, 3
LIM_MINMOD, LIM_VAN_LEER, LIM_MC, LIM_SUPERBEE = 0, 1, 2, 3


@njit(cache=True, nogil=True)
def primitive_into(u, gamma, w):
    """W = (ρ, u, v, p) (n, 4) from U (n, 4)."""
    for c in range(u.shape[0]):
        rho = u[c, 0]
        vx = u[c, 1] / rho
        vy = u[c, 2] / rho
        w[c, 0] = rho
        w[c, 1] = vx
        w[c, 2] = vy
        w[c, 3] = (gamma - 1.0) * (u[c, 3] - 0.5 * rho * (vx * vx + vy * vy))


@njit(cache=True, nogil=True)
def conservative_from_y_into(y, gas_r, gamma, out):
    """U (n, 4) from Y = (p, u, v, T) (n, 4) of an ideal gas (ρ = p/(RT), ρe = p/(γ − 1))."""
    for c in range(y.shape[0]):
        rho = y[c, 0] / (gas_r * y[c, 3])
        out[c, 0] = rho
        out[c, 1] = rho * y[c, 1]
        out[c, 2] = rho * y[c, 2]
        out[c, 3] = y[c, 0] / (gamma - 1.0) + 0.5 * rho * (y[c, 1] ** 2 + y[c, 2] ** 2)


@njit(cache=True, nogil=True)
def y_from_conservative_into(u, gas_r, gamma, out):
    """Y = (p, u, v, T) (n, 4) from U (n, 4) of an ideal gas (T = e/c_v, p = ρRT)."""
    for c in range(u.shape[0]):
        rho = u[c, 0]
        vx = u[c, 1] / rho
        vy = u[c, 2] / rho
        rho_e = u[c, 3] - 0.5 * rho * (vx * vx + vy * vy)
        out[c, 0] = (gamma - 1.0) * rho_e
        out[c, 1] = vx
        out[c, 2] = vy
        out[c, 3] = (gamma - 1.0) * rho_e / (rho * gas_r)


@njit(cache=True, nogil=True)
def limited(a, b, kind):
    """Limited slope from the backward and forward differences a, b (TVD limiters)."""
    if a * b <= 0.0:
        return 0.0
    if kind == LIM_MINMOD:
        return a if abs(a) < abs(b) else b
    if kind == LIM_VAN_LEER:
        return 2.0 * a * b / (a + b)
    s = 1.0 if a > 0.0 else -1.0
    if kind == LIM_SUPERBEE:
        return s * max(min(2.0 * abs(a), abs(b)), min(abs(a), 2.0 * abs(b)))
    return s * min(2.0 * abs(a), 2.0 * abs(b), 0.5 * abs(a + b))


@njit(cache=True, nogil=True)
def limited_slopes_into(w, nx, ny, bc, kind, walled, sx, sy):
    """Limited differences of W per cell along x and y (n, 4) each (a face value is W ± s/2).

    Beyond a slip side the neighbour is the mirror image (normal velocity negated); beyond any
    other side it is the cell itself (zero slope: first order next to open boundaries). A
    direction flagged in ``walled`` (2,) (one cell between two slip walls) has zero slopes
    (both neighbours are mirror images, the differences of opposite signs): set, not computed.
    """
    if walled[0]:
        sx[:] = 0.0
    if walled[1]:
        sy[:] = 0.0
    for j in range(ny):
        for i in range(nx):
            c = i + nx * j
            for k in range(4):
                wc = w[c, k]
                if not walled[0]:
                    if i > 0:
                        wl = w[c - 1, k]
                    elif bc[0] == BC_SLIP and k == 1:
                        wl = -wc
                    else:
                        wl = wc
                    if i < nx - 1:
                        wr = w[c + 1, k]
                    elif bc[1] == BC_SLIP and k == 1:
                        wr = -wc
                    else:
                        wr = wc
                    sx[c, k] = limited(wc - wl, wr - wc, kind)
                if not walled[1]:
                    if j > 0:
                        wb = w[c - nx, k]
                    elif bc[2] == BC_SLIP and k == 2:
                        wb = -wc
                    else:
                        wb = wc
                    if j < ny - 1:
                        wt = w[c + nx, k]
                    elif bc[3] == BC_SLIP and k == 2:
                        wt = -wc
                    else:
                        wt = wc
                    sy[c, k] = limited(wc - wb, wt - wc, kind)


@njit(cache=True, nogil=True)
def hllc_flux(rl, unl, utl, pl, rr, unr, utr, pr, gamma):
    """HLLC flux (mass, normal momentum, tangential momentum, energy) between two states.

    Wave speeds of Batten et al. (1997): S_L = min(u_L − c_L, ũ − c̃), S_R = max(u_R + c_R,
    ũ + c̃) with Roe averages, with which HLLC keeps density and pressure positive.
    """
    g1 = gamma - 1.0
    cl = math.sqrt(gamma * pl / rl)
    cr = math.sqrt(gamma * pr / rr)
    el = pl / g1 + 0.5 * rl * (unl * unl + utl * utl)
    er = pr / g1 + 0.5 * rr * (unr * unr + utr * utr)
    ql = math.sqrt(rl)
    qr = math.sqrt(rr)
    un_m = (ql * unl + qr * unr) / (ql + qr)
    ut_m = (ql * utl + qr * utr) / (ql + qr)
    h_m = (ql * (el + pl) / rl + qr * (er + pr) / rr) / (ql + qr)
    c_m = math.sqrt(max(g1 * (h_m - 0.5 * (un_m * un_m + ut_m * ut_m)), 0.0))
    sl = min(unl - cl, un_m - c_m)
    sr = max(unr + cr, un_m + c_m)
    if sl >= 0.0:
        return rl * unl, rl * unl * unl + pl, rl * unl * utl, unl * (el + pl)
    if sr <= 0.0:
        return rr * unr, rr * unr * unr + pr, rr * unr * utr, unr * (er + pr)
    ml = rl * (sl - unl)
    mr = rr * (sr - unr)
    ss = (pr - pl + unl * ml - unr * mr) / (ml - mr)
    if ss >= 0.0:
        r, un, ut, p, e, s = rl, unl, utl, pl, el, sl
    else:
        r, un, ut, p, e, s = rr, unr, utr, pr, er, sr
    fac = r * (s - un) / (s - ss)
    e_star = fac * (e / r + (ss - un) * (ss + p / (r * (s - un))))
    return (r * un + s * (fac - r),
            r * un * un + p + s * (fac * ss - r * un),
            r * un * ut + s * (fac * ut - r * ut),
            un * (e + p) + s * (e_star - e))


@njit(cache=True, nogil=True)
def _boundary_flux(side, rho, un, ut, p, interior_right, bc, ext, gamma, out, row):
    """Flux through a face of side ``side`` whose interior state is (ρ, u_n, u_t, p).

    The normal points along +x (+y); ``interior_right`` is True on the left (bottom) side.
    A slip wall passes only the normal momentum (the mirror problem's p*), so mass and energy
    fluxes are exactly zero and a closed box conserves to round-off.
    """
    kind = bc[side]
    if kind == BC_SLIP:
        gr, gun, gut, gp = rho, -un, ut, p
    elif kind == BC_OUTFLOW:
        gr, gun, gut, gp = rho, un, ut, p
    else:
        gr = ext[side, 0]
        if side < 2:
            gun, gut = ext[side, 1], ext[side, 2]
        else:
            gun, gut = ext[side, 2], ext[side, 1]
        gp = ext[side, 3]
    if interior_right:
        f = hllc_flux(gr, gun, gut, gp, rho, un, ut, p, gamma)
    else:
        f = hllc_flux(rho, un, ut, p, gr, gun, gut, gp, gamma)
    fm, fn, ft, fe = f
    if kind == BC_SLIP:
        fm, ft, fe = 0.0, 0.0, 0.0
    out[row, 0] = fm
    if side < 2:
        out[row, 1] = fn
        out[row, 2] = ft
    else:
        out[row, 1] = ft
        out[row, 2] = fn
    out[row, 3] = fe


@njit(cache=True, nogil=True, parallel=True)
def _line_fluxes_into(w, wc, s, first_order, n_lines, n_along, line_cell, step, line_face,
                      face_step, normal, lo_side, hi_side, gamma, bc, ext, out):
    """HLLC fluxes on the faces of ``n_lines`` lines of cells along one axis: cell k of line l
    is ``line_cell l + step k``, face k (k = 0..n_along) is ``line_face l + face_step k``;
    ``normal`` is the column of the normal velocity in W (1 for x, 2 for y)."""
    t = 3 - normal
    for line in prange(n_lines):         # lines write disjoint faces: threads over lines
        for k in range(n_along + 1):
            f = line_face * line + face_step * k
            ca = line_cell * line + step * (k - 1)
            cb = line_cell * line + step * k
            lo = k > 0 and first_order[ca] != 0
            hi = k < n_along and first_order[cb] != 0
            first = lo or hi
            one = 0.0 if first else 0.5
            src = w if first else wc
            rl = unl = utl = pl = rr = unr = utr = pr = 0.0
            if k > 0:
                rl = src[ca, 0] + one * s[ca, 0]
                unl = src[ca, normal] + one * s[ca, normal]
                utl = src[ca, t] + one * s[ca, t]
                pl = src[ca, 3] + one * s[ca, 3]
            if k < n_along:
                rr = src[cb, 0] - one * s[cb, 0]
                unr = src[cb, normal] - one * s[cb, normal]
                utr = src[cb, t] - one * s[cb, t]
                pr = src[cb, 3] - one * s[cb, 3]
            if k == 0:
                _boundary_flux(lo_side, rr, unr, utr, pr, True, bc, ext, gamma, out, f)
            elif k == n_along:
                _boundary_flux(hi_side, rl, unl, utl, pl, False, bc, ext, gamma, out, f)
            else:
                fm, fn, ft, fe = hllc_flux(rl, unl, utl, pl, rr, unr, utr, pr, gamma)
                out[f, 0] = fm
                out[f, normal] = fn
                out[f, t] = ft
                out[f, 3] = fe


@njit(cache=True, nogil=True)
def face_fluxes_into(w, wc, sx, sy, first_order, nx, ny, gamma, bc, ext, walled, fx, fy):
    """HLLC fluxes on every x-face (fx, ((nx+1) ny, 4)) and y-face (fy, (nx (ny+1), 4)).

    Face states are the MUSCL reconstruction W_c ± s/2 of the two cells (W_c = W, or the
    MUSCL–Hancock half-step state), or both cell averages W where either cell is flagged in
    ``first_order`` (n,) (the per-cell fallback). A direction flagged in ``walled`` (2,) (one
    cell between two slip walls: a 1-D strip) carries no flux: its two walls' pressures are
    taken to balance, as :func:`max_signal_rate` takes it to carry no waves.
    """
    if walled[0]:
        fx[:] = 0.0
    else:
        _line_fluxes_into(w, wc, sx, first_order, ny, nx, nx, 1, nx + 1, 1, 1, 0, 1, gamma, bc,
                          ext, fx)
    if walled[1]:
        fy[:] = 0.0
    else:
        _line_fluxes_into(w, wc, sy, first_order, nx, ny, 1, nx, 1, nx, 2, 2, 3, gamma, bc, ext,
                          fy)


@njit(cache=True, nogil=True)
def _admissible(rho, p):
    return rho > 0.0 and p > 0.0 and math.isfinite(rho) and math.isfinite(p)


@njit(cache=True, nogil=True)
def hancock_predict_into(w, sx, sy, lam_x, lam_y, gamma, wc, first_order):
    """MUSCL–Hancock half step in primitive variables (Toro §14.4), per cell:
    W_c = W − ½ Δt/Δx A_x(W) s_x − ½ Δt/Δy A_y(W) s_y, A the quasi-linear Euler matrices.
    Flags in ``first_order`` the cells with a face state W_c ± s/2 of non-positive ρ or p;
    returns how many were newly flagged."""
    new = 0
    for c in range(w.shape[0]):
        r, u, v, p = w[c, 0], w[c, 1], w[c, 2], w[c, 3]
        ax, ay = 0.5 * lam_x, 0.5 * lam_y
        xr, xu, xv, xp = sx[c, 0], sx[c, 1], sx[c, 2], sx[c, 3]
        yr, yu, yv, yp = sy[c, 0], sy[c, 1], sy[c, 2], sy[c, 3]
        wc[c, 0] = r - ax * (u * xr + r * xu) - ay * (v * yr + r * yv)
        wc[c, 1] = u - ax * (u * xu + xp / r) - ay * v * yu
        wc[c, 2] = v - ax * u * xv - ay * (v * yv + yp / r)
        wc[c, 3] = p - ax * (u * xp + gamma * p * xu) - ay * (v * yp + gamma * p * yv)
        good = True
        for sgn in (-0.5, 0.5):
            good = (good and _admissible(wc[c, 0] + sgn * xr, wc[c, 3] + sgn * xp)
                    and _admissible(wc[c, 0] + sgn * yr, wc[c, 3] + sgn * yp))
        if not good and first_order[c] == 0:
            first_order[c] = 1
            new += 1
    return new


@njit(cache=True, nogil=True)
def flux_update_into(u, fx, fy, nx, ny, lam_x, lam_y, out):
    """Forward Euler: out = U − Δt/Δx (F_{i+½} − F_{i−½}) − Δt/Δy (G_{j+½} − G_{j−½})."""
    for j in range(ny):
        for i in range(nx):
            c = i + nx * j
            f = i + (nx + 1) * j
            g = i + nx * j
            for k in range(4):
                out[c, k] = (u[c, k] - lam_x * (fx[f + 1, k] - fx[f, k])
                             - lam_y * (fy[g + nx, k] - fy[g, k]))


@njit(cache=True, nogil=True)
def flag_bad_cells(u, gamma, first_order):
    """Flag the cells of U whose density or pressure is not positive and finite; return how many
    were newly flagged (cells already flagged are not counted again)."""
    new = 0
    for c in range(u.shape[0]):
        rho = u[c, 0]
        rho_e = u[c, 3] - 0.5 * (u[c, 1] ** 2 + u[c, 2] ** 2) / rho
        good = rho > 0.0 and rho_e > 0.0 and math.isfinite(rho_e)
        if not good and first_order[c] == 0:
            first_order[c] = 1
            new += 1
    return new


@njit(cache=True, nogil=True)
def side_rates_into(fx, fy, nx, ny, dx, dy, out):
    """What each side's fluxes add to the fluid's totals per unit time, out (4 sides, 4)."""
    for s in range(4):
        for k in range(4):
            out[s, k] = 0.0
    for j in range(ny):
        for k in range(4):
            out[0, k] += fx[(nx + 1) * j, k] * dy
            out[1, k] -= fx[nx + (nx + 1) * j, k] * dy
    for i in range(nx):
        for k in range(4):
            out[2, k] += fy[i, k] * dx
            out[3, k] -= fy[i + nx * ny, k] * dx


@njit(cache=True, nogil=True)
def secant_mass_into(ya, yb, gas_r, gamma, volume, out):
    """Cell matrices M (n, 4, 4) with M (Y_b − Y_a) = V (U(Y_b) − U(Y_a)) exactly (ideal gas).

    The path p, then u, then v, then T: U is linear in p, u and v along its legs and ∝ 1/T along
    the last, so each column is an exact difference quotient without a division by the step.
    """
    g1 = gamma - 1.0
    for c in range(ya.shape[0]):
        ua, va, ta = ya[c, 1], ya[c, 2], ya[c, 3]       # U is linear in p: p_a drops out
        pb, ub, vb, tb = yb[c, 0], yb[c, 1], yb[c, 2], yb[c, 3]
        inv = 1.0 / (gas_r * ta)
        rho_ba = pb * inv
        dt_col = -pb / (gas_r * ta * tb)
        m = out[c]
        m[0, 0] = volume * inv
        m[1, 0] = volume * ua * inv
        m[2, 0] = volume * va * inv
        m[3, 0] = volume * (1.0 / g1 + 0.5 * (ua * ua + va * va) * inv)
        m[0, 1] = 0.0
        m[1, 1] = volume * rho_ba
        m[2, 1] = 0.0
        m[3, 1] = volume * 0.5 * rho_ba * (ua + ub)
        m[0, 2] = 0.0
        m[1, 2] = 0.0
        m[2, 2] = volume * rho_ba
        m[3, 2] = volume * 0.5 * rho_ba * (va + vb)
        m[0, 3] = volume * dt_col
        m[1, 3] = volume * dt_col * ub
        m[2, 3] = volume * dt_col * vb
        m[3, 3] = volume * dt_col * 0.5 * (ub * ub + vb * vb)


@njit(cache=True, nogil=True)
def max_signal_rate(y, gas_r, gamma, inv_dx, inv_dy):
    """max over cells of (|u| + c)/Δx + (|v| + c)/Δy [1/s] from Y = (p, u, v, T), c = √(γRT)
    (NaN for a non-finite or non-positive state); ``inv_dx`` 0 leaves x out (a walled strip)."""
    top = 0.0
    for c in range(y.shape[0]):
        p, temp = y[c, 0], y[c, 3]
        if not (p > 0.0 and temp > 0.0 and math.isfinite(p) and math.isfinite(temp)):
            return math.nan
        cs = math.sqrt(gamma * gas_r * temp)
        rate = (abs(y[c, 1]) + cs) * inv_dx + (abs(y[c, 2]) + cs) * inv_dy
        if rate > top:
            top = rate
    return top


@njit(cache=True, nogil=True)
def explicit_residual_into(y, y_target, u_target, source, scale, c_source, gas_r, gamma, volume,
                           res, mass):
    """res = scale (U(Y) − U*) + c_source s per cell and the secant mass (:func:`secant_mass_into`)
    from Y to Y*, in one pass over the cells."""
    g1 = gamma - 1.0
    for c in range(y.shape[0]):
        p, vx, vy, temp = y[c, 0], y[c, 1], y[c, 2], y[c, 3]
        rho = p / (gas_r * temp)
        res[c, 0] = scale * (rho - u_target[c, 0]) + c_source * source[c, 0]
        res[c, 1] = scale * (rho * vx - u_target[c, 1]) + c_source * source[c, 1]
        res[c, 2] = scale * (rho * vy - u_target[c, 2]) + c_source * source[c, 2]
        res[c, 3] = (scale * (p / g1 + 0.5 * rho * (vx * vx + vy * vy) - u_target[c, 3])
                     + c_source * source[c, 3])
    secant_mass_into(y, y_target, gas_r, gamma, volume, mass)


@njit(cache=True, nogil=True)
def source_rate_update(y, u_target, scale, gamma_a, gas_r, gamma, source):
    """s ← (scale (U(Y) − U*) − (1 − γ_a) s)/γ_a in place: the coupling's source rate at t_{n+1}
    from the step's impulse (scale = V/Δt), generalized-α's rate rule."""
    g1 = gamma - 1.0
    for c in range(y.shape[0]):
        p, vx, vy, temp = y[c, 0], y[c, 1], y[c, 2], y[c, 3]
        rho = p / (gas_r * temp)
        u = (rho, rho * vx, rho * vy, p / g1 + 0.5 * rho * (vx * vx + vy * vy))
        for k in range(4):
            imp = scale * (u[k] - u_target[c, k])
            source[c, k] = (imp - (1.0 - gamma_a) * source[c, k]) / gamma_a


@njit(cache=True, nogil=True)
def side_rates_commit(step_rates, gamma_a, alpha_m, side_rate, reported):
    """The sides' α_m-level rates (4, 4) of an accepted step, in place: new = (r − (1 − γ_a)
    side_rate)/γ_a, whose generalized-α impulse is the step's Δt × mean rate r; reported = α_m
    new + (1 − α_m) side_rate; side_rate ← new."""
    for s in range(step_rates.shape[0]):
        for k in range(step_rates.shape[1]):
            old = side_rate[s, k]
            new = (step_rates[s, k] - (1.0 - gamma_a) * old) / gamma_a
            reported[s, k] = alpha_m * new + (1.0 - alpha_m) * old
            side_rate[s, k] = new


@njit(cache=True, nogil=True)
def totals_into(y, gas_r, gamma, volume, out):
    """out (5,) = V Σ (ρ, ρu, ρv, ρE, ρ|u|) over the cells of Y."""
    g1 = gamma - 1.0
    for k in range(5):
        out[k] = 0.0
    for c in range(y.shape[0]):
        p, vx, vy, temp = y[c, 0], y[c, 1], y[c, 2], y[c, 3]
        rho = p / (gas_r * temp)
        q2 = vx * vx + vy * vy
        out[0] += rho
        out[1] += rho * vx
        out[2] += rho * vy
        out[3] += p / g1 + 0.5 * rho * q2
        out[4] += rho * math.sqrt(q2)
    for k in range(5):
        out[k] *= volume


@njit(cache=True, nogil=True)
def _dual_coordinate(x, lower, h, n):
    """Index i0, fraction t and dt/dx of a coordinate on the line of cell centres, clamped to
    the outer centres (within half a cell of the side the value is the outer cell's)."""
    if n == 1:
        return 0, 0.0, 0.0
    s = (x - lower) / h - 0.5
    if s <= 0.0:
        return 0, 0.0, 0.0
    if s >= n - 1:
        return n - 2, 1.0, 0.0
    i0 = min(int(s), n - 2)
    return i0, s - i0, 1.0 / h


@njit(cache=True, nogil=True)
def dual_basis_into(points, lower, upper, dx, dy, nx, ny, idx, val, grad, inside):
    """Bilinear interpolation between cell centres at points (m, 2): idx, val (m, 4),
    grad (m, 4, 2) [1/m], inside (m,). Rows of points outside the domain are zero."""
    for p in range(points.shape[0]):
        x, y = points[p, 0], points[p, 1]
        ok = lower[0] <= x <= upper[0] and lower[1] <= y <= upper[1]
        inside[p] = ok
        if not ok:
            for a in range(4):
                idx[p, a] = 0
                val[p, a] = 0.0
                grad[p, a, 0] = 0.0
                grad[p, a, 1] = 0.0
            continue
        i0, tx, gx = _dual_coordinate(x, lower[0], dx, nx)
        j0, ty, gy = _dual_coordinate(y, lower[1], dy, ny)
        i1 = min(i0 + 1, nx - 1)
        j1 = min(j0 + 1, ny - 1)
        idx[p, 0] = i0 + nx * j0
        idx[p, 1] = i1 + nx * j0
        idx[p, 2] = i0 + nx * j1
        idx[p, 3] = i1 + nx * j1
        val[p, 0] = (1.0 - tx) * (1.0 - ty)
        val[p, 1] = tx * (1.0 - ty)
        val[p, 2] = (1.0 - tx) * ty
        val[p, 3] = tx * ty
        grad[p, 0, 0] = -gx * (1.0 - ty)
        grad[p, 1, 0] = gx * (1.0 - ty)
        grad[p, 2, 0] = -gx * ty
        grad[p, 3, 0] = gx * ty
        grad[p, 0, 1] = -(1.0 - tx) * gy
        grad[p, 1, 1] = -tx * gy
        grad[p, 2, 1] = (1.0 - tx) * gy
        grad[p, 3, 1] = tx * gy


@njit(cache=True, nogil=True)
def first_bad_cell(y):
    """(index, code) of the first cell of Y with a non-finite value (1), p <= 0 (2) or T <= 0
    (3); (−1, 0) when every cell is good."""
    for c in range(y.shape[0]):
        for k in range(4):
            if not math.isfinite(y[c, k]):
                return c, 1
        if y[c, 0] <= 0.0:
            return c, 2
        if y[c, 3] <= 0.0:
            return c, 3
    return -1, 0


@njit(cache=True, nogil=True)
def muscl_stage_into(u_in, lam_x, lam_y, hancock, nx, ny, dx, dy, gamma, bc, ext, walled, kind,
                     rounds, w, wc, sx, sy, flag, fx, fy, out, rates):
    """One explicit MUSCL–HLLC update out = U − Δt div F from u_in, in one call: primitive
    state, limited slopes, (``hancock``: the half-step predictor, else W_c = W), fluxes, update,
    and up to ``rounds`` rounds of the per-cell first-order fallback (flag the cells that lost
    positivity, recompute their faces first order); the sides' rates (4, 4) of the final
    fluxes. Returns the number of cells computed first order."""
    primitive_into(u_in, gamma, w)
    limited_slopes_into(w, nx, ny, bc, kind, walled, sx, sy)
    flag[:] = 0
    if hancock:
        hancock_predict_into(w, sx, sy, lam_x, lam_y, gamma, wc, flag)
        centre = wc
    else:
        centre = w
    for _ in range(rounds):
        face_fluxes_into(w, centre, sx, sy, flag, nx, ny, gamma, bc, ext, walled, fx, fy)
        flux_update_into(u_in, fx, fy, nx, ny, lam_x, lam_y, out)
        if flag_bad_cells(out, gamma, flag) == 0:
            break
    side_rates_into(fx, fy, nx, ny, dx, dy, rates)
    count = 0
    for c in range(flag.shape[0]):
        count += flag[c]
    return count


def empty_work(n: int, nx: int, ny: int) -> dict:
    """Every array one explicit stage needs, allocated once."""
    return {"w": np.empty((n, 4)), "wc": np.empty((n, 4)), "sx": np.empty((n, 4)),
            "sy": np.empty((n, 4)),
            "flag": np.zeros(n, dtype=np.int8), "fx": np.empty(((nx + 1) * ny, 4)),
            "fy": np.empty((nx * (ny + 1), 4)), "rates": np.empty((4, 4))}
