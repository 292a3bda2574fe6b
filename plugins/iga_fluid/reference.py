"""Plain-numpy twins of :mod:`.kernels` (same names, same arguments, same results).

They are written independently of the numba code, vectorised over points where that is natural,
and used by the tests on small inputs: the B-spline values come from the full Cox–de Boor
recursion over every basis function (not the triangular table), the inverse square root of the
SUPG matrix by the Schur method of ``scipy.linalg.sqrtm`` (not Denman–Beavers), 4×4 inverses from
``numpy.linalg.inv``, and assembly from ``numpy.add.at``.
"""

from __future__ import annotations

import numpy as np

from .kernels import (
    C_SOUND,
    DC_NONE,
    DC_YZB,
    E_INT,
    RHO,
    RHO_P,
    RHO_T,
    RHOE_P,
    RHOE_T,
    TAU_DIRECT,
    TAU_NONE,
)

# ----------------------------------------------------------------------------------------------
# B-spline basis
# ----------------------------------------------------------------------------------------------

def find_span(knots, p, n_basis, x):
    """Twin of :func:`.kernels.find_span` (``numpy.searchsorted``)."""
    if x >= knots[n_basis]:
        return n_basis - 1
    s = int(np.searchsorted(knots, x, side="right")) - 1
    return min(max(s, p), n_basis - 1)


def all_basis(knots, p, x):
    """Every B-spline of degree p and its derivative at points x (m,): (m, n_basis) each.

    Full Cox–de Boor recursion N_{i,k} = ω_{i,k} N_{i,k−1} + (1 − ω_{i+1,k}) N_{i+1,k−1}
    with 0/0 = 0; the right end x = knots[-1] belongs to the last non-empty span.
    """
    knots = np.asarray(knots, float)
    x = np.atleast_1d(np.asarray(x, float))
    n_basis = len(knots) - p - 1
    nk = len(knots) - 1
    nval = np.zeros((x.size, nk))
    for i in range(nk):
        if knots[i] < knots[i + 1]:
            nval[:, i] = (knots[i] <= x) & (x < knots[i + 1])
    last = np.max(np.nonzero(knots[:-1] < knots[1:])[0])
    nval[x >= knots[-1], :] = 0.0
    nval[x >= knots[-1], last] = 1.0

    def ratio(num, den):
        out = np.zeros_like(num)
        np.divide(num, den, out=out, where=den != 0)
        return out

    lower = nval
    for k in range(1, p + 1):
        nfun = nk - k
        cur = np.zeros((x.size, nfun))
        for i in range(nfun):
            left = ratio(x - knots[i], np.full_like(x, knots[i + k] - knots[i])) * lower[:, i]
            right = ratio(knots[i + k + 1] - x, np.full_like(x, knots[i + k + 1] - knots[i + 1])) \
                * lower[:, i + 1]
            cur[:, i] = left + right
        if k == p:
            deriv = np.zeros((x.size, nfun))
            for i in range(nfun):
                d1 = knots[i + k] - knots[i]
                d2 = knots[i + k + 1] - knots[i + 1]
                if d1 > 0:
                    deriv[:, i] += k / d1 * lower[:, i]
                if d2 > 0:
                    deriv[:, i] -= k / d2 * lower[:, i + 1]
        lower = cur
    if p == 0:
        deriv = np.zeros_like(lower)
    return lower[:, :n_basis], deriv[:, :n_basis]


def basis_d1_into(knots, p, span, x, out_n, out_dn, work=None):
    """Twin of :func:`.kernels.basis_d1_into` (from :func:`all_basis`)."""
    vals, ders = all_basis(knots, p, np.array([x]))
    out_n[:] = vals[0, span - p:span + 1]
    out_dn[:] = ders[0, span - p:span + 1]


