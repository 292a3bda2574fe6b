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
derivative k_P = α_f γ Δt C_P V_P is carried into the lumped left-hand sides and the two sides are
solved together in each pass, by condensing the solid's velocity increment out of the drag
(``solve_increments``)::

    solid:  (s + k) Δv^s = −R_s + k Π Δv^f,             s = α_m m_P
    fluid:  (M̃ + Πᵀ k s/(s+k)) Δv^f = −R_f − Πᵀ (k/(s+k)) R_s     (lumped by row sums)

Row-sum lumping keeps sums, so after every pass the momentum residuals of fluid and solid sum to
zero: the momentum that the drag exchanges is conserved to round-off at every step, whatever the
number of passes. Solving the blocks one by one (the plain semi-implicit treatment) leaks the
cross terms −Σ k (Δv^s + Π Δv^f) of the last pass: measured 10 % of the exchanged momentum over
200 steps of a blast-loaded plate with 3 passes, 2 % with 6.

``quadrature = "cells"`` integrates the drag over each node's cell of side h_s by Simpson's
3 × 3 rule (:func:`cell_rule`) instead of at the node: 9 points x_P + h_s o_j with weights
V_P w_j, all moving with the node's velocity, so f_P = Σ_j C V_P w_j (v^f(x_Pj) − v^s_P); the
condensation above then runs over the points with k_P = Σ_j k_Pj per node. Measured on the free
piston it changes the leak by 5–10 % (docs/verification/free_piston.md).

The quadrature weight is the reference volume V_P; the force acts on the momentum rows only, as
in the paper (Ỹ has no p, T slots). Then the drag changes the fluid's momentum but not its total
energy, so its work on the gas, −f·v^f, comes out of the gas's internal energy, and the solid's
gain f·v^s is made from nothing. ``energy_exchange`` adds to the energy row either the power the
drag gives the solid (``conservative``: total energy is conserved up to the last pass's drag
change, which moves the solid but not the energy row; the gas is heated by the dissipation
C|v^f − v^s|² V) or its work on the gas (``kinetic``: the gas's internal energy is
left alone, the dissipation is dropped)::

    R_A^energy += Σ_P N_A(x_P) f_P·v_P,    v = v^s (conservative) or v^f (kinetic)

Measured in docs/verification/coupling.md §6: debris at km/s dragging gas (the brittle cylinder's
plain penalty) drains the gas's internal energy to a negative pressure in the paper's form; the
conservative form heats the fictitious gas under the ring until a point inverts.

