"""Volumetric penalty coupling (paper Eq. 21–23) and its damage-weighted variant.

Both sides keep their unknowns. On each solid point P, with v^f_P = Σ_A N_A(x_P) v_A the
background velocity and v^s_P the solid's, both at the α_f level::

    C_P   = β E Δt / h²  × (1 − min(d_P, cap))   (damaged penalty only)       [kg m⁻³ s⁻¹]
    f_P   = C_P (v^f_P − v^s_P) V_P                 force on the solid            [N]
    R_A^mom += Σ_P N_A(x_P) f_P                     (fluid feels −f)
    R_P     = m_P a_P − F_P^int − f_P

The fluid is integrated over the whole domain (Eq. 21), including the fictitious fluid under the
solid. The drag f is stiff on the fictitious fluid (ρ_f ≪ ρ_s): explicitly it is stable only for
Δt ≲ h √(1.9 ρ_f / (β E)) (formulation-notes §f). With ``implicit_drag`` (the default) its velocity
derivative enters both lumped left-hand sides — Σ_P N_A C_P V_P on the fluid velocity rows and
C_P V_P on the solid's — which removes that limit. The quadrature weight is the reference volume
V_P; the force acts on the momentum rows only, as in the paper (Ỹ has no p, T slots).
"""

from __future__ import annotations

import numpy as np

from blastfsi.core.blocks import DtLimit, Tangent
from blastfsi.core.errors import InstabilityError

from .base import CoupledSystem, CouplingBase
from .config import PenaltyConfig

#: corrector contraction bound of the explicit drag with v^f at the α_f level (notes §f)
EXPLICIT_DRAG_LIMIT = 1.9
#: bound on β (c_E Δt/h)² = Δt C_pen/ρ_s with the semi-implicit drag: the fluid and solid blocks
#: are solved separately in each pass, and past ≈ 2.5–3.5 (measured for β = 100 and 1000,
#: docs/verification/coupling.md) the passes no longer converge; 2 keeps a margin
SEMI_IMPLICIT_DRAG_LIMIT = 2.0