def basis_2d_at_points_into(knots_x, knots_y, p, nbx, nby, weights, rational, points, want_grad,
                            out_idx, out_val, out_grad, out_inside):
    """Twin of :func:`.kernels.basis_2d_at_points_into`."""
    pts = np.asarray(points, float)
    inside = ((pts[:, 0] >= knots_x[0]) & (pts[:, 0] <= knots_x[-1])
              & (pts[:, 1] >= knots_y[0]) & (pts[:, 1] <= knots_y[-1]))
    out_inside[:] = inside
    out_idx[:] = 0
    out_val[:] = 0.0
    if want_grad:
        out_grad[:] = 0.0
    n1 = p + 1
    for k in np.nonzero(inside)[0]:
        x, y = pts[k]
        sx = find_span(knots_x, p, nbx, x)
        sy = find_span(knots_y, p, nby, y)
        vx, dx = all_basis(knots_x, p, np.array([x]))
        vy, dy = all_basis(knots_y, p, np.array([y]))
        ix = np.arange(sx - p, sx + 1)
        iy = np.arange(sy - p, sy + 1)
        idx = (ix[None, :] + nbx * iy[:, None]).ravel()
        val = (vx[0, ix][None, :] * vy[0, iy][:, None]).ravel()
        gx = (dx[0, ix][None, :] * vy[0, iy][:, None]).ravel()
        gy = (vx[0, ix][None, :] * dy[0, iy][:, None]).ravel()
        if rational:
            w = np.asarray(weights)[idx]
            wsum = np.sum(val * w)
            r = val * w / wsum
            rgx = (gx * w - r * np.sum(gx * w)) / wsum
            rgy = (gy * w - r * np.sum(gy * w)) / wsum
            val, gx, gy = r, rgx, rgy
        out_idx[k, :n1 * n1] = idx
        out_val[k] = val
        if want_grad:
            out_grad[k, :, 0] = gx
            out_grad[k, :, 1] = gy


def interpolate_points_into(field, idx, val, out):
    """Twin of :func:`.kernels.interpolate_points_into`."""
    out[:] = np.einsum("ma,mak->mk", val, field[idx])


def interpolate_qp_into(field, elem_ctrl, elem_tab, tab_N, out):
    """Twin of :func:`.kernels.interpolate_qp_into`."""
    vals = np.einsum("eqa,eak->eqk", tab_N[elem_tab], field[elem_ctrl])
    out[:] = vals.reshape(-1, field.shape[1])


# ----------------------------------------------------------------------------------------------
# gas
# ----------------------------------------------------------------------------------------------

def ideal_gas_thermo_into(p, T, gas_r, cv, gamma, out):
    """Twin of :func:`.kernels.ideal_gas_thermo_into`."""
    rho = p / (gas_r * T)
    out[:, RHO] = rho
    out[:, E_INT] = cv * T
    out[:, RHO_P] = 1.0 / (gas_r * T)
    out[:, RHO_T] = -rho / T
    out[:, RHOE_P] = cv / gas_r
    out[:, RHOE_T] = 0.0
    out[:, C_SOUND] = np.sqrt(np.maximum(gamma * gas_r * T, 0.0))


# ----------------------------------------------------------------------------------------------
# matrices
# ----------------------------------------------------------------------------------------------

def euler_matrices(y, th):
    """A0, A1, A2 stacked over points: y (m, 4), th (m, 7) -> three (m, 4, 4) arrays."""
    y = np.atleast_2d(y)
    th = np.atleast_2d(th)
    p, u1, u2 = y[:, 0], y[:, 1], y[:, 2]
    rho, rp, rt = th[:, RHO], th[:, RHO_P], th[:, RHO_T]
    etot = th[:, E_INT] + 0.5 * (u1 ** 2 + u2 ** 2)
    m = y.shape[0]
    kin = 0.5 * (u1 ** 2 + u2 ** 2)
    drho = np.stack([rp, 0 * rp, 0 * rp, rt], axis=1)                    # ∂ρ/∂Y
    drhoe = np.stack([th[:, RHOE_P], 0 * rp, 0 * rp, th[:, RHOE_T]], axis=1)  # ∂(ρe)/∂Y
    a0 = np.zeros((m, 4, 4))
    a0[:, 0] = drho
    a0[:, 1] = u1[:, None] * drho
    a0[:, 1, 1] += rho
    a0[:, 2] = u2[:, None] * drho
    a0[:, 2, 2] += rho
    a0[:, 3] = drhoe + kin[:, None] * drho
    a0[:, 3, 1] += rho * u1
    a0[:, 3, 2] += rho * u2
    ucons = np.stack([rho, rho * u1, rho * u2, rho * etot], axis=1)
    out = [a0]
    for i, ui in enumerate((u1, u2)):
        ai = ui[:, None, None] * a0
        ai[:, :, 1 + i] += ucons                                   # ∂u_i/∂Y = e_{1+i}
        ai[:, 1 + i, 0] += 1.0                                     # pressure in momentum
        ai[:, 3, 0] += ui                                          # ∂(p u_i)/∂p
        ai[:, 3, 1 + i] += p                                       # ∂(p u_i)/∂u_i
        out.append(ai)
    return tuple(out)


