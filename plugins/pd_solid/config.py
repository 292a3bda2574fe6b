"""Scene parameters of the PD solid (frozen attrs; built from TOML by ``core.config.from_mapping``).

Example (TOML)::

    [bodies.bar]
    solid = "pd"
    [bodies.bar.solid_config]
    horizon_factor = 2.5
    support = "rectangular"
    [bodies.bar.solid_config.geometry]
    shape = "rectangle"
    lower = [0.09, 0.085]
    upper = [0.15, 0.115]
    spacing = 0.002
"""

from __future__ import annotations

import collections.abc
import math
from typing import Literal

import attrs
import numpy as np

from blastfsi.core.config import in_range, meta, positive
from blastfsi.plugins.geometry.config import GeometryConfig, VelocityBox, lattice_neighbours


@attrs.frozen
class TractionBox:
    """A traction t [Pa] on the body's edge, carried by the points inside the closed box: each
    gets t · L · V_i / Σ_box V (L the box's longer side), a total force t L per unit thickness."""

    lower: tuple[float, float] = attrs.field(metadata=meta("lower corner", "m"))
    upper: tuple[float, float] = attrs.field(metadata=meta("upper corner", "m"))
    traction: tuple[float, float] = attrs.field(metadata=meta("traction vector", "Pa"))

    def __attrs_post_init__(self):
        if not all(u >= lo for lo, u in zip(self.lower, self.upper)):
            raise ValueError(f"box needs upper >= lower (got lower={self.lower}, "
                             f"upper={self.upper})")

    @property
    def length(self) -> float:
        return max(u - lo for lo, u in zip(self.lower, self.upper))


@attrs.frozen
class Segment:
    """A pre-crack: every bond whose reference segment crosses start–end starts broken."""

    start: tuple[float, float] = attrs.field(metadata=meta("first end", "m"))
    end: tuple[float, float] = attrs.field(metadata=meta("second end", "m"))


def _default_support(config) -> str:
    return "circular" if config.model == "bond_based" else "rectangular"


def _velocity_ok(instance, attribute, value):
    if callable(value):
        return
    if not (isinstance(value, tuple) and len(value) == 2
            and all(isinstance(v, float | int) and math.isfinite(v) for v in value)):
        raise ValueError(f"{attribute.name} must be two finite numbers or a Python callable "
                         f"X (n, 2) -> v (n, 2)")


#: memory per node and per bond [bytes] of a built body that has taken a step: fitted to the
#: peak-RSS growth of a 60 × 30 mm bar at h = 0.5 mm with horizons 2.5 h and 5 h (24 and 120
#: bonds), predicting the circular 2.5 h family within 1 % (benchmarks/memory_estimate.py;
#: refitted in session 10, when the bar's measured peak had fallen to 64.6 MiB from 74.8 and
#: the old 850 + 420 per bond overestimated it by 16 %)
BYTES_PER_NODE = 867
BYTES_PER_BOND = 356


