"""Planar rigid-body kinematics on a point cloud: pure numpy functions over flat arrays.

Notation: points i with masses m_i, arms r_i = x_i − x_c about the centre of mass x_c,
M = Σ m_i, I = Σ m_i |r_i|² (polar moment about x_c; constant under rotation in 2D),
J r = (−r_y, r_x) (rotation by +90°), a × b = a_x b_y − a_y b_x.

The rigid modes at a configuration are φ_x = (1, 0), φ_y = (0, 1), φ_θ = J r_i. They are
orthogonal in the mass inner product ⟨u, w⟩_M = Σ m_i u_i·w_i because Σ m_i r_i = 0, with
⟨φ_x, φ_x⟩_M = ⟨φ_y, φ_y⟩_M = M and ⟨φ_θ, φ_θ⟩_M = I. The M-orthogonal projection of a nodal
field u onto them is therefore ``P u = U + Ω J r`` with

    U = Σ m_i u_i / M,      Ω = Σ m_i r_i × u_i / I          (:func:`project`).

No loops over points: every function is a handful of vector operations, O(n), so there is no
compiled kernel here (a numba twin would buy nothing).
"""

from __future__ import annotations

import numpy as np


def mass_properties(positions: np.ndarray, masses: np.ndarray):
    """(M [kg], centre x_c (2,) [m], I [kg m²], arms r (n, 2) [m]) of a point cloud."""
    total = float(masses.sum())
    centre = (masses[:, None] * positions).sum(axis=0) / total
    arms = positions - centre
    recentre_into(masses, total, arms)
    inertia = float(np.sum(masses * np.einsum("ij,ij->i", arms, arms)))
    return total, centre, inertia, arms


def recentre_into(masses: np.ndarray, total: float, arms: np.ndarray) -> np.ndarray:
    """Remove the mass-weighted mean of ``arms`` in place (Σ m r = 0 to round-off of r, not of x).

    A spinning body's centripetal force −m ω² r sums to −ω² Σ m r: left at the round-off of the
    positions it would push the centre (measured 3e-14 m/s² at ω = 25 rad/s before this).
    """
    arms -= (masses[:, None] * arms).sum(axis=0) / total
    return arms


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Planar cross product a × b of (n, 2) arrays (or a (2,) with an (n, 2)): (n,)."""
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def rotate_into(arms0: np.ndarray, theta: float, out: np.ndarray) -> np.ndarray:
    """out = R(θ) r0 (n, 2): reference arms turned counter-clockwise by θ [rad]."""
    c, s = np.cos(theta), np.sin(theta)
    out[:, 0] = c * arms0[:, 0] - s * arms0[:, 1]
    out[:, 1] = s * arms0[:, 0] + c * arms0[:, 1]
    return out


def project(masses: np.ndarray, arms: np.ndarray, field: np.ndarray, total: float,
            inertia: float):
    """Mass-weighted projection of a nodal field (n, 2) onto the rigid modes at ``arms``.

    Returns ``(U (2,), Ω)``: U = Σ m u / M (the centre-of-mass value), Ω = Σ m r × u / I.
    For a velocity field these are the velocity of the centre and the angular velocity that
    carry the same linear and angular momentum; for an acceleration, A and the angular
    acceleration; for a force density f = m a they give F/M and T/I (Newton–Euler).
    """
    mean = (masses[:, None] * field).sum(axis=0) / total
    # u − U rather than u: equal in exact arithmetic (Σ m r = 0), but the round-off in Σ m r
    # must not turn a uniform field (a translation, gravity) into a spin
    rel_x, rel_y = field[:, 0] - mean[0], field[:, 1] - mean[1]
    angular = float(np.sum(masses * (arms[:, 0] * rel_y - arms[:, 1] * rel_x)) / inertia)
    return mean, angular


def rigid_field_into(mean, angular: float, arms: np.ndarray, out: np.ndarray,
                     radial: float = 0.0) -> np.ndarray:
    """out = U + Ω J r + radial·r (n, 2): a rigid velocity (radial = 0) or acceleration
    (radial = −ω², the centripetal term)."""
    out[:, 0] = mean[0] - angular * arms[:, 1] + radial * arms[:, 0]
    out[:, 1] = mean[1] + angular * arms[:, 0] + radial * arms[:, 1]
    return out
