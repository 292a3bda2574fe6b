"""Scene parameters of the rigid body and of the stiffened gas (frozen attrs).

A scene table maps onto these classes key for key through ``blastfsi.core.config.from_mapping``
(unknown keys answer "did you mean", validators reject bad values with the key's path)::

    [[bodies]]
    name = "disc"
    [bodies.solid]
    type = "rigid"
    initial_velocity = [20.0, 0.0]
    initial_angular_velocity = 0.0
    geometry = { shape = "annulus", center = [0.02, 0.02], r_inner = 0.0, r_outer = 0.004,
                 spacing = 0.001 }
    [bodies.material]            # only density and youngs_modulus are read (see RigidBody)
    type = "elastic"
    density = 7850.0
    youngs_modulus = 200e9
    poisson_ratio = 0.3
"""

from __future__ import annotations

import attrs

# The shared geometry table: rectangle | hollow_square | annulus | mesh, with spacing.
# Reusing it gives the rigid body the same point clouds (and the same scene keys) as PD/RKPM.
from blastfsi.core.config import non_negative, positive
from blastfsi.plugins.geometry.config import GeometryConfig


def _doc(text, units=None):
    return {"doc": text, **({"units": units} if units else {})}


@attrs.frozen
class RigidConfig:
    """A rigid body in the plane: a point cloud moving with 3 degrees of freedom (x, y, θ)."""

    geometry: GeometryConfig = attrs.field(metadata=_doc("shape and spacing of the point cloud"))
    name: str = attrs.field(default="rigid", metadata=_doc("block name (the scene renames it)"))
    initial_velocity: tuple[float, float] = attrs.field(
        default=(0.0, 0.0), metadata=_doc("velocity of the centre of mass at t = 0", "m/s"))
    initial_angular_velocity: float = attrs.field(
        default=0.0, metadata=_doc("angular velocity ω about the centre of mass (counter-"
                                   "clockwise positive)", "rad/s"))
    body_force: tuple[float, float] = attrs.field(
        default=(0.0, 0.0), metadata=_doc("uniform body force per unit mass (gravity)", "m/s²"))
    max_step_rotation: float = attrs.field(
        default=0.05, validator=positive,
        metadata=_doc("stable step: the body turns at most this angle per step", "rad"))
    max_step_travel: float = attrs.field(
        default=0.25, validator=positive,
        metadata=_doc("stable step: no point moves more than this fraction of the spacing "
                      "per step"))
    dt_max: float = attrs.field(
        default=1e-3, validator=positive,
        metadata=_doc("largest step the body allows at rest (a rigid body has no wave speed)",
                      "s"))

    def bounds(self):
        """Bounding box (lower, upper) [m]; the scene checks that the body lies in the fluid."""
        return self.geometry.bounds()


@attrs.frozen
class StiffenedGasConfig:
    """Stiffened gas p = (γ − 1) ρ e − γ p∞ with e = c_v T + p∞/ρ.

    The defaults (γ = 4.4, p∞ = 6e8 Pa, c_v = 588 J/(kg K)) give water-like ρ ≈ 1000 kg/m³ and
    c ≈ 1625 m/s at 1 bar, 300 K; p∞ = 0 is the ideal gas with R = (γ − 1) c_v.
    """

    gamma: float = attrs.field(default=4.4, validator=positive,
                               metadata=_doc("ratio of specific heats (> 1)"))
    p_inf: float = attrs.field(default=6e8, validator=non_negative,
                               metadata=_doc("stiffening pressure p∞", "Pa"))
    cv: float = attrs.field(default=588.0, validator=positive,
                            metadata=_doc("specific heat at constant volume", "J/(kg K)"))

    def __attrs_post_init__(self):
        if not self.gamma > 1.0:
            raise ValueError(f"gamma must be > 1 for a stiffened gas (got {self.gamma})")