``kinetic_lumped`` books the kinetic energy at the control points instead: each gets v_A times
the momentum the coupling adds to its rows (the drag and the condensation's share of the
bodies' residual), and the implicit drag's tangent gets the matching energy-row entries
v_A,j D_A,j under the velocity columns (dense 4 × 4 blocks), so that the lumped update, its
linearised drag change included, moves each control point's temperature only by the fluid's own
terms (``kinetic`` books the evaluated drag at the bodies' points, which the last pass's
change escapes). The drag's dissipation Σ_q C V |Π v^f − v^s|² of the last evaluation leaves
the system: it is booked (``dissipated``) and added back to the budget's energy total. Measured
on the free piston, where the paper's form heats the gas the drag holds in the slab 4–5 × and
``kinetic`` leaves the energy budget open (−5.84 J/m at level 1) and stops at level 2:
docs/verification/free_piston.md §10.

``fictitious_state = "extend"`` (opt-in) lands the p, T of the control points whose basis lies
mostly in the bodies on the strong coupling's target after each pass's joint solve, and books
what that adds to mass and energy: coupling/penalty_fill.py, docs/verification/free_piston.md
§11.
"""

from __future__ import annotations

import numpy as np

from blastfsi.core.blocks import DtLimit, Tangent
from blastfsi.core.budget import AlphaImpulse
from blastfsi.core.errors import InstabilityError, SceneError
from blastfsi.core.levels import StepLevels
from blastfsi.core.linalg import solve_lumped_into
from blastfsi.core.state import load_state_into

from .base import CoupledSystem, CouplingBase, project_onto_gas
from .config import PenaltyConfig
from .penalty_fill import PenaltyFill
from .penalty_kernels import (
    add_momentum_change_into,
    body_residual_into,
    condense_into_fluid,
    dissipation,
    distribute_add_into,
    drag_into,
    kinetic_rows_into,
    kinetic_tangent_into,
    solid_increments_into,
)
from .transfer import PointTransfer

#: corrector contraction bound of the explicit drag with v^f at the α_f level (notes §f)
EXPLICIT_DRAG_LIMIT = 1.9


class PenaltySystem(CoupledSystem):
    no_substeps_reason = "a body sub-cycles in the multi-rate penalty system (multirate.py)"

    def __init__(self, config: PenaltyConfig, background, solids, levels: StepLevels):
        super().__init__(background, solids, levels, config.overlap,
                         config.capturing_in_bodies, config.capturing_margin,
                         config.supg_in_bodies)
        if config.energy_exchange != "none" and background.energy_row is None:
            raise SceneError("coupling.energy_exchange", f"the background "
                             f"{type(background).__name__} has no energy equation to exchange with",
                             hint='set coupling.energy_exchange = "none"')
        config.check_substeps(levels.substeps)
        self.config = config
        self.blocks = [background.block] + [s.block for s in solids]
        n_ctrl, n_fields = background.block.shape
        self._fluid_drag = np.zeros((n_ctrl, n_fields))
        self._sourced = np.zeros(n_ctrl, dtype=bool)     # the rows the drag acts on
        self._solid_mass = [np.repeat(s.masses[:, None], s.dim, axis=1) for s in solids]
        self._solid_drag = [np.zeros(s.block.shape) for s in solids]
        self._undamaged = [np.ones(s.block.shape[0]) for s in solids]
        self._internal = [np.zeros(s.block.shape) for s in solids]
        self._force_update = [np.zeros(s.block.shape) for s in solids]  # k (Π Δv^f − Δv^s)
        self._spacing = [config.spacing or s.spacing for s in solids]
        # the drag's quadrature points: n_sub per solid point, q = P n_sub + j
        self._offsets, self._fractions = cell_rule(config.quadrature, background.dim)
        n_sub = len(self._fractions)
        self.transfers = [PointTransfer(background, name, n_sub * s.block.shape[0])
                          for name, s in zip(self.solid_names, solids)]
        self._cv = [np.zeros(n_sub * s.block.shape[0]) for s in solids]
        # Π v^f and the drag at the quadrature points
        self._fluid_velocity = [np.zeros((n_sub * s.block.shape[0], s.dim)) for s in solids]
        self._drag_q = [np.zeros((n_sub * s.block.shape[0], s.dim)) for s in solids]
        self.last_dt = None
        self._drag_limit: DtLimit | None = None
        self._work: dict = {}
        # the fluid's momentum rows and velocity columns, and scratch sums Πᵀ(...) (n_ctrl, d)
        # and (n_ctrl,) for the loops of coupling/penalty_kernels.py
        self._mom_vel = (np.array(self.mom, dtype=np.int64), np.array(self.vel, dtype=np.int64))
        self._condense_sums = (np.zeros((n_ctrl, len(self.mom))), np.zeros(n_ctrl))
        # Σ m Δv of the bodies in a pass, and a body's share (_report_fluid_increment)
        self._bodies_momentum = (np.zeros(background.dim), np.zeros(background.dim))
        self._lower, self._upper = (np.asarray(v, float) for v in background.bounds())
        # "kinetic_lumped": the drag's dense ∂R/∂Y (its energy row follows the momentum rows)
        # and the dissipation it books out of the system (the budget's energy)
        lumped = config.energy_exchange == "kinetic_lumped"
        self._kinetic_tangent = np.zeros((n_ctrl, n_fields, n_fields)) if lumped else None
        self.dissipated = AlphaImpulse(levels, 1) if lumped else None
        self._fill = None
        if config.fictitious_state == "extend":  # with the implicit drag (PenaltyConfig)
            self._fill = PenaltyFill(background, levels, self._fractions)
        if config.initial_projection == "gas_only":
            # the straddling points start with the gas's state, not a mix with the body's
            # painted region (the free piston: docs/verification/free_piston.md §9)
            project_onto_gas(background, self.solids, "coupling.initial_projection", "gas_only",
                             "painted")

    def _penalty_scale(self, i: int, dt: float) -> float:
        """β E Δt / h² of body i [kg m⁻³ s⁻¹]: C_P of an undamaged point (C_P = that times
        :meth:`_penalty_weight`)."""
        return self.config.beta * self.solids[i].youngs_modulus * dt / self._spacing[i] ** 2

    def _penalty_weight(self, i: int) -> np.ndarray:
        """1 − min(d_P, cap) (n,) with the damaged penalty, else ones (kept, not rebuilt)."""
        if not self.config.damage_weighted:
            return self._undamaged[i]
        return 1.0 - np.minimum(self.solids[i].damage(), self.config.damage_cap)

    def evaluate(self, t: float, dt: float) -> dict[str, Tangent]:
        fluid = self.background
        self.mask_capturing()
        # the fluid's residual runs beside the solids' forces: neither reads what the other writes
        pending = self.overlap.submit(fluid.residual_into, t, dt)
        try:
            tangents = {block: self._solid_residual(i, t, dt)
                        for i, block in enumerate(self.solid_names)}
        finally:
            tan_f = self.overlap.finish(pending)
        res_f = fluid.block.residual
        self._fluid_drag[...] = 0.0
        exchange = self.config.energy_exchange
        n_sub = len(self._fractions)
        mom, vel = self._mom_vel
        sums, _ = self._condense_sums
        y_f = self.background.block.qa[0]
        for i, tr in enumerate(self.transfers):
            distribute_add_into(tr.idx, tr.val, self._drag_q[i], mom, sums, res_f)
            if exchange == "kinetic_lumped":  # sums: the drag's momentum at the points
                kinetic_rows_into(sums, y_f, vel, self.background.energy_row, res_f)
            elif exchange != "none":  # the power of −f on the gas, at the solid's or gas's velocity
                v = (np.repeat(self.stepped[i].block.qa[1], n_sub, axis=0)
                     if exchange == "conservative" else self._fluid_velocity[i])
                power = np.einsum("pd,pd->p", self._drag_q[i], v)
                res_f[:, self.background.energy_row] += tr.distribute(power[:, None])[:, 0]
            # Lumped drag derivative on the fluid: row sums of Πᵀ diag(C V) Π = Πᵀ (C V).
            distribute_add_into(tr.idx, tr.val, self._cv[i][:, None], vel, sums,
                                self._fluid_drag)
        fluid.constrain(res_f)
        # the drag's (and its energy's) rows: a limiter must leave them to it
        np.not_equal(self._fluid_drag[:, vel[0]], 0.0, out=self._sourced)
        fluid.mark_source_points(self._sourced)
        drag_f = self._fluid_drag if self.config.implicit_drag else None
        if drag_f is not None and self._kinetic_tangent is not None:
            drag_f = self._kinetic_tangent
            kinetic_tangent_into(self._fluid_drag, y_f, vel, self.background.energy_row, drag_f)
        if tan_f.by_order[0] is not None:
            raise NotImplementedError("a background tangent with ∂R/∂Y is not combined yet")
        tangents[fluid.block.name] = Tangent(by_order=[drag_f, tan_f.by_order[1]])
        self.last_dt = dt
        return tangents

    def _solid_residual(self, i: int, t: float, dt: float) -> Tangent:
        """Body i's drag force f (``fsi_force``), its residual and tangent; reads only the
        fluid's unknowns, not its residual. Multi-rate: the body's stand-in, and C_P of the
        body's sub-step Δt / substeps (``coupling/multirate.py``)."""
        solid, tr = self.stepped[i], self.transfers[i]
        x = solid.positions(level=True)
        if len(self._fractions) > 1:  # the cell's points move with their node
            x = (x[:, None, :] + self._spacing[i] * self._offsets[None]).reshape(-1, x.shape[1])
        tr.update(x, t)
        block = solid.block
        drag_into(self._penalty_scale(i, dt / self.levels.substeps), self._penalty_weight(i),
                  solid.volumes, self._fractions, tr.inside, tr.idx, tr.val,
                  self.background.block.qa[0], self._mom_vel[1], block.qa[1], self._cv[i],
                  self._fluid_velocity[i], self._drag_q[i], self.stepped_force[i],
                  self._solid_drag[i])
        self._force_update[i][...] = 0.0  # the explicit drag's force is the evaluated one
        solid.internal_force_into(t, dt, self._internal[i])
        body_residual_into(self._solid_mass[i], block.qa[2], self._internal[i],
                           self.stepped_force[i], block.fixed, block.residual)
        drag = self._solid_drag[i] if self.config.implicit_drag else None
        return Tangent(by_order=[None, drag, self._solid_mass[i]])

    def solve_increments(self, tangents, dt, levels, deltas) -> bool:
        """Solve fluid and solids together, condensing the drag (see the module docstring)."""
        if not self.config.implicit_drag:
            return False
        c = levels.alpha_f * levels.gamma * dt
        fluid = self.background.block
        res_f = fluid.residual
        drag = self._fluid_drag  # the array the fluid's tangent holds: rebuilt condensed
        drag[...] = 0.0
        mom, vel = self._mom_vel
        y_f = self.background.block.qa[0]
        for i, (solid, tr) in enumerate(zip(self.stepped, self.transfers)):
            condense_into_fluid(c, levels.alpha_m, self._cv[i], self._solid_drag[i],
                                self._solid_mass[i], solid.block.residual, solid.block.fixed,
                                tr.idx, tr.val, mom, vel, res_f, drag, *self._condense_sums)
            if self._kinetic_tangent is not None:  # the condensed momentum's kinetic energy
                kinetic_rows_into(self._condense_sums[0], y_f, vel, self.background.energy_row,
                                  res_f)
        if self._kinetic_tangent is not None:
            kinetic_tangent_into(drag, y_f, vel, self.background.energy_row,
                                 self._kinetic_tangent)
        self.background.constrain(res_f)
        solve_lumped_into(fluid, tangents[fluid.name], dt, levels, deltas[fluid.name],
                          self._work)
        if self._fill is not None:
            # the backgrounds' masses are dense 4 × 4 blocks: the solve kept its left side
            self._fill.replace_increments(self.transfers, self.stepped, self._work["lhs"],
                                          levels.gamma * dt, deltas[fluid.name])
        for i, (solid, tr) in enumerate(zip(self.stepped, self.transfers)):
            solid_increments_into(c, levels.alpha_m, self._cv[i], self._solid_drag[i],
                                  self._solid_mass[i], solid.block.residual, solid.block.fixed,
                                  tr.idx, tr.val, deltas[fluid.name], vel,
                                  deltas[solid.block.name], self._force_update[i])
        self._report_fluid_increment(deltas, levels.gamma * dt)
        return True

    def after_pass(self, t: float, dt: float) -> None:
        if self._fill is not None:
            self._fill.after_pass()
        super().after_pass(t, dt)

    def _report_fluid_increment(self, deltas, scale: float) -> None:
        """Give the background the coupled solve's increment, its left side and the bodies'
        momentum change in the pass (Σ m_P γΔt Δa_P), so that its limiter can bound its own part
        of the update at the drag's rows, leave the drag's, and book the drag's momentum as
        the bodies' (``BackgroundSolver.split_source_increment``)."""
        bodies, sums = self._bodies_momentum
        bodies[:] = 0.0
        for m, s in zip(self._solid_mass, self.stepped):
            add_momentum_change_into(m, deltas[s.block.name], sums, bodies)
        self.background.split_source_increment(self._work.get("lhs"),
                                               deltas[self.background.block.name], scale,
                                               scale * bodies)

    def accept_step(self, t_new: float, dt: float) -> None:
        """With ``kinetic_lumped``, book the drag's dissipation of the last evaluation (it
        leaves the system: neither the gas nor the bodies get it), then commit."""
        if self.dissipated is not None:
            rate = sum(dissipation(self._drag_q[i], self._fluid_velocity[i],
                                   self.stepped[i].block.qa[1])
                       for i in range(len(self.solids)))
            self.dissipated.add(np.array([rate]), dt)
        if self._fill is not None:
            self._fill.book(dt)
        super().accept_step(t_new, dt)

    def budget_totals(self) -> np.ndarray:
        """Fluid and bodies, and with ``kinetic_lumped`` the energy its drag dissipated."""
        totals = super().budget_totals()
        if self.dissipated is not None:
            totals[-1] += self.dissipated.total[0]
        if self._fill is not None:
            self._fill.take_out_of(totals)
        return totals

    def state_dict(self) -> dict:
        state = super().state_dict()
        if self.dissipated is not None:
            state |= {"coupling/dissipated_rate": self.dissipated.rate.copy(),
                      "coupling/dissipated_total": self.dissipated.total.copy()}
        if self._fill is not None:
            state |= self._fill.state_dict()
        return state

    def load_state_dict(self, state: dict) -> None:
        super().load_state_dict(state)
        if self.dissipated is not None and "coupling/dissipated_rate" in state:
            load_state_into(state, {"coupling/dissipated_rate": self.dissipated.rate,
                                    "coupling/dissipated_total": self.dissipated.total},
                            "penalty coupling", exact=False)
        if self._fill is not None and "coupling/extension_rate" in state:
            load_state_into(state, self._fill.arrays(), "penalty coupling", exact=False)

    def complete_forces(self, dt: float) -> None:
        """Add the last update's drag change k (Π Δv^f − Δv^s): then m a_αm = F^int + f."""
        for force, update in zip(self.stepped_force, self._force_update):
            force += update

    def drag_limit(self) -> DtLimit | None:
        """The explicit drag's step limit on the fictitious fluid, Δt ≲ h √(1.9 ρ_f / (β E));
        None with the implicit drag, whose condensed solve has no limit of its own (measured
        stable to β (c_E Δt/h)² = 6.4e3, docs/verification/penalty_limits.md)."""
        if self.config.implicit_drag:
            return None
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
            hint=f"the {drag.reason} needs dt <= {drag.dt:.3g} s; lower time.dt or set "
                 "coupling.implicit_drag = true")