def euler_matrices_into(y, th, a0, a1, a2):
    """Twin of :func:`.kernels.euler_matrices_into` (one point)."""
    m0, m1, m2 = euler_matrices(np.asarray(y)[None], np.asarray(th)[None])
    a0[:], a1[:], a2[:] = m0[0], m1[0], m2[0]


def inv4_into(a, out, work=None):
    """Twin of :func:`.kernels.inv4_into`."""
    out[:] = np.linalg.inv(a)
    return True


def matmul4_into(a, b, out):
    """Twin of :func:`.kernels.matmul4_into`."""
    out[:] = a @ b


def inv_sqrt(m):
    """M^(−1/2) for stacked (…, 4, 4) matrices with real positive eigenvalues.

    Inverse of the principal square root by the Schur method (``scipy.linalg.sqrtm``), which
    stays accurate when eigenvalues coincide (an eigendecomposition does not), after a
    diagonal balancing B = T⁻¹ M T (``scipy.linalg.matrix_balance``): rows and columns of the
    SUPG matrix carry different units, and unbalanced it loses ~7 digits.
    """
    import scipy.linalg

    m = np.asarray(m, float)
    flat = m.reshape(-1, 4, 4)
    out = np.empty_like(flat)
    for i, mi in enumerate(flat):
        bal, tr = scipy.linalg.matrix_balance(mi, permute=False)
        out[i] = tr @ np.linalg.inv(np.real(scipy.linalg.sqrtm(bal))) @ np.linalg.inv(tr)
    return out.reshape(m.shape)


def inv_sqrt_db_into(m, iters, out, *work):
    """Twin of :func:`.kernels.inv_sqrt_db_into` (Schur square root, not an iteration)."""
    out[:] = inv_sqrt(m)


def a0_solve_into(y, th, r, out):
    """Twin of :func:`.tau_kernels.a0_solve_into` (a dense solve with the full A0)."""
    a0 = euler_matrices(np.asarray(y)[None], np.asarray(th)[None])[0][0]
    out[:] = np.linalg.solve(a0, r)


def sym3_inv_sqrt_apply_into(s, t, out):
    """Twin of :func:`.tau_kernels.sym3_inv_sqrt_apply_into` (symmetric eigendecomposition)."""
    sym = np.triu(s) + np.triu(s, 1).T
    lam, vec = np.linalg.eigh(sym)
    out[:] = vec @ ((vec.T @ t) / np.sqrt(lam))


def euler_tau_apply_into(y, th, g0, g1, four_over_dt2, z, out):
    """Twin of :func:`.tau_kernels.euler_tau_apply_into`: M_Y from B_i = A0⁻¹A_i, Schur root."""
    a0, a1, a2 = (m[0] for m in euler_matrices(np.asarray(y)[None], np.asarray(th)[None]))
    b1 = np.linalg.solve(a0, a1)
    b2 = np.linalg.solve(a0, a2)
    m = g0 * b1 @ b1 + g1 * b2 @ b2 + four_over_dt2 * np.eye(4)
    out[:] = inv_sqrt(m) @ z


