"""Plain-numpy twins of :mod:`.kernels` (same names, same arguments, same results).

Written independently of the numba code and vectorised over cells and faces: ghost cells by
padding the (ny, nx) grid, the HLLC star states by Toro's formulas in array form (eq. 10.39),
the secant mass by difference quotients along the path (a division by each leg's step, which
the kernel avoids), and the interpolation weights by ``numpy.clip`` and ``numpy.floor``.
"""

from __future__ import annotations

import numpy as np

from .kernels import (
    BC_FARFIELD,
    BC_INFLOW,
    BC_OUTFLOW,
    BC_SLIP,
    LIM_MINMOD,
    LIM_SUPERBEE,
    LIM_VAN_LEER,
)


def primitive_into(u, gamma, w):
    # W (4, n), one row per variable, from U (n, 4)
    rho = u[:, 0]
    vel = u[:, 1:3] / rho[:, None]
    w[0] = rho
    w[1:3] = vel.T
    w[3] = (gamma - 1.0) * (u[:, 3] - 0.5 * rho * np.sum(vel**2, axis=1))


def conservative_from_y_into(y, gas_r, gamma, out):
    rho = y[:, 0] / (gas_r * y[:, 3])
    out[:, 0] = rho
    out[:, 1:3] = rho[:, None] * y[:, 1:3]
    out[:, 3] = y[:, 0] / (gamma - 1.0) + 0.5 * rho * np.sum(y[:, 1:3] ** 2, axis=1)


def y_from_conservative_into(u, gas_r, gamma, out):
    w = np.empty(u.shape[::-1])
    primitive_into(u, gamma, w)
    out[:, 0] = w[3]
    out[:, 1:3] = w[1:3].T
    out[:, 3] = w[3] / (w[0] * gas_r)


def _limit(a, b, kind):
    same = a * b > 0
    with np.errstate(divide="ignore", invalid="ignore"):
        if kind == LIM_MINMOD:
            s = np.where(np.abs(a) < np.abs(b), a, b)
        elif kind == LIM_VAN_LEER:
            s = 2 * a * b / (a + b)
        elif kind == LIM_SUPERBEE:
            s = np.sign(a) * np.maximum(np.minimum(2 * np.abs(a), np.abs(b)),
                                        np.minimum(np.abs(a), 2 * np.abs(b)))
        else:
            s = np.sign(a) * np.minimum(np.minimum(2 * np.abs(a), 2 * np.abs(b)),
                                        0.5 * np.abs(a + b))
    return np.where(same, s, 0.0)


def _padded(w, nx, ny, bc):
    """W on the (ny + 2, nx + 2) grid with one ghost layer (mirror beyond slip sides)."""
    g = np.pad(w.reshape(ny, nx, 4), ((1, 1), (1, 1), (0, 0)), mode="edge")
    for side, (sl, comp) in enumerate((((slice(None), 0), 1), ((slice(None), -1), 1),
                                       ((0, slice(None)), 2), ((-1, slice(None)), 2))):
        if bc[side] == BC_SLIP:
            g[sl + (comp,)] *= -1.0
    return g


def limited_slopes_into(w, nx, ny, bc, kind, walled, sx, sy):
    # ``walled`` unused: every slope of a walled direction comes out zero here from its mirror
    # ghosts, which the kernel takes for granted (test_twins checks the two agree)
    # W and the slopes (4, n): worked on as (n, 4) through their transposes
    g = _padded(w.T, nx, ny, bc)
    c = g[1:-1, 1:-1]
    sx.T[...] = _limit(c - g[1:-1, :-2], g[1:-1, 2:] - c, kind).reshape(-1, 4)
    sy.T[...] = _limit(c - g[:-2, 1:-1], g[2:, 1:-1] - c, kind).reshape(-1, 4)