class PenaltyCoupling(CouplingBase):
    """The volumetric penalty (``penalty``; ``damaged_penalty`` with a DamagedPenaltyConfig)."""

    @property
    def system_class(self) -> type:
        """:class:`PenaltySystem`; with ``levels.substeps`` > 1 the multi-rate one."""
        if self.levels.substeps == 1:
            return PenaltySystem
        from .multirate import MultiratePenaltySystem  # it builds on this module's system

        return MultiratePenaltySystem

    @property
    def requires_damage(self) -> bool:
        return self.config.damage_weighted


def cell_rule(quadrature: str, dim: int) -> tuple[np.ndarray, np.ndarray]:
    """Offsets (n_sub, dim) in units of the cell side and weight fractions (n_sub,) of the
    drag's quadrature over a node's cell: the node alone, or Simpson's rule (weights 1, 4, 1 over
    6 per direction at −½, 0, ½), exact for cubics over the square cell."""
    if quadrature == "nodes":
        return np.zeros((1, dim)), np.ones(1)
    line, weight = np.array([-0.5, 0.0, 0.5]), np.array([1.0, 4.0, 1.0]) / 6.0
    grids = np.meshgrid(*([line] * dim), indexing="ij")
    weights = np.meshgrid(*([weight] * dim), indexing="ij")
    return (np.stack([g.ravel() for g in grids], axis=1),
            np.prod([w.ravel() for w in weights], axis=0))