def viscous_matrices(u1, u2, mu, kappa):
    """K_ij (m, 2, 2, 4, 4) such that Σ_j K_ij Y_,j is the viscous/heat flux F_i^diff."""
    u1 = np.atleast_1d(u1)
    u2 = np.atleast_1d(u2)
    lam = -2.0 * mu / 3.0
    chi = lam + 2.0 * mu
    k = np.zeros((u1.size, 2, 2, 4, 4))
    k[:, 0, 0, 1, 1] = chi
    k[:, 0, 0, 2, 2] = mu
    k[:, 0, 0, 3, 1] = chi * u1
    k[:, 0, 0, 3, 2] = mu * u2
    k[:, 0, 0, 3, 3] = kappa
    k[:, 0, 1, 1, 2] = lam
    k[:, 0, 1, 2, 1] = mu
    k[:, 0, 1, 3, 1] = mu * u2
    k[:, 0, 1, 3, 2] = lam * u1
    k[:, 1, 0, 1, 2] = mu
    k[:, 1, 0, 2, 1] = lam
    k[:, 1, 0, 3, 1] = lam * u2
    k[:, 1, 0, 3, 2] = mu * u1
    k[:, 1, 1, 1, 1] = mu
    k[:, 1, 1, 2, 2] = chi
    k[:, 1, 1, 3, 1] = mu * u1
    k[:, 1, 1, 3, 2] = chi * u2
    k[:, 1, 1, 3, 3] = kappa
    return k


def viscous_matrices_into(u1, u2, mu, kappa, kmat):
    """Twin of :func:`.kernels.viscous_matrices_into`."""
    kmat[:] = viscous_matrices(u1, u2, mu, kappa)[0]


# ----------------------------------------------------------------------------------------------
# residual
# ----------------------------------------------------------------------------------------------

def viscous_flux_into(gy, u1, u2, mu, kappa, fd):
    """Twin of :func:`.kernels.viscous_flux_into`: Σ_j K_ij Y_,j with the matrices K_ij."""
    kmat = viscous_matrices(u1, u2, mu, kappa)[0]
    fd[:] = np.einsum("ijrk,kj->ir", kmat, gy)


def _galerkin_parts(y, yd, gy, th, mu, kappa):
    a0, a1, a2 = euler_matrices(y, th)
    res = (np.einsum("mrk,mk->mr", a0, yd) + np.einsum("mrk,mk->mr", a1, gy[:, :, 0])
           + np.einsum("mrk,mk->mr", a2, gy[:, :, 1]))
    fd = np.zeros((y.shape[0], 2, 4))
    if mu != 0.0 or kappa != 0.0:
        kmat = viscous_matrices(y[:, 1], y[:, 2], mu, kappa)
        fd = np.einsum("mijrk,mkj->mir", kmat, gy)
    return a0, a1, a2, res, fd


