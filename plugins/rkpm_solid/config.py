"""Scene parameters of the RKPM solid (frozen attrs; built by ``core.config.from_mapping``).

Example (TOML)::

    [bodies.solid]
    type = "rkpm"
    basis = "linear"
    integration = "scni_subcells"
    [bodies.solid.geometry]
    shape = "rectangle"
    lower = [0.0, 0.0]
    upper = [0.1, 0.01]
    spacing = 0.001
"""

from __future__ import annotations

import collections.abc
import math
from typing import Literal

import attrs

from blastfsi.core.config import in_range, meta
from blastfsi.plugins.geometry.config import GeometryConfig, VelocityBox, lattice_neighbours

#: support factor used when none is given, by basis (quadratic needs more nodes per support:
#: at 2.5h a point near an edge sees only two rows of nodes with non-negligible weight and the
#: moment matrix has condition ~1e17; at 3h it is ~1e4, docs/verification/rkpm.md)
DEFAULT_SUPPORT = {"linear": 2.5, "quadratic": 3.0}


#: basis terms of the RK basis in 2D
BASIS_TERMS = {"linear": 3, "quadratic": 6}
#: memory per (node, support neighbour) pair [bytes], and per pair and basis term, of a built
#: body that has taken a step (scni_subcells): fitted to the peak-RSS growth of a 60 × 30 mm
#: bar at h = 0.5 mm, linear and quadratic; within 3 % at h = 1 and 0.25 mm
#: (benchmarks/memory_estimate.py)
BYTES_PER_SUPPORT_PAIR = 2200
BYTES_PER_SUPPORT_PAIR_TERM = 610


def _velocity_ok(instance, attribute, value):
    if callable(value):
        return
    ok = isinstance(value, tuple) and len(value) == 2 and all(
        isinstance(v, (int, float)) and math.isfinite(v) for v in value)
    if not ok:
        raise ValueError(f"{attribute.name} must be two finite numbers or a Python callable "
                         f"X (n, 2) -> v (n, 2) (got {value!r})")



@attrs.frozen
class RKPMSolidConfig:
    """A reproducing-kernel particle body (issue #7)."""

    geometry: GeometryConfig = attrs.field(metadata=meta("shape and spacing (any PD-generator "
                                                         "shape; its cells are the smoothing "
                                                         "cells)"))
    name: str = attrs.field(default="rkpm", metadata=meta("block name suffix (body:<name>)"))
    basis: Literal["linear", "quadratic"] = attrs.field(
        default="linear", metadata=meta("RK basis: linear (3 terms) or quadratic (6 terms)"))
    support_factor: float | None = attrs.field(
        default=None, validator=in_range(1.0, 10.0),
        metadata=meta("kernel support a = support_factor · h; default 2.5 (linear) or 3.0 "
                      "(quadratic)"))
    support: Literal["rectangular", "circular"] = attrs.field(
        default="rectangular",
        metadata=meta("kernel φ(|z1|)φ(|z2|) on a box, or φ(|z|) on a disc"))
    integration: Literal["scni", "scni_subcells"] = attrs.field(
        default="scni_subcells",
        metadata=meta("stabilised conforming nodal integration on each node's cell, or on the "
                      "cell's four quadrants (removes the low-energy modes of nodal "
                      "integration; four material points per node)"))
    unknowns: Literal["nodal", "coefficients"] = attrs.field(
        default="nodal",
        metadata=meta("block unknowns: physical nodal displacements (transformation method, "
                      "exact nodal boundary conditions, no spurious low modes with the lumped "
                      "mass) or the RK coefficients (cheaper, larger stable step)"))
    edge_points: int = attrs.field(
        default=2, validator=in_range(1, 8),
        metadata=meta("Gauss points per smoothing-cell edge"))
    dt_safety: float = attrs.field(
        default=0.85, validator=in_range(1e-6, 1.0),
        metadata=meta("stable time step = dt_safety · (ω·Δt)_lim / ω_max: ω_max by power "
                      "iteration, (ω·Δt)_lim the measured limit of the integrator for the "
                      "scene's ρ∞ and passes (1.17 at ρ∞ = 0.5 with 3 passes)"))
    jitter: float = attrs.field(
        default=0.0, validator=in_range(0.0, 0.4),
        metadata=meta("random node displacement inside its cell, as a fraction of h (studies "
                      "and tests of irregular clouds)"))
    seed: int = attrs.field(default=0, metadata=meta("random seed of the jitter"))
    initial_velocity: tuple[float, float] | collections.abc.Callable = attrs.field(
        default=(0.0, 0.0), validator=_velocity_ok,
        metadata=meta("uniform initial velocity, or (Python) a callable X (n,2) -> (n,2)", "m/s"))
    prescribed_velocity: tuple[VelocityBox, ...] = attrs.field(
        default=(), metadata=meta("boxes of nodes whose RK coefficients move with a fixed "
                                  "velocity (exact for a uniform velocity over the support)"))
    body_force: tuple[float, float] = attrs.field(
        default=(0.0, 0.0), metadata=meta("body force per unit reference volume", "N/m^3"))

    @property
    def support_length_factor(self) -> float:
        if self.support_factor is not None:
            return self.support_factor
        return DEFAULT_SUPPORT[self.basis]

    def bounds(self):
        """Bounding box (lower, upper) of the body in the reference configuration [m]."""
        return self.geometry.bounds()

    def contains(self, points):
        """Whether points (m, 2) lie strictly inside the body's reference shape."""
        return self.geometry.contains(points)

    def estimate_bytes(self) -> int:
        """Memory the built body holds [bytes]: per node, per neighbour in its kernel support,
        a cost that grows with the basis terms, known before the cloud is built."""
        neighbours = lattice_neighbours(self.support_length_factor, self.support == "circular",
                                        closed=False)
        terms = BASIS_TERMS[self.basis]
        per_pair = BYTES_PER_SUPPORT_PAIR + BYTES_PER_SUPPORT_PAIR_TERM * terms
        return int(self.geometry.node_count() * neighbours * per_pair)
