"""Configuration of the IGA compressible-flow background solver (the ``[background]`` table).

Example (TOML)::

    [background]
    type = "iga_fluid"
    lower = [0.0, 0.0]
    upper = [0.2, 0.2]
    elements = [40, 40]
    degree = 2
    gas = { type = "ideal", gamma = 1.4, R = 287.05 }
    ambient = { p = 101325.0, T = 288.15 }
    boundaries = { left = "slip", right = "slip", bottom = "slip", top = "slip" }
    [[background.regions]]
    shape = "disc"
    center = [0.05, 0.1]
    radius = 0.01
    p = 5e8
    T = 3000.0

Boundary kinds (``boundaries``, shared with every flow background: plugins/flow/config.py), as
this solver imposes them:

* ``slip``: wall, normal velocity held at zero strongly (``block.fixed``);
* ``outflow``: natural, nothing imposed (zero-gradient extrapolation of the flux). Well posed
  where the flow leaves; where gas enters through it, the inflow side has no data and small
  perturbations grow unless discontinuity capturing damps them — use ``farfield``;
* ``farfield``: weak characteristic condition, incoming waves carry the ``farfield`` state
  (default: the ambient state), outgoing waves leave (non-reflecting to first order);
* ``inflow``: p, u, T held at ``inflow`` strongly (supersonic inflow).
"""

from __future__ import annotations

from typing import Literal

import attrs
import numpy as np

from blastfsi.core.config import ComponentSpec, component_field, in_range, non_negative, positive
from blastfsi.plugins.flow import config as flow
from blastfsi.plugins.flow.config import Boundaries, GasState, Region

#: memory per quadrature point and per control point [bytes] of a built solver that has taken a
#: step: fitted to the peak-RSS growth at degrees 1, 2, 3 on 80 × 80 elements (within 3 %;
#: benchmarks/memory_estimate.py, docs/benchmarks/memory_estimate.md)
BYTES_PER_QUADRATURE_POINT = 1200
BYTES_PER_CONTROL_POINT = 3300

#: the fields a probe can sample (``IGAFluid.probe``)
PROBE_FIELDS = ("p", "u1", "u2", "T", "rho", "speed", "mach", "e", "u")


@attrs.frozen
class Stabilization:
    """SUPG and discontinuity-capturing options (formulation-notes §a.4–a.5)."""

    tau: Literal["direct", "scalar", "none"] = attrs.field(
        default="direct", metadata={"doc": "SUPG τ: direct matrix (Denman–Beavers), scalar, none"})
    tau_iterations: int = attrs.field(default=10, validator=positive,
                                      metadata={"doc": "Denman–Beavers iterations (at most)"})
    dc: Literal["yzb", "residual", "none"] = attrs.field(
        default="yzb", metadata={"doc": "discontinuity capturing: YZβ, residual-based, none"})
    yzb_scale: float = attrs.field(default=1.0, validator=non_negative,
                                   metadata={"doc": "multiplier of the YZβ viscosity"})
    c_dc: float = attrs.field(default=2.5, validator=non_negative,
                              metadata={"doc": "C_DC of the residual-based DC"})
    k_cap: bool = attrs.field(default=False, metadata={
        "doc": "cap the DC viscosity ν (off by default: every cap tried loses positivity at "
               "the first step of a 5000:1 blast; docs/verification/fluid.md §2)"})
    cap: Literal["k_cap", "explicit"] = attrs.field(
        default="k_cap",
        metadata={"doc": "which cap: the explicit-diffusion bound cap_factor/(Δt(1/hx²+1/hy²))"
                         " or cap_factor·sqrt(uᵀG⁻¹u + c² tr G⁻¹) (notes §a.5)"})
    cap_factor: float = attrs.field(default=1.0, validator=positive,
                                    metadata={"doc": "multiplier of the cap"})
    limiter: bool | Literal["auto"] = attrs.field(default="auto", metadata={
        "doc": "bound-preserving, conservative correction of every pass and step: where an "
               "iterate leaves its bounds (ρ, ρe ≥ limiter_bound × the neighbours' smallest, ρ, "
               "E ≤ (1 + limiter_slack) × their largest, of the step's start and of a "
               "low-order graph-viscosity update), pair fluxes towards that update are limited "
               "(docs/verification/fluid.md §5). \"auto\" (default) turns it on for the ideal "
               "gas and off for any other gas, true asks for it (refused for another gas), false "
               "turns it off. Under a penalty coupling the control points its drag acts on are "
               "left unbounded in the passes and held to a positivity floor at the accepted "
               "step (fluid.md §5, \"Penalty sources\"). A step "
               "it does not act in is bit for bit the step without it; a step it has to act in "
               "at a Courant number above 1 stops the run"})
    limiter_bound: float = attrs.field(default=0.1, validator=in_range(1e-3, 1.0), metadata={
        "doc": "κ: the limited step keeps ρ and ρe at least κ × the smallest over each control "
               "point's neighbours"})
    limiter_slack: float = attrs.field(default=0.1, validator=in_range(0.0, 1.0), metadata={
        "doc": "the upper bounds' slack over the neighbours' largest ρ and E; 0.01 acts in "
               "smooth flow (vortex error +40 %; docs/verification/fluid.md §5)"})