def fluid_residual_into(ystate, ydot, tables, thermo_q, yref, opt, inertia_q, dc_weight,
                        supg_weight, out_r, out_m, out_nu):
    """Twin of :func:`.kernels.fluid_residual_into`, vectorised over all quadrature points."""
    elem_ctrl, elem_tab, tab_N, tab_dN, tab_w, tab_G = tables
    mu, kappa, dt = opt.mu, opt.kappa, opt.dt
    tau_kind, dc_kind = opt.tau_kind, opt.dc_kind
    cap_kind, cap_factor = opt.cap_kind, opt.cap_factor
    use_inertia = opt.use_inertia
    nel, nloc = elem_ctrl.shape
    nq = tab_N.shape[1]
    nv = tab_N[elem_tab].reshape(nel * nq, nloc)
    dn = tab_dN[elem_tab].reshape(nel * nq, nloc, 2)
    w = tab_w[elem_tab].reshape(nel * nq)
    g = np.repeat(tab_G[elem_tab], nq, axis=0)
    ctrl = np.repeat(elem_ctrl, nq, axis=0)                     # (P, nloc)
    yl = ystate[ctrl]
    y = np.einsum("ma,mak->mk", nv, yl)
    yd = np.einsum("ma,mak->mk", nv, ydot[ctrl])
    gy = np.einsum("mai,mak->mki", dn, yl)                      # (P, 4, 2)
    a0, a1, a2, res, fd = _galerkin_parts(y, yd, gy, thermo_q, mu, kappa)
    if use_inertia:
        res = res - np.einsum("mrk,mk->mr", a0, yd) + inertia_q
    contrib = (w[:, None, None] * nv[:, :, None]) * res[:, None, :]
    contrib += w[:, None, None] * np.einsum("mai,mir->mar", dn, fd)
    mass = (w[:, None, None, None] * nv[:, :, None, None]) * a0[:, None, :, :]
    u1, u2, c = y[:, 1], y[:, 2], thermo_q[:, C_SOUND]
    if tau_kind != TAU_NONE:
        res_supg = res * supg_weight
        a0inv = np.linalg.inv(a0)
        if tau_kind == TAU_DIRECT:
            au1 = a1 @ a0inv
            au2 = a2 @ a0inv
            mt = g[:, 0, None, None] * (au1 @ au1) + g[:, 1, None, None] * (au2 @ au2)
            mt += (4.0 / dt ** 2) * np.eye(4)
            if mu != 0.0 or kappa != 0.0:
                kmat = viscous_matrices(u1, u2, mu, kappa)
                for i in range(2):
                    for k in range(2):
                        ku = kmat[:, i, k] @ a0inv
                        mt += 3.0 * (g[:, i] * g[:, k])[:, None, None] * (ku @ ku)
            tv = np.einsum("mrk,mk->mr", inv_sqrt(mt), res_supg)
        else:
            sp = np.sqrt(g[:, 0] * u1 ** 2 + g[:, 1] * u2 ** 2) + c * np.sqrt(g.max(axis=1))
            tau_s = 1.0 / np.sqrt(4.0 / dt ** 2 + sp ** 2)
            tv = tau_s[:, None] * res_supg
        v = np.einsum("mrk,mk->mr", a0inv, tv)
        s1 = np.einsum("mrk,mk->mr", a1, v)
        s2 = np.einsum("mrk,mk->mr", a2, v)
        contrib += w[:, None, None] * (dn[:, :, 0, None] * s1[:, None, :]
                                       + dn[:, :, 1, None] * s2[:, None, :])
    nu = np.zeros((nel * nq, 4))
    if dc_kind != DC_NONE:
        gu = np.einsum("mrk,mki->mri", a0, gy)                  # ∇U (P, 4, 2)
        if cap_kind == 1:
            kcap = cap_factor * np.sqrt(u1 ** 2 / g[:, 0] + u2 ** 2 / g[:, 1]
                                        + c ** 2 * (1 / g[:, 0] + 1 / g[:, 1]))
        elif cap_kind == 2:
            kcap = 4.0 * cap_factor / (dt * (g[:, 0] + g[:, 1]))
        else:
            kcap = np.full(u1.shape, np.inf)
        he = 2.0 / np.sqrt(g.max(axis=1))
        if dc_kind == DC_YZB:
            yr = np.asarray(yref)
            grad_sq = np.sum((gu / yr[None, :, None]) ** 2, axis=(1, 2))
            zn = np.linalg.norm(res / yr, axis=1)
            rho = thermo_q[:, RHO]
            etot = thermo_q[:, E_INT] + 0.5 * (u1 ** 2 + u2 ** 2)
            ucons = np.stack([rho, rho * u1, rho * u2, rho * etot], axis=1)
            un = np.linalg.norm(ucons / yr, axis=1)
            grho = np.linalg.norm(gu[:, 0, :], axis=1)
            ok = (grho * he > 1e-12 * yr[0]) & (grad_sq > 0)
            j = gu[:, 0, :] / np.where(ok, grho, 1.0)[:, None]
            hs = np.sum(np.abs(np.einsum("mai,mi->ma", dn, j)), axis=1)
            hshoc = 2.0 / np.where(ok, hs, 1.0)
            nu1 = zn / np.sqrt(np.where(ok, grad_sq, 1.0)) * (0.5 * hshoc)
            nu2 = zn / un * (0.5 * hshoc) ** 2
            nuv = opt.yzb_scale * 0.5 * (nu1 + nu2)
            nuv = np.minimum(nuv, kcap)
            nu[:] = np.where(ok, nuv, 0.0)[:, None]
        else:
            for rows in ((0,), (1, 2), (3,)):
                rows = list(rows)
                rn = np.linalg.norm(res[:, rows], axis=1)
                gn = np.sqrt(np.sum(g[:, None, :] * gu[:, rows, :] ** 2, axis=(1, 2)))
                ok = gn * he ** 2 > 1e-12 * yref[rows[0]] * 2.0
                nuv = opt.c_dc * rn / np.where(ok, gn, 1.0)
                nuv = np.minimum(nuv, kcap)
                nu[:, rows] = np.where(ok, nuv, 0.0)[:, None]
        nu *= dc_weight
        contrib += w[:, None, None] * nu[:, None, :] * np.einsum("mai,mri->mar", dn, gu)
    out_nu[:] = nu.max(axis=1)
    out_r[:] = 0.0
    out_m[:] = 0.0
    np.add.at(out_r, ctrl.ravel(), contrib.reshape(-1, 4))
    np.add.at(out_m, ctrl.ravel(), mass.reshape(-1, 4, 4))


