"""numba kernels of the finite-volume fluid: pure functions over flat arrays.

Data layout. Cells are numbered ``c = i + nx j`` (i along x, j along y), as the IGA fluid numbers
its control points. Per cell: conservation variables U = (ρ, ρu, ρv, ρE) [kg/m³, kg/(m² s),
J/m³] and the block's Y = (p, u, v, T), (n, 4) each as the block holds them; the step's own
arrays, the primitive variables W = (ρ, u, v, p), the Hancock centre W_c and the slopes, are
(4, n), one row per variable (structure of arrays: the per-cell loops run along rows of unit
stride and vectorise, which loops over the 4 columns of an (n, 4) array do not). x-faces are
numbered ``f = i + (nx + 1) j`` (i = 0..nx), y-faces ``g = i + nx j`` (j = 0..ny); face fluxes
(4, faces) are (mass, x-momentum, y-momentum, energy) per unit face length, one row per
variable (so that runs of faces are contiguous: the HLLC sweep vectorises).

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


@njit(cache=True, nogil=True, error_model="numpy")
def primitive_into(u, gamma, w):
    """W = (ρ, u, v, p) (4, n) from U (n, 4)."""
    for c in range(u.shape[0]):
        rho = u[c, 0]
        vx = u[c, 1] / rho
        vy = u[c, 2] / rho
        w[0, c] = rho
        w[1, c] = vx
        w[2, c] = vy
        w[3, c] = (gamma - 1.0) * (u[c, 3] - 0.5 * rho * (vx * vx + vy * vy))


@njit(cache=True, nogil=True, error_model="numpy")
def conservative_from_y_into(y, gas_r, gamma, out):
    """U (n, 4) from Y = (p, u, v, T) (n, 4) of an ideal gas (ρ = p/(RT), ρe = p/(γ − 1))."""
    for c in range(y.shape[0]):
        rho = y[c, 0] / (gas_r * y[c, 3])
        out[c, 0] = rho
        out[c, 1] = rho * y[c, 1]
        out[c, 2] = rho * y[c, 2]
        out[c, 3] = y[c, 0] / (gamma - 1.0) + 0.5 * rho * (y[c, 1] ** 2 + y[c, 2] ** 2)


@njit(cache=True, nogil=True, error_model="numpy")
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


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def limited(a, b, kind):
    """Limited slope from the backward and forward differences a, b (TVD limiters); the
    limiter's value is formed, then zeroed where a b <= 0 (no branch on the data: the cell
    loops vectorise). Inlined, so that a constant ``kind`` folds its branches away."""
    s = 1.0 if a > 0.0 else -1.0
    if kind == LIM_MINMOD:
        r = a if abs(a) < abs(b) else b
    elif kind == LIM_VAN_LEER:
        r = 2.0 * a * b / (a + b)
    elif kind == LIM_SUPERBEE:
        r = s * max(min(2.0 * abs(a), abs(b)), min(abs(a), 2.0 * abs(b)))
    else:
        r = s * min(2.0 * abs(a), 2.0 * abs(b), 0.5 * abs(a + b))
    return 0.0 if a * b <= 0.0 else r


@njit(cache=True, nogil=True)
def _edge_slope(w, c, k, has_lo, has_hi, step, slip_lo, slip_hi, normal, kind):
    """Cell c's limited slope of W[k] along an axis (neighbours c ∓ ``step``) next to a side:
    beyond a slip side the mirror image (the normal velocity ``normal`` negated), beyond any
    other the cell itself."""
    wc = w[k, c]
    if has_lo:
        wl = w[k, c - step]
    elif slip_lo and k == normal:
        wl = -wc
    else:
        wl = wc
    if has_hi:
        wr = w[k, c + step]
    elif slip_hi and k == normal:
        wr = -wc
    else:
        wr = wc
    return limited(wc - wl, wr - wc, kind)


@njit(cache=True, nogil=True, inline="always")
def _slopes_with(w, nx, ny, bc, kind, walled, sx, sy):
    """:func:`limited_slopes_into`'s body, inlined for each limiter: ``kind`` a constant, the
    interior loops are one limiter's branch-free arithmetic along unit-stride rows. They index
    views from 0 up (an index LLVM cannot prove non-negative keeps numba's wraparound select
    and the loop scalar: 3.5× slower, measured)."""
    if not walled[0]:
        slip_l, slip_r = bc[0] == BC_SLIP, bc[1] == BC_SLIP
        for j in range(ny):
            row = nx * j
            for k in range(4):
                a, out = w[k, row:row + nx], sx[k, row:row + nx]
                for i in range(1, nx - 1):
                    out[i] = limited(a[i] - a[i - 1], a[i + 1] - a[i], kind)
            for i in (0, nx - 1):
                c = row + i
                for k in range(4):
                    sx[k, c] = _edge_slope(w, c, k, i > 0, i < nx - 1, 1, slip_l, slip_r, 1,
                                           kind)
    if not walled[1]:
        slip_b, slip_t = bc[2] == BC_SLIP, bc[3] == BC_SLIP
        m = nx * (ny - 2)                  # the interior rows' cells, from c = nx on
        for k in range(4):
            below, mid, above = w[k, :m], w[k, nx:nx + m], w[k, 2 * nx:2 * nx + m]
            out = sy[k, nx:nx + m]
            for i in range(m):
                out[i] = limited(mid[i] - below[i], above[i] - mid[i], kind)
        for j in (0, ny - 1):
            for i in range(nx):
                c = i + nx * j
                for k in range(4):
                    sy[k, c] = _edge_slope(w, c, k, j > 0, j < ny - 1, nx, slip_b, slip_t, 2,
                                           kind)


@njit(cache=True, nogil=True, error_model="numpy")
def limited_slopes_into(w, nx, ny, bc, kind, walled, sx, sy):
    """Limited differences of W (4, n) per cell along x and y, (4, n) each (a face value is
    W ± s/2).

    Beyond a slip side the neighbour is the mirror image (normal velocity negated); beyond any
    other side it is the cell itself (zero slope: first order next to open boundaries). A
    direction flagged in ``walled`` (2,) (one cell between two slip walls) has zero slopes
    (both neighbours are mirror images, the differences of opposite signs): its array is not
    written, it holds the zeros :func:`empty_work` put there (no fill per step).
    Interior cells in one loop without side tests, the cells along the sides after it; one
    compiled copy per limiter (the choice made once, not per value: 3× faster, measured).
    """
    if kind == LIM_SUPERBEE:
        _slopes_with(w, nx, ny, bc, LIM_SUPERBEE, walled, sx, sy)
    elif kind == LIM_MC:
        _slopes_with(w, nx, ny, bc, LIM_MC, walled, sx, sy)
    elif kind == LIM_VAN_LEER:
        _slopes_with(w, nx, ny, bc, LIM_VAN_LEER, walled, sx, sy)
    else:
        _slopes_with(w, nx, ny, bc, LIM_MINMOD, walled, sx, sy)


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def hllc_flux(rl, unl, utl, pl, rr, unr, utr, pr, gamma):
    """HLLC flux (mass, normal momentum, tangential momentum, energy) between two states.

    Wave speeds of Batten et al. (1997): S_L = min(u_L − c_L, ũ − c̃), S_R = max(u_R + c_R,
    ũ + c̃) with Roe averages, with which HLLC keeps density and pressure positive.
    Branch-free (every case computed, the right one selected) so that a loop over faces
    vectorises; the selected value is the same expression as in a branching form, bit for bit.
    Inlined where it is called (numba IR): left a call, LLVM does not inline a function this
    long and the face loop stays scalar (measured 2.6× slower at 3200 faces).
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
    ml = rl * (sl - unl)
    mr = rr * (sr - unr)
    ss = (pr - pl + unl * ml - unr * mr) / (ml - mr)
    left = ss >= 0.0                      # the star state on the contact's upwind side
    r = rl if left else rr
    un = unl if left else unr
    ut = utl if left else utr
    p = pl if left else pr
    e = el if left else er
    s = sl if left else sr
    fac = r * (s - un) / (s - ss)
    e_star = fac * (e / r + (ss - un) * (ss + p / (r * (s - un))))
    fm = r * un + s * (fac - r)
    fn = r * un * un + p + s * (fac * ss - r * un)
    ft = r * un * ut + s * (fac * ut - r * ut)
    fe = un * (e + p) + s * (e_star - e)
    sup_l, sup_r = sl >= 0.0, sr <= 0.0   # supersonic: the upwind side's physical flux
    fm = rl * unl if sup_l else (rr * unr if sup_r else fm)
    fn = rl * unl * unl + pl if sup_l else (rr * unr * unr + pr if sup_r else fn)
    ft = rl * unl * utl if sup_l else (rr * unr * utr if sup_r else ft)
    fe = unl * (el + pl) if sup_l else (unr * (er + pr) if sup_r else fe)
    return fm, fn, ft, fe


