"""Plain-numpy twins of :mod:`.kernels`, vectorised over points, for tests on small inputs.

Written independently of the kernels: tensors through ``einsum`` with the Levi-Civita symbol,
the rotation increment as ``scipy.linalg.expm(Δt Ω)`` (not Rodrigues), eigenvalues through
``numpy.linalg.eigvalsh``.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

EPS = np.zeros((3, 3, 3))
EPS[0, 1, 2] = EPS[1, 2, 0] = EPS[2, 0, 1] = 1.0
EPS[0, 2, 1] = EPS[2, 1, 0] = EPS[1, 0, 2] = -1.0
I3 = np.eye(3)


def embed(vel_grad):
    n, d = vel_grad.shape[:2]
    out = np.zeros((n, 3, 3))
    out[:, :d, :d] = vel_grad
    return out


def rotation_step(vel_grad, dt, v_old, r_old):
    """(V⁺, R⁺, d = R⁺ᵀ D R⁺, Q) of the Flanagan–Taylor step."""
    L = embed(vel_grad)
    D = 0.5 * (L + L.transpose(0, 2, 1))
    W = 0.5 * (L - L.transpose(0, 2, 1))
    w = -0.5 * np.einsum("ijk,njk->ni", EPS, W)
    z = np.einsum("ikj,njm,nmk->ni", EPS, D, v_old)
    M = np.trace(v_old, axis1=1, axis2=2)[:, None, None] * I3 - v_old
    omega = w + np.linalg.solve(M, z[..., None])[..., 0]
    Om = -np.einsum("ijk,nk->nij", EPS, omega)
    Q = np.stack([scipy.linalg.expm(dt * o) for o in Om])
    r_new = Q @ r_old
    v_new = v_old + dt * (L @ v_old - v_old @ Om)
    dh = r_new.transpose(0, 2, 1) @ D @ r_new
    return v_new, r_new, dh, Q


def hooke_increment(dh, dt, lam, mu):
    tr = np.trace(dh, axis1=1, axis2=2)
    return dt * (lam * tr[:, None, None] * I3 + 2.0 * mu * dh)


def hypoelastic_update(vel_grad, dt, lam, mu, stress_old, stretch_old, rotation_old):
    """Returns (stress_new, stretch_new, rotation_new, cauchy)."""
    v_new, r_new, dh, _ = rotation_step(vel_grad, dt, stretch_old, rotation_old)
    s_new = stress_old + hooke_increment(dh, dt, lam, mu)
    cauchy = r_new @ s_new @ r_new.transpose(0, 2, 1)
    return s_new, v_new, r_new, cauchy


def yield_stress(eqps, sy0, hard, ssat, rate):
    return sy0 + (ssat - sy0) * (1.0 - np.exp(-rate * eqps)) + hard * eqps


def von_mises(s):
    dev = s - np.trace(s, axis1=-2, axis2=-1)[..., None, None] / 3.0 * I3
    return np.sqrt(1.5 * np.einsum("...ij,...ij->...", dev, dev))


def radial_return(s_trial, eqps_old, mu, sy0, hard, ssat, rate, tol=1e-13, max_iter=50):
    """Vectorised radial return (Newton for every point, frozen once converged)."""
    p = np.trace(s_trial, axis1=1, axis2=2) / 3.0
    dev = s_trial - p[:, None, None] * I3
    q = von_mises(s_trial)
    f = q - yield_stress(eqps_old, sy0, hard, ssat, rate)
    plastic = f > 0
    dgam = np.zeros_like(q)
    for _ in range(max_iter):
        e = eqps_old + dgam
        res = q - 3 * mu * dgam - yield_stress(e, sy0, hard, ssat, rate)
        active = plastic & (np.abs(res) > tol * sy0)
        if not active.any():
            break
        slope = (ssat - sy0) * rate * np.exp(-rate * e) + hard
        dgam = np.where(active, dgam + res / (3 * mu + slope), dgam)
    scale = np.where(plastic, 1.0 - 3 * mu * dgam / np.where(plastic, q, 1.0), 1.0)
    s_new = p[:, None, None] * I3 + scale[:, None, None] * dev
    return s_new, eqps_old + dgam


def j2_update(vel_grad, dt, lam, mu, sy0, hard, ssat, rate, stress_old, stretch_old,
                 rotation_old, eqps_old):
    """Returns (stress_new, stretch_new, rotation_new, eqps_new, cauchy)."""
    v_new, r_new, dh, _ = rotation_step(vel_grad, dt, stretch_old, rotation_old)
    s_trial = stress_old + hooke_increment(dh, dt, lam, mu)
    s_new, e_new = radial_return(s_trial, eqps_old, mu, sy0, hard, ssat, rate)
    cauchy = r_new @ s_new @ r_new.transpose(0, 2, 1)
    return s_new, v_new, r_new, e_new, cauchy


def ramp(r, r_th, r_cr):
    return np.clip((np.asarray(r, float) - r_th) / (r_cr - r_th), 0.0, 1.0)


def ductile_damage(eqps, eps_th, eps_cr, damage_old):
    return np.maximum(damage_old, ramp(eqps, eps_th, eps_cr))


def brittle_damage(cauchy, sigma_t, r_th, r_cr, sigma_c, damage_old):
    """``sigma_c`` None: tension only."""
    eig = np.linalg.eigvalsh(0.5 * (cauchy + cauchy.transpose(0, 2, 1)))
    d = ramp(eig[:, -1] / sigma_t, r_th, r_cr)
    if sigma_c is not None:
        d = np.maximum(d, ramp(-eig[:, 0] / sigma_c, r_th, r_cr))
    return np.maximum(damage_old, d)