def point_residual_into(ystate, ydot, idx, val, grad, weights, thermo_p, mu, kappa, free,
                        out_r, out_m):
    """Twin of :func:`.kernels.point_residual_into`."""
    y = np.einsum("ma,mak->mk", val, ystate[idx])
    yd = np.einsum("ma,mak->mk", val, ydot[idx])
    gy = np.einsum("mai,mak->mki", grad, ystate[idx])
    a0, _, _, res, fd = _galerkin_parts(y, yd, gy, thermo_p, mu, kappa)
    w = np.asarray(weights)
    contrib = (w[:, None, None] * val[:, :, None]) * res[:, None, :]
    contrib += w[:, None, None] * np.einsum("mai,mir->mar", grad, fd)
    contrib *= free[idx]
    np.add.at(out_r, idx.ravel(), contrib.reshape(-1, 4))
    mass = (w[:, None, None, None] * val[:, :, None, None]) * a0[:, None]
    np.add.at(out_m, idx.ravel(), mass.reshape(-1, 4, 4))


def farfield_flux_into(ystate, idx, val, normals, weights, thermo_b, yext, eps_frac, iters,
                       free, out_r):
    """Twin of :func:`.kernels.farfield_flux_into` (|B|_ε by the Schur square root)."""
    y = np.einsum("ma,mak->mk", val, ystate[idx])
    a0, a1, a2 = euler_matrices(y, thermo_b)
    an = normals[:, 0, None, None] * a1 + normals[:, 1, None, None] * a2
    b = np.linalg.solve(a0, an)
    eps = eps_frac * thermo_b[:, C_SOUND]
    b2 = b @ b + (eps ** 2)[:, None, None] * np.eye(4)
    babs = b2 @ inv_sqrt(b2)
    v = np.einsum("mrk,mk->mr", 0.5 * (b - babs), np.asarray(yext)[None, :] - y)
    flux = np.einsum("mrk,mk->mr", a0, v)
    contrib = (weights[:, None, None] * val[:, :, None]) * flux[:, None, :] * free[idx]
    np.add.at(out_r, idx.ravel(), contrib.reshape(-1, 4))


def conservative_rate_into(yq, thermo, u_old, udot_old, dt, gamma, alpha, out_u, out_rate):
    """Twin of :func:`.kernels.conservative_rate_into`."""
    rho = thermo[:, RHO]
    u = yq[:, 1:3]
    out_u[:] = np.column_stack([rho, rho * u[:, 0], rho * u[:, 1],
                                rho * (thermo[:, E_INT] + 0.5 * np.sum(u * u, axis=1))])
    new = (out_u - u_old - dt * (1 - gamma) * udot_old) / (gamma * dt)
    out_rate[:] = udot_old + alpha * (new - udot_old)


# ----------------------------------------------------------------------------------------------
# checks and limits
# ----------------------------------------------------------------------------------------------