@njit(cache=True, nogil=True, error_model="numpy")
def _hllc_run(rl, unl, utl, pl, rr, unr, utr, pr, gamma, fm, fn, ft, fe):
    """:func:`hllc_flux` over aligned runs (1-D arrays) of left and right face states: a
    loop of independent faces with unit stride, which LLVM vectorises (sqrt and division in
    SIMD lanes, IEEE-exact: the same bits as face by face)."""
    for m in range(rl.shape[0]):
        fm[m], fn[m], ft[m], fe[m] = hllc_flux(rl[m], unl[m], utl[m], pl[m], rr[m], unr[m],
                                               utr[m], pr[m], gamma)


@njit(cache=True, nogil=True, error_model="numpy")
def face_states_into(wc, sx, sy, walled, xs, ys):
    """The MUSCL face states per cell, one row per variable (structure of arrays, for
    :func:`_hllc_run`) from W_c and the slopes (4, n): xs[0] (4, n) = W_c − s_x/2 at the cell's
    low x-face, xs[1] = W_c + s_x/2 at its high x-face; ys likewise along y. A walled direction
    carries no flux: not filled."""
    for d, s, st in ((0, sx, xs), (1, sy, ys)):
        if walled[d]:
            continue
        for k in range(4):
            for c in range(wc.shape[1]):
                st[0, k, c] = wc[k, c] - 0.5 * s[k, c]
                st[1, k, c] = wc[k, c] + 0.5 * s[k, c]


