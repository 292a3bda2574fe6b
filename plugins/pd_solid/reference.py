"""Plain-numpy twins of :mod:`.kernels` (same names, same arguments), for tests on small inputs.

Written independently of the kernels: vectorised over bonds where possible, the moment-matrix
pseudo-inverse by ``numpy.linalg.svd`` instead of the kernels' Jacobi iteration.
"""

from __future__ import annotations

import numpy as np


def current_configuration_into(local, disp, jac, vol, x_out, vol_out):
    np.add(local, disp, out=x_out)
    np.multiply(jac, vol, out=vol_out)


def increment_into(disp, disp_n, scale, out):
    np.subtract(disp, disp_n, out=out)
    out *= scale


def cubic_spline(z):
    z = np.abs(np.asarray(z, dtype=float))
    return np.where(z <= 0.5, 1 - 6 * z**2 + 6 * z**3, np.where(z <= 1.0, 2 * (1 - z) ** 3, 0.0))


def _owners(offsets):
    return np.repeat(np.arange(len(offsets) - 1), np.diff(offsets))


def kernel_weights_into(x, offsets, nbr, pair_of, damage, delta, rect, omega0_out, omega_out):
    own = _owners(offsets)
    y = x[nbr] - x[own]
    if rect:
        w = cubic_spline(y[:, 0] / delta) * cubic_spline(y[:, 1] / delta)
    else:
        w = cubic_spline(np.linalg.norm(y, axis=1) / delta)
    omega0_out[:] = w
    omega_out[:] = (1 - damage[pair_of]) * w


def shape_mass_into(omega, vol, offsets, nbr, out):
    own = _owners(offsets)
    out[:] = np.bincount(own, weights=omega * vol[nbr], minlength=len(offsets) - 1)


def _basis(y, delta, k):
    a, c = y[:, 0] / delta, y[:, 1] / delta
    cols = [a, c] if k == 2 else [a, c, a * a, a * c, c * c]
    return np.column_stack(cols)


def rk_gradient_weights_into(x, vol, offsets, nbr, omega, delta, order, tol, phi_out, rank_out):
    k = 2 if order == 1 else 5
    for i in range(len(offsets) - 1):
        sl = slice(offsets[i], offsets[i + 1])
        js = nbr[sl]
        q = _basis(x[js] - x[i], delta, k)
        w = omega[sl] * vol[js]
        m = (q * w[:, None]).T @ q
        u, s, vt = np.linalg.svd(m)
        keep = s > tol[i, 0]
        if keep.sum() < k:   # linear fallback on the leading 2×2 block
            q, m = q[:, :2], m[:2, :2]
            u, s, vt = np.linalg.svd(m)
            keep = s > tol[i, 1]
        rank_out[i] = int(keep.sum())
        pinv = (vt[keep].T / s[keep]) @ u[:, keep].T
        phi_out[sl] = (omega[sl] / delta)[:, None] * (q @ pinv.T)[:, :2]


def moment_eigen_min_into(x, vol, offsets, nbr, omega, delta, order, out):
    k = 2 if order == 1 else 5
    for i in range(len(offsets) - 1):
        sl = slice(offsets[i], offsets[i + 1])
        js = nbr[sl]
        q = _basis(x[js] - x[i], delta, k)
        m = (q * (omega[sl] * vol[js])[:, None]).T @ q
        out[i] = np.linalg.eigvalsh(m)[0], np.linalg.eigvalsh(m[:2, :2])[0]


def damaged_family_tolerance_into(offsets, pair_of, damage, damage0, judged, floor, out):
    own = _owners(offsets)
    hit = np.zeros(len(offsets) - 1, dtype=bool)
    hit[own[damage[pair_of] > damage0[pair_of]]] = True
    out[...] = np.where(hit[:, None], judged, floor)


def nodal_gradient_into(values, vol, offsets, nbr, phi, out):
    own = _owners(offsets)
    du = (values[nbr] - values[own]) * vol[nbr][:, None]
    per_bond = du[:, :, None] * phi[:, None, :]
    out[...] = 0.0
    np.add.at(out, own, per_bond)


def bond_gradient_into(values, x, pairs, g_node, out):
    i, j = pairs[:, 0], pairs[:, 1]
    y = x[j] - x[i]
    gbar = 0.5 * (g_node[i] + g_node[j])
    r = values[j] - values[i] - np.einsum("pab,pb->pa", gbar, y)
    length2 = np.sum(y * y, axis=1)
    inv = np.divide(1.0, length2, out=np.zeros_like(length2), where=length2 > 0.0)
    out[...] = gbar + r[:, :, None] * y[:, None, :] * inv[:, None, None]