def max_wave_speed(ystate, thermo):
    """Twin of :func:`.kernels.max_wave_speed`."""
    s = np.hypot(ystate[:, 1], ystate[:, 2]) + thermo[:, C_SOUND]
    if not np.all(np.isfinite(s)):
        return float("nan")
    return float(s.max(initial=0.0))


def first_bad_point(ystate, thermo):
    """Twin of :func:`.kernels.first_bad_point`."""
    codes = np.zeros(ystate.shape[0], dtype=int)
    rho = thermo[:, RHO]
    codes[~(rho > 0) | ~np.isfinite(rho)] = 4
    codes[ystate[:, 3] <= 0] = 3
    codes[ystate[:, 0] <= 0] = 2
    codes[~np.all(np.isfinite(ystate), axis=1)] = 1
    bad = np.nonzero(codes)[0]
    if bad.size == 0:
        return -1, 0
    return int(bad[0]), int(codes[bad[0]])


# ---------------------------------------------------------------------- limiter (.limiter)

def lambda_max(rho_l, u_l, p_l, rho_r, u_r, p_r, gamma):
    """Twin of :func:`.limiter.lambda_max` (vectorised)."""
    c_l = np.sqrt(gamma * p_l / rho_l)
    c_r = np.sqrt(gamma * p_r / rho_r)
    z = (gamma - 1.0) / (2.0 * gamma)
    num = c_l + c_r - 0.5 * (gamma - 1.0) * (u_r - u_l)
    with np.errstate(invalid="ignore"):
        p_star = np.where(num > 0.0, (np.maximum(num, 0.0) / (c_l * p_l ** -z + c_r * p_r ** -z))
                          ** (1.0 / z), 0.0)
    f = 0.5 * (gamma + 1.0) / gamma
    lam_l = u_l - c_l * np.sqrt(1.0 + f * np.maximum(0.0, (p_star - p_l) / p_l))
    lam_r = u_r + c_r * np.sqrt(1.0 + f * np.maximum(0.0, (p_star - p_r) / p_r))
    return np.maximum(np.abs(lam_l), np.abs(lam_r))


def _pressure(u, gamma):
    return (gamma - 1.0) * (u[..., 3] - 0.5 * (u[..., 1] ** 2 + u[..., 2] ** 2) / u[..., 0])


def graph_viscosity_into(uc, row_ptr, cols, c, gamma, out_d):
    """Twin of :func:`.limiter.graph_viscosity_into` (dense over the pairs)."""
    rows = np.repeat(np.arange(uc.shape[0]), np.diff(row_ptr))
    norm = np.hypot(c[:, 0], c[:, 1])
    nrm = c / np.where(norm > 0, norm, 1.0)[:, None]
    ui, uj = uc[rows], uc[cols]
    un_i = np.einsum("mk,mk->m", ui[:, 1:3], nrm) / ui[:, 0]
    un_j = np.einsum("mk,mk->m", uj[:, 1:3], nrm) / uj[:, 0]
    d = norm * lambda_max(ui[:, 0], un_i, _pressure(ui, gamma), uj[:, 0], un_j,
                          _pressure(uj, gamma), gamma)
    d[(rows == cols) | (norm <= 0)] = 0.0
    n = uc.shape[0]
    dense = np.zeros((n, n))
    dense[rows, cols] = d
    dense = np.maximum(dense, dense.T)
    out_d[:] = dense[rows, cols]


def low_order_step_into(uc, row_ptr, cols, c, mass, d, fluxes, dt, out):
    """Twin of :func:`.limiter.low_order_step_into`."""
    rows = np.repeat(np.arange(uc.shape[0]), np.diff(row_ptr))
    terms = -np.einsum("mk,mkr->mr", c, fluxes[cols]) + d[:, None] * (uc[cols] - uc[rows])
    s = np.zeros_like(uc)
    np.add.at(s, rows, terms)
    out[:] = uc + dt / mass[:, None] * s


def _rho_e(u):
    return u[..., 3] - 0.5 * (u[..., 1] ** 2 + u[..., 2] ** 2) / u[..., 0]


