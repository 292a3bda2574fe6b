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

``fluid_weight`` (the strong coupling's ``fictitious_state = "extend"``): a weight in [0, 1] of
each Gauss point (0 inside the bodies), so that U_A = ∫_Ω_f N_A U* / ∫_Ω_f N_A projects the gas
alone; a control point with no gas in its support keeps the plain projection. Without it the
painted state of a body's region enters the control points that straddle its surface (the state
ahead of a free piston pulls the one behind its back face to 5/6 of the chamber's pressure).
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


def project_initial_state(space, gas, config, fluid_weight=None) -> np.ndarray:
    """Control-point state Y (n_ctrl, 4) by the lumped L² projection of the painted state;
    ``fluid_weight(points) -> (m,)`` restricts it to the gas (module docstring)."""
    n = config.ic_quadrature
    pts = space.quadrature_points(n)
    w = np.tile(space.quadrature_weights(n), space.nx * space.ny)
    p, u, T = painted_state(config, pts)
    amb = config.ambient
    u_amb = conservative(gas, np.array([amb.p]), np.asarray(amb.u, float)[None], np.array([amb.T]))
    dev = conservative(gas, p, u, T) - u_amb
    idx, val, _, _ = space.basis_at(pts)
    ucons = _lumped_projection(space.n_ctrl, idx, w[:, None] * val, dev) + u_amb
    if fluid_weight is not None:
        gas_w = (w * fluid_weight(pts))[:, None] * val
        has_gas = np.bincount(idx.ravel(), weights=gas_w.ravel(), minlength=space.n_ctrl) > 0
        ucons[has_gas] = (_lumped_projection(space.n_ctrl, idx, gas_w, dev) + u_amb)[has_gas]
    y = primitive(gas, ucons)
    exact = np.all(np.abs(ucons - u_amb) == 0.0, axis=1)
    y[exact] = [amb.p, amb.u[0], amb.u[1], amb.T]
    return y


def _lumped_projection(n_ctrl, idx, wn, dev) -> np.ndarray:
    """∫N_A dev / ∫N_A (n_ctrl, 4) with the weighted basis values ``wn`` (m, nb) at the points
    (0 where a control point's weights sum to 0)."""
    den = np.bincount(idx.ravel(), weights=wn.ravel(), minlength=n_ctrl)
    out = np.zeros((n_ctrl, dev.shape[1]))
    for k in range(dev.shape[1]):
        num = np.bincount(idx.ravel(), weights=(wn * dev[:, k:k + 1]).ravel(), minlength=n_ctrl)
        np.divide(num, den, out=out[:, k], where=den > 0)
    return out