@attrs.frozen
class IGAFluidConfig:
    """The IGA compressible-flow solver on a rectangle (open uniform knot vectors)."""

    lower: tuple[float, float] = attrs.field(default=(0.0, 0.0),
                                             metadata={"doc": "domain lower corner", "units": "m"})
    upper: tuple[float, float] = attrs.field(default=(1.0, 1.0),
                                             metadata={"doc": "domain upper corner", "units": "m"})
    elements: tuple[int, int] = attrs.field(default=(20, 20),
                                            metadata={"doc": "knot spans (nx, ny)"})
    degree: int = attrs.field(default=2, validator=in_range(1, 4),
                              metadata={"doc": "spline degree p (1..4), C^{p-1}"})
    weights: tuple[float, ...] | None = attrs.field(
        default=None, eq=False,
        metadata={"doc": "NURBS weights per control point, A = ix + (nx+p) iy (None: B-splines)"})
    quadrature: int | None = attrs.field(default=None, validator=positive,
                                         metadata={"doc": "Gauss points per direction (p+1)"})
    gas: ComponentSpec = component_field("gas", "ideal",
                                         "gas model table: type = 'ideal', ... (default ideal)")
    ambient: GasState = flow.ambient_field()
    regions: tuple[Region, ...] = flow.regions_field()
    boundaries: Boundaries = flow.boundaries_field()
    inflow: GasState | None = flow.exterior_state_field("state held on inflow sides")
    farfield: GasState | None = flow.farfield_field()
    farfield_epsilon: float = attrs.field(default=0.1, validator=positive,
                                          metadata={"doc": "ε/c of the smooth |B| in the "
                                                           "farfield flux"})
    stabilization: Stabilization = attrs.field(factory=Stabilization,
                                               metadata={"doc": "SUPG and DC options"})
    inertia: Literal["conservative", "quasi_linear"] = attrs.field(
        default="conservative",
        metadata={"doc": "inertia term: the generalized-α rate of U at α_m (conserves ∫U for "
                         "a converged step) or the paper's quasi-linear A0(Y) Ẏ"})
    cfl: float = attrs.field(default=0.5, validator=positive,
                             metadata={"doc": "CFL number of stable_dt"})
    mu: float = attrs.field(default=0.0, validator=non_negative,
                            metadata={"doc": "dynamic viscosity", "units": "Pa s"})
    kappa: float = attrs.field(default=0.0, validator=non_negative,
                               metadata={"doc": "thermal conductivity", "units": "W/(m K)"})
    ic_quadrature: int = attrs.field(default=6, validator=in_range(1, 16),
                                     metadata={"doc": "Gauss points per direction for the "
                                                      "initial projection"})

    def __attrs_post_init__(self):
        nx, ny = self.elements
        if not (isinstance(nx, int) and isinstance(ny, int) and nx >= 1 and ny >= 1):
            raise ValueError(f"elements must be two whole numbers >= 1 (got {self.elements})")
        if self.weights is not None:
            n_ctrl = (nx + self.degree) * (ny + self.degree)
            w = np.asarray(self.weights, float)
            if w.shape != (n_ctrl,):
                raise ValueError(f"weights must hold one value per control point, "
                                 f"(nx+p)(ny+p) = {n_ctrl} (got {w.size})")
            if not np.all(np.isfinite(w) & (w > 0)):
                raise ValueError("weights must be positive and finite")
        flow.check_flow_domain(self)

    #: the fields a probe can sample (checked by the scene before a run)
    probe_fields = PROBE_FIELDS

    def estimate_bytes(self) -> int:
        """Memory the built solver holds [bytes], from the grid alone: per quadrature point its
        basis tables and work arrays, per control point the block's levels and lumped tangent
        (known before anything is allocated; the scene refuses what will not fit)."""
        nx, ny = self.elements
        q = self.n_quadrature
        n_ctrl = (nx + self.degree) * (ny + self.degree)
        return int(nx * ny * q * q * BYTES_PER_QUADRATURE_POINT + n_ctrl * BYTES_PER_CONTROL_POINT)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper corners (2,) of the domain [m]."""
        return np.asarray(self.lower, float), np.asarray(self.upper, float)

    @property
    def n_quadrature(self) -> int:
        return self.quadrature or (self.degree + 1)