def hllc_flux(rl, unl, utl, pl, rr, unr, utr, pr, gamma):
    """Vectorised twin of :func:`.kernels.hllc_flux`: arrays in, a (m, 4) array out."""
    rl, unl, utl, pl, rr, unr, utr, pr = np.broadcast_arrays(
        *(np.atleast_1d(np.asarray(a, float)) for a in (rl, unl, utl, pl, rr, unr, utr, pr)))
    g1 = gamma - 1.0
    cl, cr = np.sqrt(gamma * pl / rl), np.sqrt(gamma * pr / rr)
    el = pl / g1 + 0.5 * rl * (unl**2 + utl**2)
    er = pr / g1 + 0.5 * rr * (unr**2 + utr**2)
    wl, wr = np.sqrt(rl), np.sqrt(rr)
    un_m = (wl * unl + wr * unr) / (wl + wr)
    ut_m = (wl * utl + wr * utr) / (wl + wr)
    h_m = (wl * (el + pl) / rl + wr * (er + pr) / rr) / (wl + wr)
    c_m = np.sqrt(np.maximum(g1 * (h_m - 0.5 * (un_m**2 + ut_m**2)), 0.0))
    sl = np.minimum(unl - cl, un_m - c_m)
    sr = np.maximum(unr + cr, un_m + c_m)
    ss = ((pr - pl + rl * unl * (sl - unl) - rr * unr * (sr - unr))
          / (rl * (sl - unl) - rr * (sr - unr)))

    def physical(r, un, ut, p, e):
        return np.stack([r * un, r * un**2 + p, r * un * ut, un * (e + p)], axis=1)

    def star(r, un, ut, p, e, s):
        u = np.stack([r, r * un, r * ut, e], axis=1)
        k = r * (s - un) / (s - ss)
        u_star = np.stack([k, k * ss, k * ut,
                           k * (e / r + (ss - un) * (ss + p / (r * (s - un))))], axis=1)
        return physical(r, un, ut, p, e) + s[:, None] * (u_star - u)

    with np.errstate(all="ignore"):
        left, right = physical(rl, unl, utl, pl, el), physical(rr, unr, utr, pr, er)
        star_l, star_r = star(rl, unl, utl, pl, el, sl), star(rr, unr, utr, pr, er, sr)
    out = np.where((ss >= 0)[:, None], star_l, star_r)
    out = np.where((sl >= 0)[:, None], left, out)
    return np.where((sr <= 0)[:, None], right, out)


def _side_flux(kind, ext_state, inner, interior_right, gamma, normal):
    """Flux (m, 4) in (mass, x-mom, y-mom, energy) through boundary faces with interior
    states ``inner`` (m, 4) of W; ``normal`` 1 for x-faces, 2 for y-faces."""
    t = 3 - normal
    if kind == BC_SLIP:
        ghost = inner.copy()
        ghost[:, normal] *= -1.0
    elif kind == BC_OUTFLOW:
        ghost = inner
    else:
        assert kind in (BC_FARFIELD, BC_INFLOW)
        ghost = np.tile(ext_state, (inner.shape[0], 1))
    a, b = (ghost, inner) if interior_right else (inner, ghost)
    f = hllc_flux(a[:, 0], a[:, normal], a[:, t], a[:, 3], b[:, 0], b[:, normal], b[:, t],
                  b[:, 3], gamma)
    out = np.empty_like(f)
    out[:, 0], out[:, normal], out[:, t], out[:, 3] = f[:, 0], f[:, 1], f[:, 2], f[:, 3]
    if kind == BC_SLIP:
        out[:, [0, t, 3]] = 0.0
    return out


