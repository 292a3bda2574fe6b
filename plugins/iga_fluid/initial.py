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

from blastfsi.core.errors import SceneError


def _points_in_polygon(points: np.ndarray, vertices: np.ndarray) -> np.ndarray:
    """Even–odd rule for points (m, 2) and a closed polygon (k, 2)."""
    x, y = points[:, 0], points[:, 1]
    inside = np.zeros(points.shape[0], dtype=bool)
    k = vertices.shape[0]
    for i in range(k):
        x1, y1 = vertices[i]
        x2, y2 = vertices[(i + 1) % k]
        crosses = (y1 > y) != (y2 > y)
        with np.errstate(divide="ignore", invalid="ignore"):
            xcross = x1 + (y - y1) * (x2 - x1) / (y2 - y1)
        inside ^= crosses & (x < xcross)
    return inside


def region_mask(region, points: np.ndarray) -> np.ndarray:
    """Boolean mask (m,) of points inside a (non-function) region."""
    if region.shape == "disc":
        c = np.asarray(region.center, float)
        return np.sum((points - c) ** 2, axis=1) <= region.radius ** 2
    if region.shape == "rectangle":
        lo, hi = np.asarray(region.lower, float), np.asarray(region.upper, float)
        return np.all((points >= lo) & (points <= hi), axis=1)
    if region.shape == "polygon":
        return _points_in_polygon(points, np.asarray(region.vertices, float))
    raise ValueError(region.shape)  # pragma: no cover


def target_state(config, points: np.ndarray):
    """The painted initial state at points (m, 2): p (m,), u (m, 2), T (m,)."""
    m = points.shape[0]
    amb = config.ambient
    p = np.full(m, float(amb.p))
    T = np.full(m, float(amb.T))
    u = np.tile(np.asarray(amb.u, float), (m, 1))
    for i, region in enumerate(config.regions):
        if region.shape == "function":
            try:
                fp, fu, fT = region.function(points)
            except Exception as err:
                raise SceneError(f"background.regions[{i}].function",
                                 f"the callable failed on points of shape {points.shape}: {err}",
                                 hint="it must map x (m, 2) to (p (m,), u (m, 2), T (m,))") from err
            p[:] = np.broadcast_to(np.asarray(fp, float), (m,))
            u[:] = np.broadcast_to(np.asarray(fu, float), (m, 2))
            T[:] = np.broadcast_to(np.asarray(fT, float), (m,))
            bad = ~(np.isfinite(p) & np.isfinite(T) & (p > 0) & (T > 0)) | ~np.isfinite(u).all(1)
            if bad.any():
                k = int(np.nonzero(bad)[0][0])
                raise SceneError(f"background.regions[{i}].function",
                                 "returned a non-positive or non-finite state",
                                 value=(float(p[k]), u[k].tolist(), float(T[k])),
                                 hint=f"at x = {points[k].tolist()}; p and T must be > 0")
            continue
        mask = region_mask(region, points)
        p[mask] = region.p
        T[mask] = region.T
        u[mask] = np.asarray(region.u, float)
    return p, u, T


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
    p, u, T = target_state(config, pts)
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
