"""Initial conditions: regions painted over an ambient state, projected onto the spline space.

Projection (positivity preserving). The target state Y*(x) (piecewise constant over the regions,
or a callable) is converted to conservation variables U* = (ρ, ρu, ρE) at Gauss points
(``ic_quadrature`` per direction per element) and projected by the lumped L² projection

    U_A = ∫ N_A U* dΩ / ∫ N_A dΩ,

a convex combination of point values because N_A ≥ 0 (B-splines and NURBS with positive
weights). Hence ρ_A > 0, and since ρe = ρE − |ρu|²/(2ρ) is a concave function of U, ρ_A e_A is at
least the same convex combination of the point values ρe > 0: the control-point internal
energy, and so p_A and T_A (through the gas model's inverse map), stay positive however strong
the jump. Mass and total energy are conserved by the projection: Σ_A U_A ∫N_A = ∫U*.
The deviation from the ambient state is what is averaged, so a region-free domain gets the
ambient state exactly (no round-off).
"""

from __future__ import annotations

import numpy as np

from blastfsi.plugins.flow.regions import painted_state


def conservative(gas, p, u, T) -> np.ndarray:
    """U = (ρ, ρu1, ρu2, ρE) (m, 4) from primitive values."""
    rho = gas.density(p, T)
    e = gas.internal_energy(p, T)
    etot = e + 0.5 * np.sum(u * u, axis=1)
    return np.stack([rho, rho * u[:, 0], rho * u[:, 1], rho * etot], axis=1)


def primitive(gas, ucons: np.ndarray) -> np.ndarray:
    """Y = (p, u1, u2, T) (m, 4) from U (m, 4)."""
    rho = ucons[:, 0]
    u = ucons[:, 1:3] / rho[:, None]
    e = ucons[:, 3] / rho - 0.5 * np.sum(u * u, axis=1)
    p, T = gas.pT_from_rho_e(rho, e)
    return np.column_stack([p, u, T])


def project_initial_state(space, gas, config) -> np.ndarray:
    """Control-point state Y (n_ctrl, 4) by the lumped L² projection of the painted state."""
    n = config.ic_quadrature
    pts = space.quadrature_points(n)
    w = np.tile(space.quadrature_weights(n), space.nx * space.ny)
    p, u, T = painted_state(config, pts)
    amb = config.ambient
    u_amb = conservative(gas, np.array([amb.p]), np.asarray(amb.u, float)[None], np.array([amb.T]))
    dev = conservative(gas, p, u, T) - u_amb
    idx, val, _, _ = space.basis_at(pts)
    wn = (w[:, None] * val).ravel()
    den = np.bincount(idx.ravel(), weights=wn, minlength=space.n_ctrl)
    ucons = np.empty((space.n_ctrl, 4))
    for k in range(4):
        num = np.bincount(idx.ravel(), weights=(wn.reshape(val.shape) * dev[:, k:k + 1]).ravel(),
                          minlength=space.n_ctrl)
        ucons[:, k] = u_amb[0, k] + num / den
    y = primitive(gas, ucons)
    exact = np.all(np.abs(ucons - u_amb) == 0.0, axis=1)
    y[exact] = [amb.p, amb.u[0], amb.u[1], amb.T]
    return y