def hancock_predict_into(w, sx, sy, lam_x, lam_y, gamma, wc, first_order):
    # W, the slopes and W_c (4, n): worked on as (n, 4) through their transposes
    w, sx, sy, wc = w.T, sx.T, sy.T, wc.T
    r, u, v, p = w.T
    ax = np.stack([u * sx[:, 0] + r * sx[:, 1], u * sx[:, 1] + sx[:, 3] / r, u * sx[:, 2],
                   u * sx[:, 3] + gamma * p * sx[:, 1]], axis=1)
    ay = np.stack([v * sy[:, 0] + r * sy[:, 2], v * sy[:, 1], v * sy[:, 2] + sy[:, 3] / r,
                   v * sy[:, 3] + gamma * p * sy[:, 2]], axis=1)
    wc[...] = w - 0.5 * lam_x * ax - 0.5 * lam_y * ay
    faces = np.stack([wc + sgn * s for s in (sx, sy) for sgn in (-0.5, 0.5)])
    with np.errstate(invalid="ignore"):
        good = np.all((faces[..., 0] > 0) & (faces[..., 3] > 0) & np.isfinite(faces[..., 0])
                      & np.isfinite(faces[..., 3]), axis=0)
    new = ~good & (first_order == 0)
    first_order[new] = 1
    return int(new.sum())


def face_states_into(wc, sx, sy, walled, xs, ys):
    for k, (s, out) in enumerate(((sx, xs), (sy, ys))):
        if not walled[k]:
            out[0] = wc - 0.5 * s
            out[1] = wc + 0.5 * s


def face_fluxes_into(w, sx, sy, xs, ys, first_order, nx, ny, gamma, bc, ext, walled, fx, fy):
    grid = w.T.reshape(ny, nx, 4)           # W (4, n)
    flag = first_order.reshape(ny, nx) != 0
    for normal, states, out in ((1, xs, fx), (2, ys, fy)):
        if walled[normal - 1]:
            out[...] = 0.0
            continue
        # states at a cell's low and high faces, (ny, nx, 4)
        low, high = (st.T.reshape(ny, nx, 4) for st in states)
        if normal == 2:                      # work along axis 1 in both cases
            g, fl = grid.transpose(1, 0, 2), flag.T
            low, high = low.transpose(1, 0, 2), high.transpose(1, 0, 2)
        else:
            g, fl = grid, flag
        # per interior face: first order if either cell is flagged
        first = fl[:, :-1] | fl[:, 1:]
        left = np.where(first[..., None], g[:, :-1], high[:, :-1])
        right = np.where(first[..., None], g[:, 1:], low[:, 1:])
        m = g.shape[0]
        t = 3 - normal
        inner = hllc_flux(left[..., 0].ravel(), left[..., normal].ravel(), left[..., t].ravel(),
                          left[..., 3].ravel(), right[..., 0].ravel(), right[..., normal].ravel(),
                          right[..., t].ravel(), right[..., 3].ravel(), gamma)
        faces = np.empty((m, g.shape[1] + 1, 4))
        faces[:, 1:-1, 0] = inner[:, 0].reshape(m, -1)
        faces[:, 1:-1, normal] = inner[:, 1].reshape(m, -1)
        faces[:, 1:-1, t] = inner[:, 2].reshape(m, -1)
        faces[:, 1:-1, 3] = inner[:, 3].reshape(m, -1)
        lo_side, hi_side = (0, 1) if normal == 1 else (2, 3)
        lo_state = np.where(fl[:, :1, None], g[:, :1], low[:, :1])[:, 0]
        hi_state = np.where(fl[:, -1:, None], g[:, -1:], high[:, -1:])[:, 0]
        faces[:, 0] = _side_flux(bc[lo_side], ext[lo_side], lo_state, True, gamma, normal)
        faces[:, -1] = _side_flux(bc[hi_side], ext[hi_side], hi_state, False, gamma, normal)
        if normal == 2:
            faces = faces.transpose(1, 0, 2)
        out[...] = faces.reshape(-1, 4).T


def flux_update_into(u, fx, fy, nx, ny, lam_x, lam_y, walled, out):
    # ``walled`` unused: a walled direction's zero fluxes add nothing here
    gx = fx.T.reshape(ny, nx + 1, 4)
    gy = fy.T.reshape(ny + 1, nx, 4)
    div = lam_x * (gx[:, 1:] - gx[:, :-1]) + lam_y * (gy[1:] - gy[:-1])
    out[...] = u - div.reshape(-1, 4)