@attrs.frozen
class PDSolidConfig:
    """Parameters of a peridynamic body (paper §2.2, formulation-notes §c)."""

    geometry: GeometryConfig = attrs.field(metadata=meta("shape and spacing of the body"))
    name: str = attrs.field(default="pd", metadata=meta("block name suffix (body:<name>)"))
    horizon_factor: float = attrs.field(default=2.5, validator=in_range(1.0, 10.0),
                                        metadata=meta("horizon δ = m·h"))
    rk_order: Literal[1, 2] = attrs.field(
        default=2, metadata=meta("consistency order of the RK gradient (1 linear, 2 quadratic)"))
    update: Literal["semi_lagrangian", "total_lagrangian"] = attrs.field(
        default="semi_lagrangian",
        metadata=meta("semi-Lagrangian (current-configuration weights, default) or total-"
                      "Lagrangian (reference weights, F from displacements)"))
    kernel_frame: Literal["current", "reference"] = attrs.field(
        default="current",
        metadata=meta("semi_lagrangian: evaluate the kernel ω on current bonds (notes §c.5) or "
                      "on reference bonds (families never lose bonds to stretch, objective for "
                      "rectangular support)"))
    model: Literal["correspondence", "bond_based"] = attrs.field(
        default="correspondence",
        metadata=meta("RK-PD correspondence with bond-associative stabilisation, or the "
                      "bond-based PMB model (cheap; Poisson ratio fixed at 1/4)"))
    critical_stretch: float | None = attrs.field(
        default=None, validator=positive,
        metadata=meta("critical stretch s0 (bonds break when s > s0; correspondence: beside "
                      "its damage model, if any); none = no breaking"))
    fracture_energy: float | None = attrs.field(
        default=None, validator=positive,
        metadata=meta("fracture energy G0; s0 is calibrated to the family so that breaking "
                      "every bond across a straight crack takes G0 (instead of critical_stretch; "
                      "correspondence: the energy its pairs hold, their kernel-weighted shares "
                      "of the strain energy)", "J/m^2"))
    fracture_energy_cut: Literal["axis", "mean"] = attrs.field(
        default="axis",
        metadata=meta("fracture_energy: the crack s0 is calibrated on: along the grid's axis "
                      "(the family's cheapest cut) or the mean over crack directions "
                      "(docs/verification/fracture.md §C.9)"))
    support: Literal["rectangular", "circular"] = attrs.field(
        default=attrs.Factory(_default_support, takes_self=True),
        metadata=meta("family shape: |ξ_k| ≤ δ per direction (the paper's; the correspondence "
                      "default) or |ξ| ≤ δ (the bond-based default: its lattice is isotropic "
                      "to 0.6 %, the rectangular one to 3.6 %, docs/verification/fracture.md)"))
    dt_safety: float = attrs.field(
        default=0.35, validator=in_range(1e-6, 10.0),
        metadata=meta("stable time step = dt_safety · h / c_p"))
    moment_rtol: float = attrs.field(
        default=1e-6, validator=in_range(0.0, 1.0),
        metadata=meta("eigenvalues of the moment matrix below moment_rtol·δ^d are dropped "
                      "(truncated SVD)"))
    damaged_family_ratio: float = attrs.field(
        default=0.01, validator=in_range(0.0, 1.0),
        metadata=meta("correspondence: once a family has lost bonds, a direction of its "
                      "moment matrix is kept only where its eigenvalue is at least this "
                      "fraction of the smallest one of the point's intact family, so a damaged "
                      "family that rests on weak bonds falls back to the linear basis or a "
                      "gradient along its span (0.01: docs/verification/fracture.md §C.6, the "
                      "default since §C.8; 0: off, moment_rtol alone, the default before)",
                      absent=0.0))
    free_point_fraction: float = attrs.field(
        default=0.95, validator=in_range(0.0, 1.0),
        metadata=meta("a point with more than this fraction of its bonds broken is free: its "
                      "remaining bonds break too"))
    initial_velocity: tuple[float, float] | collections.abc.Callable = attrs.field(
        default=(0.0, 0.0), validator=_velocity_ok,
        metadata=meta("uniform initial velocity, or (Python) a callable X (n,2) -> (n,2)", "m/s"))
    prescribed_velocity: tuple[VelocityBox, ...] = attrs.field(
        default=(), metadata=meta("boxes of points with a fixed velocity"))
    tractions: tuple[TractionBox, ...] = attrs.field(
        default=(), metadata=meta("edge tractions, each carried by the points of a box"))
    body_force: tuple[float, float] = attrs.field(
        default=(0.0, 0.0), metadata=meta("body force per unit reference volume", "N/m^3"))
    precracks: tuple[Segment, ...] = attrs.field(
        default=(), metadata=meta("segments whose crossing bonds start broken (notches)"))

    def __attrs_post_init__(self):
        if self.fracture_energy is not None and self.critical_stretch is not None:
            raise ValueError("give critical_stretch or fracture_energy, not both (the critical "
                             "stretch follows from the fracture energy)")
        if self.fracture_energy_cut != "axis" and self.fracture_energy is None:
            raise ValueError("fracture_energy_cut calibrates s0 from fracture_energy; give "
                             "fracture_energy, or leave fracture_energy_cut out")

    @property
    def delta(self) -> float:
        """The horizon δ [m] (from the geometry's spacing; a mesh without spacing: None)."""
        if self.geometry.spacing is None:
            return None
        return self.horizon_factor * self.geometry.spacing

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Bounding box (lower, upper) of the body in the reference configuration [m]."""
        return self.geometry.bounds()

    def contains(self, points):
        """Whether points (m, 2) lie strictly inside the body's reference shape."""
        return self.geometry.contains(points)

    def estimate_bytes(self) -> int:
        """Memory the built body holds [bytes]: per node, and per bond of its family (the
        lattice neighbours within the horizon), known before the cloud is built."""
        bonds = lattice_neighbours(self.horizon_factor, self.support == "circular") - 1
        return int(self.geometry.node_count() * (BYTES_PER_NODE + BYTES_PER_BOND * bonds))