def neighbour_bounds_into(u, row_ptr, cols, kappa, slack, out):
    """Twin of :func:`.limiter.neighbour_bounds_into` (reductions over the CSR rows)."""
    starts = row_ptr[:-1]
    out[:, 0] = kappa * np.minimum.reduceat(u[cols, 0], starts)
    out[:, 1] = kappa * np.minimum.reduceat(_rho_e(u)[cols], starts)
    out[:, 2] = (1.0 + slack) * np.maximum.reduceat(u[cols, 0], starts)
    out[:, 3] = (1.0 + slack) * np.maximum.reduceat(u[cols, 3], starts)


def _largest_step(base, g, b):
    """Largest t ∈ [0, 1] with base + t g inside b, in closed form: linear limits for ρ and E,
    then the smallest positive root of ρ(t) (ρe(t) − ρe_min), a quadratic in t."""
    inside = (base[0] >= b[0]) and base[0] > 0 and base[0] <= b[2] and base[3] <= b[3] and \
        _rho_e(base) >= b[1]
    if not inside:
        return 0.0
    t = 1.0
    if g[0] < 0:
        t = min(t, (b[0] - base[0]) / g[0])
    elif g[0] > 0:
        t = min(t, (b[2] - base[0]) / g[0])
    if g[3] > 0:
        t = min(t, (b[3] - base[3]) / g[3])
    t = max(t, 0.0)
    a2 = g[0] * g[3] - 0.5 * (g[1] ** 2 + g[2] ** 2)
    a1 = base[0] * g[3] + g[0] * base[3] - base[1] * g[1] - base[2] * g[2] - b[1] * g[0]
    a0 = base[0] * base[3] - 0.5 * (base[1] ** 2 + base[2] ** 2) - b[1] * base[0]
    roots = np.roots([a2, a1, a0]) if abs(a2) > 0 else np.array([-a0 / a1 if a1 else np.inf])
    real = roots[np.isreal(roots)].real
    positive = real[real > 0]
    return float(min(t, positive.min())) if positive.size else t


def pair_steps_into(base, u_high, flux, mass, row_ptr, cols, bounds, out_t, out_back):
    """Twin of :func:`.limiter.pair_steps_into`."""
    n = base.shape[0]
    rows = np.repeat(np.arange(n), np.diff(row_ptr))
    share = (np.diff(row_ptr) - 1)[rows] / mass[rows]
    out_t[:] = 1.0
    out_back[:] = 1.0
    for k in np.nonzero((rows != cols) & np.any(flux != 0, axis=1))[0]:
        g = share[k] * flux[k]
        out_t[k] = _largest_step(base[rows[k]], g, bounds[rows[k]])
        out_back[k] = _largest_step(u_high[rows[k]], -g, bounds[rows[k]])


def pair_limits_into(steps, back, row_ptr, cols, transpose, limited, out_l):
    """Twin of :func:`.limiter.pair_limits_into` (whole-array sweeps)."""
    rows = np.repeat(np.arange(row_ptr.size - 1), np.diff(row_ptr))
    while True:
        out_l[:] = np.minimum(np.where(limited[rows], steps, 1.0),
                              np.where(limited[cols], steps[transpose], 1.0))
        fails = np.zeros(limited.size, dtype=bool)
        np.logical_or.at(fails, rows, 1.0 - out_l > back)
        grow = fails & ~limited
        if not grow.any():
            return int(limited.sum())
        limited |= grow


def apply_limits_into(u_high, flux, limits, mass, row_ptr, cols, out, out_changed):
    """Twin of :func:`.limiter.apply_limits_into`."""
    rows = np.repeat(np.arange(u_high.shape[0]), np.diff(row_ptr))
    s = np.zeros_like(u_high)
    np.add.at(s, rows, (1.0 - limits)[:, None] * flux)
    out[:] = u_high - s / mass[:, None]
    hit = np.zeros(u_high.shape[0], dtype=bool)
    hit[rows[limits < 1.0]] = True
    out_changed[:] = hit
    return int(hit.sum())