def flag_bad_cells(u, gamma, first_order):
    with np.errstate(all="ignore"):
        rho_e = u[:, 3] - 0.5 * (u[:, 1] ** 2 + u[:, 2] ** 2) / u[:, 0]
    good = (u[:, 0] > 0) & (rho_e > 0) & np.isfinite(rho_e)
    new = ~good & (first_order == 0)
    first_order[new] = 1
    return int(new.sum())


def side_rates_into(fx, fy, nx, ny, dx, dy, walled, out):
    # ``walled`` unused: a walled direction's zero fluxes sum to zero here
    gx = fx.T.reshape(ny, nx + 1, 4)
    gy = fy.T.reshape(ny + 1, nx, 4)
    out[0] = gx[:, 0].sum(axis=0) * dy
    out[1] = -gx[:, -1].sum(axis=0) * dy
    out[2] = gy[0].sum(axis=0) * dx
    out[3] = -gy[-1].sum(axis=0) * dx


def secant_mass_into(ya, yb, gas_r, gamma, volume, out):
    def cons(y):
        u = np.empty_like(y)
        conservative_from_y_into(y, gas_r, gamma, u)
        return u

    path = [ya.copy()]
    for k in (0, 1, 2, 3):                    # p, then u, then v, then T
        nxt = path[-1].copy()
        nxt[:, k] = yb[:, k]
        path.append(nxt)
    for k in range(4):
        step = yb[:, k] - ya[:, k]
        out[:, :, k] = volume * (cons(path[k + 1]) - cons(path[k])) / step[:, None]


def max_signal_rate(y, gas_r, gamma, inv_dx, inv_dy):
    if not np.all((y[:, 0] > 0) & (y[:, 3] > 0) & np.isfinite(y).all(axis=1)):
        return np.nan
    c = np.sqrt(gamma * gas_r * y[:, 3])
    return float(np.max((np.abs(y[:, 1]) + c) * inv_dx + (np.abs(y[:, 2]) + c) * inv_dy))


def _cons(y, gas_r, gamma):
    u = np.empty_like(y)
    conservative_from_y_into(y, gas_r, gamma, u)
    return u


def explicit_residual_into(y, y_target, u_target, source, scale, c_source, gas_r, gamma, volume,
                           res, mass):
    res[...] = scale * (_cons(y, gas_r, gamma) - u_target) + c_source * source
    secant_mass_into(y, y_target, gas_r, gamma, volume, mass)


def source_rate_from_u(u, u_target, scale, gamma_a, source):
    impulse = scale * (u - u_target)
    source[...] = (impulse - (1.0 - gamma_a) * source) / gamma_a


def source_rate_update(y, u_target, scale, gamma_a, gas_r, gamma, source, u):
    u[...] = _cons(y, gas_r, gamma)
    source_rate_from_u(u, u_target, scale, gamma_a, source)


def side_rates_commit(step_rates, gamma_a, alpha_m, side_rate, reported):
    new = (step_rates - (1.0 - gamma_a) * side_rate) / gamma_a
    reported[...] = alpha_m * new + (1.0 - alpha_m) * side_rate
    side_rate[...] = new


def totals_into(y, gas_r, gamma, volume, out):
    u = _cons(y, gas_r, gamma)
    out[:4] = volume * u.sum(axis=0)
    out[4] = volume * np.sum(u[:, 0] * np.hypot(y[:, 1], y[:, 2]))