@njit(cache=True, nogil=True)
def _boundary_flux(side, rho, un, ut, p, interior_right, bc, ext, gamma, out, row):
    """Flux through a face of side ``side`` whose interior state is (ρ, u_n, u_t, p), into
    column ``row`` of out (4, faces).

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
    out[0, row] = fm
    if side < 2:
        out[1, row] = fn
        out[2, row] = ft
    else:
        out[1, row] = ft
        out[2, row] = fn
    out[3, row] = fe


@njit(cache=True, nogil=True)
def _interior_row(states, r, row_cells, count, shift, row_faces, first, normal, gamma, out):
    """HLLC on the interior faces of row r of one axis: face m (m < ``count``) is column
    ``row_faces r + first + m`` of out (4, faces), between the cells a = ``row_cells`` r + m
    (its high face state, states[1]) and a + ``shift`` (its low one, states[0]); ``normal`` is
    the row of the normal velocity (1 for x, 2 for y)."""
    t = 3 - normal
    hi, lo = states[1], states[0]
    a = slice(row_cells * r, row_cells * r + count)
    b = slice(row_cells * r + shift, row_cells * r + shift + count)
    f = slice(row_faces * r + first, row_faces * r + first + count)
    _hllc_run(hi[0, a], hi[normal, a], hi[t, a], hi[3, a], lo[0, b], lo[normal, b], lo[t, b],
              lo[3, b], gamma, out[0, f], out[normal, f], out[t, f], out[3, f])


@njit(cache=True, nogil=True, parallel=True)
def _rows_threaded(states, n_rows, row_cells, count, shift, row_faces, first, normal, gamma,
                   out):
    for r in prange(n_rows):             # rows write disjoint faces
        _interior_row(states, r, row_cells, count, shift, row_faces, first, normal, gamma, out)


@njit(cache=True, nogil=True)
def _interior_fluxes_into(states, n_rows, row_cells, count, shift, row_faces, first, normal,
                          gamma, out):
    """:func:`_interior_row` over ``n_rows`` rows, threaded over the rows where there are
    several (on one row, a 1-D strip's, a parallel launch costs and cannot gain)."""
    if n_rows > 1:
        _rows_threaded(states, n_rows, row_cells, count, shift, row_faces, first, normal, gamma,
                       out)
    else:
        for r in range(n_rows):
            _interior_row(states, r, row_cells, count, shift, row_faces, first, normal, gamma,
                          out)


@njit(cache=True, nogil=True)
def _first_order_face(w, s, ca, cb, normal, gamma, out, f):
    """Recompute face f (a column of out (4, faces)) between cells ca and cb from their cell
    averages: the per-cell fallback's face."""
    t = 3 - normal
    fm, fn, ft, fe = hllc_flux(w[0, ca] + 0.0 * s[0, ca], w[normal, ca] + 0.0 * s[normal, ca],
                               w[t, ca] + 0.0 * s[t, ca], w[3, ca] + 0.0 * s[3, ca],
                               w[0, cb] - 0.0 * s[0, cb], w[normal, cb] - 0.0 * s[normal, cb],
                               w[t, cb] - 0.0 * s[t, cb], w[3, cb] - 0.0 * s[3, cb], gamma)
    out[0, f] = fm
    out[normal, f] = fn
    out[t, f] = ft
    out[3, f] = fe


@njit(cache=True, nogil=True)
def _side_state(w, s, states, c, hi, flagged, normal):
    """A boundary face's interior state (ρ, u_n, u_t, p): cell c's high (``hi``) or low face
    state, or (where flagged) its average, as :func:`_first_order_face` forms it."""
    t = 3 - normal
    if flagged and hi:
        return (w[0, c] + 0.0 * s[0, c], w[normal, c] + 0.0 * s[normal, c],
                w[t, c] + 0.0 * s[t, c], w[3, c] + 0.0 * s[3, c])
    if flagged:
        return (w[0, c] - 0.0 * s[0, c], w[normal, c] - 0.0 * s[normal, c],
                w[t, c] - 0.0 * s[t, c], w[3, c] - 0.0 * s[3, c])
    st = states[1 if hi else 0]
    return st[0, c], st[normal, c], st[t, c], st[3, c]


@njit(cache=True, nogil=True)
def face_fluxes_into(w, sx, sy, xs, ys, first_order, nx, ny, gamma, bc, ext, walled, fx, fy):
    """HLLC fluxes on every x-face (fx, (4, (nx+1) ny)) and y-face (fy, (4, nx (ny+1))).

    Face states are the MUSCL reconstruction W_c ± s/2 of the two cells (xs, ys of
    :func:`face_states_into`; W_c = W, or the MUSCL–Hancock half-step state), or both cell
    averages W where either cell is flagged in ``first_order`` (n,) (the per-cell fallback: those
    faces are recomputed after the vectorised sweep). A direction flagged in ``walled`` (2,)
    (one cell between two slip walls: a 1-D strip) carries no flux: its two walls' pressures
    are taken to balance, as :func:`max_signal_rate` takes it to carry no waves; its array is
    not written, it holds the zeros :func:`empty_work` put there (no fill per step).
    """
    if not walled[0]:
        _interior_fluxes_into(xs, ny, nx, nx - 1, 1, nx + 1, 1, 1, gamma, fx)
        for j in range(ny):
            lo, hi = nx * j, nx * j + nx - 1
            rho, un, ut, p = _side_state(w, sx, xs, lo, False, first_order[lo] != 0, 1)
            _boundary_flux(0, rho, un, ut, p, True, bc, ext, gamma, fx, (nx + 1) * j)
            rho, un, ut, p = _side_state(w, sx, xs, hi, True, first_order[hi] != 0, 1)
            _boundary_flux(1, rho, un, ut, p, False, bc, ext, gamma, fx, nx + (nx + 1) * j)
    if not walled[1]:
        _interior_fluxes_into(ys, ny - 1, nx, nx, nx, nx, nx, 2, gamma, fy)
        for i in range(nx):
            lo, hi = i, i + nx * (ny - 1)
            rho, un, ut, p = _side_state(w, sy, ys, lo, False, first_order[lo] != 0, 2)
            _boundary_flux(2, rho, un, ut, p, True, bc, ext, gamma, fy, i)
            rho, un, ut, p = _side_state(w, sy, ys, hi, True, first_order[hi] != 0, 2)
            _boundary_flux(3, rho, un, ut, p, False, bc, ext, gamma, fy, i + nx * ny)
    for c in range(first_order.shape[0]):  # the fallback's interior faces, first order
        if first_order[c] == 0:
            continue
        i, j = c % nx, c // nx
        if not walled[0]:
            f = i + (nx + 1) * j
            if i > 0:
                _first_order_face(w, sx, c - 1, c, 1, gamma, fx, f)
            if i < nx - 1:
                _first_order_face(w, sx, c, c + 1, 1, gamma, fx, f + 1)
        if not walled[1]:
            if j > 0:
                _first_order_face(w, sy, c - nx, c, 2, gamma, fy, c)
            if j < ny - 1:
                _first_order_face(w, sy, c, c + nx, 2, gamma, fy, c + nx)


@njit(cache=True, nogil=True, inline="always")
def _admissible(rho, p):
    """ρ and p positive and finite (non-short-circuit: no branch on the data)."""
    return (rho > 0.0) & (p > 0.0) & math.isfinite(rho) & math.isfinite(p)


@njit(cache=True, nogil=True, error_model="numpy")
def hancock_predict_into(w, sx, sy, lam_x, lam_y, gamma, wc, first_order):
    """MUSCL–Hancock half step in primitive variables (Toro §14.4), per cell:
    W_c = W − ½ Δt/Δx A_x(W) s_x − ½ Δt/Δy A_y(W) s_y, A the quasi-linear Euler matrices; W,
    the slopes and W_c (4, n). Flags in ``first_order`` the cells with a face state W_c ± s/2
    of non-positive ρ or p; returns how many were newly flagged (the flag stored at every cell,
    unchanged or raised, without a branch: the loop vectorises)."""
    new = 0
    ax, ay = 0.5 * lam_x, 0.5 * lam_y
    for c in range(first_order.shape[0]):
        r, u, v, p = w[0, c], w[1, c], w[2, c], w[3, c]
        xr, xu, xv, xp = sx[0, c], sx[1, c], sx[2, c], sx[3, c]
        yr, yu, yv, yp = sy[0, c], sy[1, c], sy[2, c], sy[3, c]
        r_c = r - ax * (u * xr + r * xu) - ay * (v * yr + r * yv)
        p_c = p - ax * (u * xp + gamma * p * xu) - ay * (v * yp + gamma * p * yv)
        wc[0, c] = r_c
        wc[1, c] = u - ax * (u * xu + xp / r) - ay * v * yu
        wc[2, c] = v - ax * u * xv - ay * (v * yv + yp / r)
        wc[3, c] = p_c
        good = (_admissible(r_c - 0.5 * xr, p_c - 0.5 * xp)
                & _admissible(r_c + 0.5 * xr, p_c + 0.5 * xp)
                & _admissible(r_c - 0.5 * yr, p_c - 0.5 * yp)
                & _admissible(r_c + 0.5 * yr, p_c + 0.5 * yp))
        old = first_order[c]
        fresh = (not good) & (old == 0)
        first_order[c] = old | fresh
        new += fresh
    return new


@njit(cache=True, nogil=True, error_model="numpy")
def flux_update_into(u, fx, fy, nx, ny, lam_x, lam_y, walled, out):
    """Forward Euler: out = U − Δt/Δx (F_{i+½} − F_{i−½}) − Δt/Δy (G_{j+½} − G_{j−½}) from the
    face fluxes fx, fy (4, faces). A direction flagged in ``walled`` (2,) has zero fluxes, whose
    term (Δt/Δh (0 − 0) = +0, and x − (+0) = x for every x) is left out: the same bits."""
    for j in range(ny):
        for i in range(nx):
            c = i + nx * j
            f = i + (nx + 1) * j
            g = i + nx * j
            if walled[1]:
                for k in range(4):
                    out[c, k] = u[c, k] - lam_x * (fx[k, f + 1] - fx[k, f])
            elif walled[0]:
                for k in range(4):
                    out[c, k] = u[c, k] - lam_y * (fy[k, g + nx] - fy[k, g])
            else:
                for k in range(4):
                    out[c, k] = (u[c, k] - lam_x * (fx[k, f + 1] - fx[k, f])
                                 - lam_y * (fy[k, g + nx] - fy[k, g]))


@njit(cache=True, nogil=True, error_model="numpy")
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
def side_rates_into(fx, fy, nx, ny, dx, dy, walled, out):
    """What each side's fluxes (fx, fy (4, faces)) add to the fluid's totals per unit time,
    out (4 sides, 4). Each sum runs in face order in a local accumulator (no store to ``out``
    per face, which may alias the fluxes for all the compiler knows). The sides of a direction
    flagged in ``walled`` (2,) carry zero fluxes: their sums (+0 from +0 terms) are not run."""
    for k in range(4):
        left = right = bottom = top = 0.0
        if not walled[0]:
            for j in range(ny):
                left += fx[k, (nx + 1) * j] * dy
                right -= fx[k, nx + (nx + 1) * j] * dy
        if not walled[1]:
            for i in range(nx):
                bottom += fy[k, i] * dx
                top -= fy[k, i + nx * ny] * dx
        out[0, k] = left
        out[1, k] = right
        out[2, k] = bottom
        out[3, k] = top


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
def source_rate_from_u(u, u_target, scale, gamma_a, source):
    """s ← (scale (U − U*) − (1 − γ_a) s)/γ_a in place, U (n, 4) the cells' conservative state:
    the coupling's source rate at t_{n+1} from the step's impulse (scale = V/Δt),
    generalized-α's rate rule. Over the flat arrays (entry by entry: the loop vectorises)."""
    a, b, out = u.reshape(-1), u_target.reshape(-1), source.reshape(-1)
    for m in range(out.shape[0]):
        imp = scale * (a[m] - b[m])
        out[m] = (imp - (1.0 - gamma_a) * out[m]) / gamma_a


@njit(cache=True, nogil=True)
def source_rate_update(y, u_target, scale, gamma_a, gas_r, gamma, source, u):
    """:func:`source_rate_from_u` of U(Y) (into ``u`` (n, 4), scratch) for Y (n, 4)."""
    conservative_from_y_into(y, gas_r, gamma, u)
    source_rate_from_u(u, u_target, scale, gamma_a, source)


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
def _add_cell_totals(acc, p, vx, vy, rho, g1):
    """The accumulators (ρ, ρu, ρv, ρE, ρ|u|) (a tuple) with one cell of Y added."""
    q2 = vx * vx + vy * vy
    return (acc[0] + rho, acc[1] + rho * vx, acc[2] + rho * vy,
            acc[3] + (p / g1 + 0.5 * rho * q2), acc[4] + rho * math.sqrt(q2))


@njit(cache=True, nogil=True)
def _store_totals(acc, volume, out):
    for k in range(5):
        out[k] = acc[k] * volume


@njit(cache=True, nogil=True)
def totals_into(y, gas_r, gamma, volume, out):
    """out (5,) = V Σ (ρ, ρu, ρv, ρE, ρ|u|) over the cells of Y."""
    g1 = gamma - 1.0
    acc = (0.0, 0.0, 0.0, 0.0, 0.0)        # local accumulators, summed in cell order
    for c in range(y.shape[0]):
        p, vx, vy, temp = y[c, 0], y[c, 1], y[c, 2], y[c, 3]
        acc = _add_cell_totals(acc, p, vx, vy, p / (gas_r * temp), g1)
    _store_totals(acc, volume, out)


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


@njit(cache=True, nogil=True, error_model="numpy")
def state_summary_into(y, gas_r, gamma, volume, inv_dx, inv_dy, u, totals, rate, bad):
    """One pass over the cells of Y (n, 4) for what follows an accepted step: U(Y) into u
    (:func:`conservative_from_y_into`), totals (5,) (:func:`totals_into`), rate (1,) the
    max signal rate (:func:`max_signal_rate`) and bad (2,) the first bad cell and its code
    (:func:`first_bad_cell`), each formed as that kernel forms it (the same bits). No error
    on a division by zero (T = 0: a bad state, for :meth:`check` to report)."""
    g1 = gamma - 1.0
    acc = (0.0, 0.0, 0.0, 0.0, 0.0)
    top = 0.0
    bad[0], bad[1] = -1, 0
    for c in range(y.shape[0]):
        p, vx, vy, temp = y[c, 0], y[c, 1], y[c, 2], y[c, 3]
        rho = p / (gas_r * temp)
        u[c, 0] = rho
        u[c, 1] = rho * vx
        u[c, 2] = rho * vy
        u[c, 3] = p / (gamma - 1.0) + 0.5 * rho * (vx ** 2 + vy ** 2)
        acc = _add_cell_totals(acc, p, vx, vy, rho, g1)
        cs = math.sqrt(gamma * gas_r * temp)
        r = (abs(vx) + cs) * inv_dx + (abs(vy) + cs) * inv_dy
        if r > top:
            top = r
        if not (p > 0.0 and temp > 0.0 and math.isfinite(p) and math.isfinite(temp)):
            top = math.nan                 # stays NaN: NaN > x is false
        if bad[0] < 0:
            finite = (math.isfinite(p) & math.isfinite(vx) & math.isfinite(vy)
                      & math.isfinite(temp))
            code = 1 if not finite else (2 if p <= 0.0 else (3 if temp <= 0.0 else 0))
            if code:
                bad[0], bad[1] = c, code
    _store_totals(acc, volume, totals)
    rate[0] = top


@njit(cache=True, nogil=True)
def same_values(a, b):
    """True where the (n, 4) arrays a and b hold the same values (NaN never equal): one
    vectorised pass over the flat arrays."""
    x, z = a.reshape(-1), b.reshape(-1)
    same = True
    for m in range(x.shape[0]):
        same &= x[m] == z[m]
    return same


@njit(cache=True, nogil=True)
def muscl_stage_into(u_in, lam_x, lam_y, hancock, nx, ny, dx, dy, gamma, bc, ext, walled, kind,
                     rounds, w, wc, sx, sy, xs, ys, flag, fx, fy, out, rates):
    """One explicit MUSCL–HLLC update out = U − Δt div F from u_in, in one call: primitive
    state, limited slopes, (``hancock``: the half-step predictor, else W_c = W), face states,
    fluxes, update,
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
    face_states_into(centre, sx, sy, walled, xs, ys)
    for _ in range(rounds):
        face_fluxes_into(w, sx, sy, xs, ys, flag, nx, ny, gamma, bc, ext, walled, fx, fy)
        flux_update_into(u_in, fx, fy, nx, ny, lam_x, lam_y, walled, out)
        if flag_bad_cells(out, gamma, flag) == 0:
            break
    side_rates_into(fx, fy, nx, ny, dx, dy, walled, rates)
    count = 0
    for c in range(flag.shape[0]):
        count += flag[c]
    return count


@njit(cache=True, nogil=True)
def explicit_target_into(y_n, dt, hancock, nx, ny, dx, dy, gas_r, gamma, bc, ext, walled, kind,
                         rounds, work, have_u_n, u_n, u_target, y_target, step_rates):
    """The step's explicit target from Y_n (n, 4) in one call: U_n = U(Y_n) (unless
    ``have_u_n``: u_n holds it already, from :func:`state_summary_into`); MUSCL–Hancock's
    one update U* = U_n − Δt div F (``hancock``) or SSP-RK2's ½ (U_n + E(E(U_n))) of two
    forward-Euler stages (:func:`muscl_stage_into`); Y* = Y(U*); ``step_rates`` (4, 4) the
    step's mean boundary rates (each stage's sides' rates times its weight, 1 or ½). ``work``:
    the arrays of :func:`empty_work`. Returns the cells computed first order, over the stages.
    """
    w, wc, sx, sy, xs, ys, flag, fx, fy, rates, first, second = work
    if not have_u_n:
        conservative_from_y_into(y_n, gas_r, gamma, u_n)
    lam_x, lam_y = dt / dx, dt / dy
    step_rates[:] = 0.0
    weight = 1.0 if hancock else 0.5
    count = 0
    for stage in range(1 if hancock else 2):
        u_in = u_n if stage == 0 else first
        out = (u_target if hancock else first) if stage == 0 else second
        count += muscl_stage_into(u_in, lam_x, lam_y, hancock, nx, ny, dx, dy, gamma, bc, ext,
                                  walled, kind, rounds, w, wc, sx, sy, xs, ys, flag, fx, fy, out,
                                  rates)
        for s in range(4):
            for k in range(4):
                step_rates[s, k] += weight * rates[s, k]
    if not hancock:
        for c in range(u_n.shape[0]):
            for k in range(4):
                u_target[c, k] = (u_n[c, k] + second[c, k]) * 0.5
    y_from_conservative_into(u_target, gas_r, gamma, y_target)
    return count


def empty_work(n: int, nx: int, ny: int) -> tuple:
    """Every array one explicit step needs, allocated once: (w, wc, sx, sy, xs, ys, flag, fx,
    fy, rates) of :func:`muscl_stage_into` and SSP-RK2's two stage results (first, second).
    Slopes and fluxes start at zero: a walled direction's stay so (its kernels skip them)."""
    return (np.empty((4, n)), np.empty((4, n)), np.zeros((4, n)), np.zeros((4, n)),
            np.empty((2, 4, n)), np.empty((2, 4, n)), np.zeros(n, dtype=np.int8),
            np.zeros((4, (nx + 1) * ny)), np.zeros((4, nx * (ny + 1))), np.empty((4, 4)),
            np.empty((n, 4)), np.empty((n, 4)))