def tl_velocity_gradient_into(f, fdot, l_out, j_out):
    j_out[:] = np.linalg.det(f)
    l_out[...] = fdot @ np.linalg.inv(f)


def midpoint_rate_into(g, c, dt, out):
    a = np.eye(2)[None] - c * g
    out[...] = g @ np.linalg.inv(a) / dt


def jacobian_ratio_into(g, alpha, rank, out):
    eye = np.eye(2)[None]
    out[:] = np.linalg.det(eye + (1 - alpha) * g) / np.linalg.det(eye - alpha * g)
    out[rank < 2] = 1.0


def stress_power(cauchy_old, cauchy_new, rate, pairs, pair_dir, omega, m, vol, jac):
    i, j = pairs[:, 0], pairs[:, 1]
    inv_m = np.where(m > 0, 1.0 / np.where(m > 0, m, 1.0), 0.0)
    c = vol[i] * vol[j] * omega[pair_dir] * (inv_m[i] + inv_m[j]) * jac
    s_mid = 0.5 * (cauchy_old[:, :2, :2] + cauchy_new[:, :2, :2])
    return float(np.sum(c * np.einsum("pab,pab->p", s_mid, rate)))


def level_stress_into(cauchy_old, cauchy_new, alpha, out):
    out[...] = (1 - alpha) * cauchy_old[:, :2, :2] + alpha * cauchy_new[:, :2, :2]


def piola_into(cauchy, f, jac, out):
    out[...] = jac[:, None, None] * cauchy[:, :2, :2] @ np.transpose(np.linalg.inv(f), (0, 2, 1))


def bond_force_into(stress, x, vol, offsets, nbr, pair_of, rev, omega, m, phi, pairs, pair_dir,
                    pair_work, n_work, out):
    # pairs, pair_dir and pair_work: the kernel's per-pair scratch; the twin works per bond
    n = len(offsets) - 1
    own = _owners(offsets)
    y = x[nbr] - x[own]
    yy = np.sum(y * y, axis=1)
    s = stress[pair_of]
    proj = np.eye(2)[None] - y[:, :, None] * y[:, None, :] / yy[:, None, None]
    inv_m = np.where(m > 0, 1.0 / np.where(m > 0, m, 1.0), 0.0)
    c = omega * (0.5 * inv_m[own] + 0.5 * inv_m[nbr]) * vol[nbr]
    contrib = c[:, None, None] * (s @ proj)
    n_work[...] = 0.0
    np.add.at(n_work, own, contrib)
    n_work[m <= 0] = 0.0
    c1 = omega * (inv_m[own] + inv_m[nbr]) / yy
    t = c1[:, None] * np.einsum("bij,bj->bi", s, y)
    t += np.einsum("bij,bj->bi", n_work[own], phi)
    t -= np.einsum("bij,bj->bi", n_work[nbr], phi[rev])
    f = np.zeros((n, 2))
    np.add.at(f, own, t * vol[nbr][:, None])
    f *= vol[:, None]
    f[m <= 0] = 0.0
    out[...] = f


def pmb_force_into(x, offsets, nbr, intact, inv_length, c, surface, vol, out):
    own = _owners(offsets)
    y = x[nbr] - x[own]
    r = np.linalg.norm(y, axis=1)
    s = r * inv_length - 1.0
    stiff = 0.5 * (surface[own] + surface[nbr])
    t = (c * stiff * intact * vol[nbr] * s / r)[:, None] * y
    f = np.zeros_like(out)
    np.add.at(f, own, t)
    out[...] = vol[:, None] * f


def pair_stretch_into(x, pairs, length, out):
    y = x[pairs[:, 1]] - x[pairs[:, 0]]
    out[:] = np.linalg.norm(y, axis=1) / length - 1.0


def point_average_into(omega0, vol, offsets, nbr, pair_of, values, m0, out):
    own = _owners(offsets)
    s = np.bincount(own, weights=omega0 * values[pair_of] * vol[nbr], minlength=len(m0))
    out[:] = np.where(m0 > 0, s / np.where(m0 > 0, m0, 1.0), 0.0)


def broken_fraction_into(offsets, pair_of, damage, threshold, out):
    own = _owners(offsets)
    cnt = np.diff(offsets)
    broken = np.bincount(own, weights=(damage[pair_of] >= threshold).astype(float),
                         minlength=len(cnt))
    out[:] = np.where(cnt > 0, broken / np.where(cnt > 0, cnt, 1), 1.0)