def dual_basis_into(points, lower, upper, dx, dy, nx, ny, idx, val, grad, inside):
    pts = np.asarray(points, float)
    inside[...] = np.all((pts >= lower) & (pts <= upper), axis=1)
    parts = []
    for k, (h, n) in enumerate(((dx, nx), (dy, ny))):
        s = (pts[:, k] - lower[k]) / h - 0.5
        if n == 1:
            parts.append((np.zeros(len(s), int), np.zeros(len(s)), np.zeros(len(s))))
            continue
        sc = np.clip(s, 0.0, n - 1)
        i0 = np.minimum(np.floor(sc).astype(int), n - 2)
        dt = np.where((s > 0) & (s < n - 1), 1.0 / h, 0.0)
        parts.append((i0, sc - i0, dt))
    (i0, tx, gx), (j0, ty, gy) = parts
    i1, j1 = np.minimum(i0 + 1, nx - 1), np.minimum(j0 + 1, ny - 1)
    idx[...] = np.stack([i0 + nx * j0, i1 + nx * j0, i0 + nx * j1, i1 + nx * j1], axis=1)
    val[...] = np.stack([(1 - tx) * (1 - ty), tx * (1 - ty), (1 - tx) * ty, tx * ty], axis=1)
    grad[..., 0] = np.stack([-(1 - ty), 1 - ty, -ty, ty], axis=1) * gx[:, None]
    grad[..., 1] = np.stack([-(1 - tx), -tx, 1 - tx, tx], axis=1) * gy[:, None]
    out = ~inside
    idx[out], val[out], grad[out] = 0, 0.0, 0.0


def first_bad_cell(y):
    bad = np.stack([~np.isfinite(y).all(axis=1), y[:, 0] <= 0, y[:, 3] <= 0], axis=1)
    rows = np.flatnonzero(bad.any(axis=1))
    if rows.size == 0:
        return -1, 0
    c = int(rows[0])
    return c, int(np.argmax(bad[c])) + 1


def state_summary_into(y, gas_r, gamma, volume, inv_dx, inv_dy, u, totals, rate, bad):
    u[...] = _cons(y, gas_r, gamma)
    totals_into(y, gas_r, gamma, volume, totals)
    with np.errstate(invalid="ignore"):
        rate[0] = max_signal_rate(y, gas_r, gamma, inv_dx, inv_dy)
    bad[:] = first_bad_cell(y)


def same_values(a, b):
    return bool(np.all(a == b))


def muscl_stage_into(u_in, lam_x, lam_y, hancock, nx, ny, dx, dy, gamma, bc, ext, walled, kind,
                     rounds, w, wc, sx, sy, xs, ys, flag, fx, fy, out, rates):
    primitive_into(u_in, gamma, w)
    limited_slopes_into(w, nx, ny, bc, kind, walled, sx, sy)
    flag[:] = 0
    if hancock:
        hancock_predict_into(w, sx, sy, lam_x, lam_y, gamma, wc, flag)
    face_states_into(wc if hancock else w, sx, sy, walled, xs, ys)
    for _ in range(rounds):
        face_fluxes_into(w, sx, sy, xs, ys, flag, nx, ny, gamma, bc, ext, walled, fx, fy)
        flux_update_into(u_in, fx, fy, nx, ny, lam_x, lam_y, walled, out)
        if flag_bad_cells(out, gamma, flag) == 0:
            break
    side_rates_into(fx, fy, nx, ny, dx, dy, walled, rates)
    return int(flag.sum())


def explicit_target_into(y_n, dt, hancock, nx, ny, dx, dy, gas_r, gamma, bc, ext, walled, kind,
                         rounds, work, have_u_n, u_n, u_target, y_target, step_rates):
    w, wc, sx, sy, xs, ys, flag, fx, fy, rates, first, second = work
    if not have_u_n:
        conservative_from_y_into(y_n, gas_r, gamma, u_n)
    step_rates[...] = 0.0
    args = (dt / dx, dt / dy, hancock, nx, ny, dx, dy, gamma, bc, ext, walled, kind, rounds,
            w, wc, sx, sy, xs, ys, flag, fx, fy)
    if hancock:
        count = muscl_stage_into(u_n, *args, u_target, rates)
        step_rates += rates
    else:
        count = 0
        for u_in, out in ((u_n, first), (first, second)):
            count += muscl_stage_into(u_in, *args, out, rates)
            step_rates += 0.5 * rates
        u_target[...] = 0.5 * (u_n + second)
    y_from_conservative_into(u_target, gas_r, gamma, y_target)
    return count