class PenaltySystem(CoupledSystem):
    def __init__(self, config: PenaltyConfig, background, solids, rho_inf: float):
        super().__init__(background, solids, rho_inf)
        self.config = config
        self.blocks = [background.block] + [s.block for s in solids]
        n_ctrl, n_fields = background.block.shape
        self._fluid_drag = np.zeros((n_ctrl, n_fields))
        self._solid_mass = [np.repeat(s.masses[:, None], s.dim, axis=1) for s in solids]
        self._solid_drag = [np.zeros(s.block.shape) for s in solids]
        self._internal = [np.zeros(s.block.shape) for s in solids]
        self._cv = [np.zeros(s.block.shape[0]) for s in solids]
        self._spacing = [config.spacing or s.spacing for s in solids]
        self.last_dt = None
        self._drag_limit: DtLimit | None = None
        self._lower, self._upper = (np.asarray(v, float) for v in background.bounds())

    def penalty_coefficient(self, i: int, dt: float) -> np.ndarray:
        """C_P (n,) [kg m⁻³ s⁻¹] of body i for the step Δt."""
        solid = self.solids[i]
        c = self.config.beta * solid.youngs_modulus * dt / self._spacing[i] ** 2
        weight = np.ones(solid.block.shape[0])
        if self.config.damage_weighted:
            weight -= np.minimum(solid.damage(), self.config.damage_cap)
        return c * weight

    def evaluate(self, t: float, dt: float) -> dict[str, Tangent]:
        fluid = self.background
        tan_f = fluid.residual_into(t, dt)
        res_f = fluid.block.residual
        vel_f = fluid.block.qa[0][:, self.vel]
        self._fluid_drag[...] = 0.0
        tangents = {}
        for i, (solid, tr) in enumerate(zip(self.solids, self.transfers)):
            tr.update(solid.positions(level=True), t)
            cv = self._cv[i]
            np.multiply(self.penalty_coefficient(i, dt), solid.volumes, out=cv)
            cv[~tr.inside] = 0.0
            force = self.fsi_force[i]
            np.subtract(tr.interpolate(vel_f), solid.block.qa[1], out=force)
            force *= cv[:, None]
            res_f[:, self.mom] += tr.distribute(force)
            # Lumped drag derivative on the fluid: row sums of Πᵀ diag(C V) Π = Πᵀ (C V).
            drag_rows = tr.distribute(cv[:, None])[:, 0]
            for v in self.vel:
                self._fluid_drag[:, v] += drag_rows

            block = solid.block
            solid.internal_force_into(t, dt, self._internal[i])
            np.multiply(self._solid_mass[i], block.qa[2], out=block.residual)
            block.residual -= self._internal[i]
            block.residual -= force
            block.residual[block.fixed] = 0.0
            self._solid_drag[i][...] = cv[:, None]
            drag = self._solid_drag[i] if self.config.implicit_drag else None
            tangents[block.name] = Tangent(by_order=[None, drag, self._solid_mass[i]])
        res_f[fluid.block.fixed] = 0.0
        drag_f = self._fluid_drag if self.config.implicit_drag else None
        if tan_f.by_order[0] is not None:
            raise NotImplementedError("a background tangent with ∂R/∂Y is not combined yet")
        tangents[fluid.block.name] = Tangent(by_order=[drag_f, tan_f.by_order[1]])
        self.last_dt = dt
        return tangents

    def drag_limit(self) -> DtLimit | None:
        """The penalty's own step limit: explicit drag on the fictitious fluid,
        Δt ≲ h √(1.9 ρ_f / (β E)); semi-implicit drag, β (c_E Δt/h)² ≤ 2 on the solid."""
        if self.config.implicit_drag:
            limits = []
            for i, solid in enumerate(self.solids):
                rho_s = solid.masses.sum() / solid.volumes.sum()
                c_e = np.sqrt(solid.youngs_modulus / rho_s)
                dt = self._spacing[i] / c_e * np.sqrt(SEMI_IMPLICIT_DRAG_LIMIT / self.config.beta)
                limits.append(DtLimit(dt, f"penalty drag stiffness on body "
                                          f"{self.solid_names[i]!r} (beta (c_E dt/h)^2 <= 2)"))
            return min(limits)
        limits = []
        for i, solid in enumerate(self.solids):
            x = solid.positions()
            inside = np.all((x >= self._lower) & (x <= self._upper), axis=1)
            if not inside.any():
                continue
            rho_min = float(np.min(self.background.density_at(x[inside])))
            dt = self._spacing[i] * np.sqrt(EXPLICIT_DRAG_LIMIT * rho_min /
                                            (self.config.beta * solid.youngs_modulus))
            limits.append(DtLimit(dt, f"explicit penalty drag on the fictitious fluid "
                                      f"(body {self.solid_names[i]!r})"))
        return min(limits) if limits else None

    def stable_dt(self) -> list[DtLimit]:
        limits = super().stable_dt()
        # Kept from the last good state: after a blow-up the density is no longer meaningful.
        drag = self.drag_limit()
        if drag is not None:
            self._drag_limit = drag
        return limits + ([drag] if drag is not None else [])

    def explain_instability(self, err, dt: float):
        drag = self._drag_limit
        if drag is None or dt <= drag.dt:
            return err
        return InstabilityError(
            err.what, step=err.step, time=err.time, where=err.where, dt=dt, stable_dt=drag.dt,
            hint=f"the {drag.reason} needs dt <= {drag.dt:.3g} s; lower time.dt"
                 + ("" if self.config.implicit_drag else " or set coupling.implicit_drag = true"))


class PenaltyCoupling(CouplingBase):
    """The volumetric penalty (``penalty``; ``damaged_penalty`` with a DamagedPenaltyConfig)."""

    system_class = PenaltySystem

    @property
    def requires_damage(self) -> bool:
        return self.config.damage_weighted
