"""Strong (kinematic) coupling, paper Eq. 18–20.

The solid has no unknowns of its own: its velocity is the background's, v_P = Σ_A N_A(x_P) v_A.
At each pass, at the α levels::

    r_P      = m_P a_P − F_P^int                         solid residual per point [N]
    R_A^mom += Σ_P N_A(x_P) r_P                          distributed with Πᵀ
    M̃_A^vel += Σ_P N_A(x_P) m_P                         solid mass on the velocity diagonals
    R_A, M̃_A −= the fictitious fluid's Galerkin momentum terms by quadrature on the points
                (weights V_P), so the solid replaces the fluid's momentum there (Eq. 20);
                ``subtract_fluid = false`` omits it

The pressure term must come out in weak form. The fluid residual is quasi-linear, ∫_Ω N_A ∂_i p,
which over the whole domain equals −∫_Ω ∂_iN_A p + ∮_∂Ω N_A p n_i. Removing ∫_Ω_s N_A ∂_i p leaves
∫_Ω_f N_A ∂_i p, which holds an extra traction ∮_Γs N_A p n on the solid's boundary that cancels
the very pressure load that drives the solid (measured: a free piston reached 40% of its
closed-form speed, and less under refinement). The weak form over the fluid,
−∫_Ω_f ∂_iN_A p + ∮_∂Ω N_A p n_i, is restored by adding Σ_P V_P ∂_i(N_A (p − p_ref))(x_P).
p_ref is the body's initial ambient pressure (the mean over its points at the first evaluation,
checkpointed; with ``fictitious_state = "extend"`` the lowest, so no face is pulled outward):
the solid's stress-free state is taken in equilibrium with the air around it, so a body at rest
in still air stays at rest instead of being squeezed by 1 atm it was never pre-stressed for.
The penalty coupling needs no such choice: it loads the solid only through velocity
differences.

Only the momentum rows are subtracted: removing the continuity and energy rows too would leave
control points covered by the solid with (nearly) no equation for p and T — a singular lumped
mass that blows up at once (measured: negative T inside a slab within ~100 steps). The fictitious
fluid's mass and energy balances are kept, so p and T stay defined under the solid.

``fictitious_state = "extend"`` (not the paper) replaces the fictitious fluid's own state by the
gas's: the weak form reads p only in Ω_f, but the smooth basis makes p in the element layer
beyond each face a blend of the control values inside the body, so the fictitious gas's
pressure (0.4 p0 under a free piston's front face, fed by the chamber behind) pushes on the
body from the near-vacuum ahead, an O(1) force however fine h is (docs/verification/
free_piston.md §6). Each control point whose basis function lies mostly in the bodies takes
a gas state (p and T; the velocity is the body's): next to the outside that of the nearest
control point outside them, as a ghost fluid does, deeper inside the graph-harmonic
interpolation of log p and log T between those, leaning to the nearest outside state as the
face nears (so a point's state is continuous when it becomes the one next to the outside:
coupling/fictitious_fill.py, ``lean``). Its continuity and energy rows are replaced by
that condition at every pass (the momentum rows stay the body's), and the fictitious fluid's
terms are subtracted from every row, so the rows outside read only the gas. The mass and
energy the condition and the subtraction add or remove are booked as the coupling's source
(``extension``, taken out of the budget's totals as the fictitious momentum is), and the initial
state is projected onto the gas alone (the control points straddling a face would otherwise
start with the painted state of the body's region in their support).

After each pass the slaved kinematics follow the background: v_P ← Π v_A, Δa_P = Δv_P/(γΔt),
a_P += Δa_P, d_P += βΔt² Δa_P (formulation-notes §e.2); the step starts with the same
Newmark predictor as an order-2 block. A point outside the domain keeps its velocity.
"""

from __future__ import annotations

import numpy as np

from blastfsi.core.blocks import DtLimit, Tangent
from blastfsi.core.budget import AlphaImpulse
from blastfsi.core.levels import StepLevels
from blastfsi.core.state import load_state_into

from .base import (
    CoupledSystem,
    CouplingBase,
    axis_spacing,
    basis_measure,
    ctrl_spacing,
    project_onto_gas,
)
from .config import StrongConfig
from .fictitious_fill import FictitiousFill, lean


class StrongSystem(CoupledSystem):
    no_substeps_reason = ("the strong coupling slaves the body's velocity to the fluid's, so the "
                          "body has no step of its own to sub-cycle (its stable step is already "
                          "rescaled to the background's spacing, stable_dt)")

    def __init__(self, config: StrongConfig, background, solids, levels: StepLevels):
        super().__init__(background, solids, levels, config.overlap,
                         config.capturing_in_bodies, config.capturing_margin,
                         config.supg_in_bodies)
        self.config = config
        self.blocks = [background.block]
        n_ctrl, n_fields = background.block.shape
        self._mass = np.zeros((n_ctrl, n_fields, n_fields))
        self._old = [[np.zeros(s.block.shape) for _ in range(3)] for s in solids]
        self._internal = [np.zeros(s.block.shape) for s in solids]
        self._sub_res = np.zeros((n_ctrl, n_fields))
        self._sub_mass = np.zeros((n_ctrl, n_fields, n_fields))
        self.reference_pressure = np.full(len(solids), np.nan)
        self._dt = None
        # the fictitious fluid's momentum the subtraction removes, for the budget
        self.fictitious = AlphaImpulse(self.levels, len(self.mom))
        self._fict_rate = np.zeros(len(self.mom))
        self._fict_mass = np.zeros((n_ctrl, len(self.mom), n_fields))
        self._y_eval = np.zeros((n_ctrl, n_fields))
        # the rows (and their own state components) fictitious_state = "extend" replaces
        self._gas_rows = [k for k in range(n_fields) if k not in self.mom]
        # the rows the fictitious fluid's terms are subtracted from: with "extend" all, so the
        # rows outside the bodies read only the gas (the rows inside have their condition)
        self._sub_rows = (list(range(n_fields)) if config.fictitious_state == "extend"
                          else self.mom)
        self._measure = None  # ∫N_A dΩ, for "extend" (base.basis_measure)
        self._fill = None  # the covered points' target state, for "extend" (FictitiousFill)
        self._covered = None  # the control points "extend" replaced the gas rows of
        if config.fictitious_state == "extend":
            self._start_extension(n_ctrl, n_fields)

    def _start_extension(self, n_ctrl: int, n_fields: int) -> None:
        """For "extend": the gas rows' booked source (what the condition and the subtracted
        fictitious terms add to mass and energy, :meth:`_book_gas_rows`), and the initial state
        projected onto the gas alone, so that no control point straddling a face starts with
        the painted state of the body's region (measured: behind a free piston's back face at
        5/6 p0, then 0.71 p0 after the first pass pulled the covered point next to it up, and
        the slab 17 % short of the closed form's impulse over its first 10 µs)."""
        self.extension = AlphaImpulse(self.levels, len(self._gas_rows))
        self._gas_rate = np.zeros(len(self._gas_rows))
        self._gas_mass = np.zeros((n_ctrl, len(self._gas_rows), n_fields))
        project_onto_gas(self.background, self.solids, "coupling.fictitious_state", "extend",
                         "evolve")

    def begin_step(self, t: float, dt: float) -> None:
        super().begin_step(t, dt)
        p = self.levels
        for solid, old in zip(self.solids, self._old):
            q = solid.block.q
            for src, dst in zip(q, old):
                np.copyto(dst, src)
            q[2][...] = ((p.gamma - 1.0) / p.gamma) * old[2]
            q[1][...] = old[1]
            q[0][...] = old[0] + dt * old[1] + 0.5 * dt * dt * (
                (1.0 - 2.0 * p.beta) * old[2] + 2.0 * p.beta * q[2])

    def _set_levels(self, solid, old) -> None:
        p = self.levels
        b = solid.block
        for i, a in enumerate((p.alpha_f, p.alpha_f, p.alpha_m)):
            np.subtract(b.q[i], old[i], out=b.qa[i])
            b.qa[i] *= a
            b.qa[i] += old[i]

    def evaluate(self, t: float, dt: float) -> dict[str, Tangent]:
        fluid = self.background
        self.mask_capturing()
        # the fluid's residual runs beside the solids' forces: neither reads what the other writes
        pending = self.overlap.submit(fluid.residual_into, t, dt)
        try:
            points = [self._solid_force(i, t, dt) for i in range(len(self.solids))]
        finally:
            tan_f = self.overlap.finish(pending)
        if tan_f.by_order[0] is not None:
            raise NotImplementedError("a background tangent with ∂R/∂Y is not combined yet")
        res = fluid.block.residual
        mass = self._mass
        np.copyto(mass, tan_f.by_order[1])
        np.copyto(self._y_eval, fluid.block.q[0])
        self._fict_rate[...] = 0.0
        self._fict_mass[...] = 0.0
        extend = self.config.fictitious_state == "extend"
        if extend:
            self._gas_rate[...] = 0.0
            self._gas_mass[...] = 0.0
        for i, (solid, tr, x) in enumerate(zip(self.solids, self.transfers, points)):
            r = self.fsi_force[i]
            np.multiply(solid.masses[:, None], solid.block.qa[2], out=r)
            r -= self._internal[i]
            res[:, self.mom] += tr.distribute(r)
            solid_mass = tr.distribute(solid.masses[:, None])[:, 0]
            for m, v in zip(self.mom, self.vel):
                mass[:, m, v] += solid_mass
            if self.config.subtract_fluid:
                self._sub_res[...] = 0.0
                self._sub_mass[...] = 0.0
                fluid.point_residual_into(x, solid.volumes, self._sub_res, self._sub_mass)
                # fixed rows get no subtraction (point_residual_into skips them): nor their mass
                self._sub_mass[fluid.block.fixed] = 0.0
                before = res[:, self.mom].sum(axis=0)
                rows = self._sub_rows
                res[:, rows] -= self._sub_res[:, rows]
                mass[:, rows, :] -= self._sub_mass[:, rows, :]
                self._add_weak_pressure(i, tr, solid.volumes, res)
                self._fict_rate += before - res[:, self.mom].sum(axis=0)
                self._fict_mass += self._sub_mass[:, self.mom, :]
                if extend:
                    self._gas_rate += self._sub_res[:, self._gas_rows].sum(axis=0)
                    self._gas_mass += self._sub_mass[:, self._gas_rows, :]
        if extend:
            self._extend_fictitious(res, mass, dt)
        fluid.constrain(res)
        self._dt = dt
        return {fluid.block.name: Tangent(by_order=[None, mass])}

    def _extend_fictitious(self, res, mass, dt: float) -> None:
        """Replace the gas rows (all but the momentum rows) of each control point whose basis
        function lies mostly in the bodies (Σ_P V_P N_A(x_P) ≥ ½ ∫N_A dΩ, at the α level) by
        Y_A^c → its target (FictitiousFill; next to the outside Y_B^c of the nearest point B
        outside, the deeper points beside those leaning by the latter's gas share, ``lean``): with
        the row's ∂R/∂Ẏ the unit row, the lumped update (LHS = α_m ∂R/∂Ẏ) gives Δ = (target −
        Y_A)/(γΔt), so Y_A lands on the current target (module docstring)."""
        fluid = self.background
        n_ctrl = len(fluid.control_points)
        covered = np.zeros(n_ctrl)
        for solid, tr in zip(self.solids, self.transfers):
            w = np.where(tr.inside, solid.volumes, 0.0)[:, None] * tr.val
            covered += np.bincount(tr.idx.ravel(), weights=w.ravel(), minlength=n_ctrl)
        if self._measure is None:  # the control points do not move: computed once
            self._measure = basis_measure(fluid)
        measure = self._measure
        inside = covered >= 0.5 * measure
        self._covered = None
        if not inside.any() or inside.all():
            return
        rows = np.flatnonzero(inside)
        self._covered = rows
        y = fluid.block.q[0]
        if self._fill is None:  # the control points do not move: scaled once
            self._fill = FictitiousFill(fluid.control_points / ctrl_spacing(fluid.control_points))
        target = self._fill.target(inside, y[:, self._gas_rows],
                                   lean(1.0 - covered[rows] / measure[rows],
                                        fluid.config.degree))
        p = self.levels
        for k, c in enumerate(self._gas_rows):
            # the replaced rows' own balance (after the subtraction) is booked (_book_gas_rows)
            self._gas_rate[k] += res[rows, c].sum()
            self._gas_mass[rows, k, :] += mass[rows, c, :]
            mass[rows, c, :] = 0.0
            mass[rows, c, c] = 1.0
            res[rows, c] = (p.alpha_m / (p.gamma * dt)) * (y[rows, c] - target[:, k])

    def _solid_force(self, i: int, t: float, dt: float) -> np.ndarray:
        """Body i at the α levels: its transfer and internal force; its points (n, d) [m]."""
        solid = self.solids[i]
        self._set_levels(solid, self._old[i])
        x = solid.positions(level=True)
        self.transfers[i].update(x, t, gradients=self.config.subtract_fluid)
        solid.internal_force_into(t, dt, self._internal[i])
        return x

    def _add_weak_pressure(self, body: int, tr, volumes, res) -> None:
        """Add Σ_P V_P ∂_i(N_A (p − p_ref))(x_P) to the momentum rows (module docstring)."""
        fluid = self.background
        idx, val, grad, inside = tr.idx, tr.val, tr.grad, tr.inside
        p_ctrl = fluid.block.qa[0][:, fluid.pressure_component]
        p = np.einsum("pa,pa->p", val, p_ctrl[idx])
        if np.isnan(self.reference_pressure[body]):
            # "extend": the lowest pressure around the body, so that no face is pulled outward
            # (measured: a free piston's front face, pulled by the mean, 125 kPa, drove the
            # near-vacuum rows ahead of it to p < 0 at 41 µs); the paper's: the mean
            pick = np.min if self.config.fictitious_state == "extend" else np.mean
            self.reference_pressure[body] = float(pick(p[inside])) if inside.any() else 0.0
        p -= self.reference_pressure[body]
        grad_p = np.einsum("pad,pa->pd", grad, p_ctrl[idx])
        w = np.where(inside, volumes, 0.0)
        n_ctrl = res.shape[0]
        for i, row in enumerate(self.mom):
            term = w[:, None] * (val * grad_p[:, i:i + 1] + grad[:, :, i] * p[:, None])
            res[:, row] += np.bincount(idx.ravel(), weights=term.ravel(), minlength=n_ctrl)

    def stable_dt(self) -> list[DtLimit]:
        """The fluid's limit, and each solid's own limit rescaled to the background spacing.

        A slaved solid moves in the background basis, so its fastest mode lives on the
        background's scale h_bg, not its own point spacing: the solid's c·h/c_p estimate is
        scaled by h_bg/h (never below 1). h_bg is the median spacing of the control points
        along the finer axis (the knot-span size for uniform B-splines; the Greville points
        next to an open end sit closer). This is why the
        paper can run strong coupling at 8× the penalty's step.
        """
        limits = [self.background.stable_dt()]
        h_bg = axis_spacing(self.background.control_points)
        for name, solid in zip(self.solid_names, self.solids):
            own = solid.stable_dt()
            scale = max(1.0, h_bg / solid.spacing)
            limits.append(DtLimit(own.dt * scale, f"body {name!r} slaved to the background "
                                  f"(h = {h_bg:.3g} m): {own.reason}"))
        return limits

    def after_pass(self, t: float, dt: float) -> None:
        p = self.levels
        if self._covered is not None:
            # the replaced rows' conditions are no conservation law: the background's limiter,
            # which reads the residual's sum as the step's conservative rate, sees them as 0
            # (that sum then is the step's own rate, the condition's booked source included)
            res = self.background.block.residual
            res[np.ix_(self._covered, self._gas_rows)] = 0.0
        vel_f = self.background.block.q[0][:, self.vel]
        # the rows the bodies are slaved to keep their velocity through the background's
        # limiting (before the next evaluation and at the commit)
        self.background.hold_velocities(np.unique(np.concatenate(
            [tr.idx[tr.inside].ravel() for tr in self.transfers])))
        for solid, tr in zip(self.solids, self.transfers):
            q = solid.block.q
            new_v = tr.interpolate(vel_f)
            new_v[~tr.inside] = q[1][~tr.inside]
            delta_a = (new_v - q[1]) / (p.gamma * dt)
            q[2] += delta_a
            q[1][...] = new_v
            q[0] += (p.beta * dt * dt) * delta_a

    def lhs_mass(self) -> np.ndarray:
        return self._mass

    def complete_forces(self, dt: float) -> None:
        """fsi_force = m a_αm − F^int with the acceleration after the last pass's update (the
        evaluation's r is one update stale)."""
        a_m = self.levels.alpha_m
        for i, (solid, old) in enumerate(zip(self.solids, self._old)):
            r = self.fsi_force[i]
            np.subtract(solid.block.q[2], old[2], out=r)
            r *= a_m
            r += old[2]
            r *= solid.masses[:, None]
            r -= self._internal[i]

    def accept_step(self, t_new: float, dt: float) -> None:
        """Book the fictitious fluid's removed momentum (the last pass's, completed with that
        pass's update α_m M̃_sub Δ as for the walls' reaction), then commit."""
        p = self.levels
        delta = (self.background.block.q[0] - self._y_eval) / (p.gamma * dt)
        rate = self._fict_rate + p.alpha_m * np.einsum("ark,ak->r", self._fict_mass, delta)
        self.fictitious.add(rate, dt)
        if self.config.fictitious_state == "extend":
            self._book_gas_rows(delta, dt)
        super().accept_step(t_new, dt)

    def _book_gas_rows(self, delta: np.ndarray, dt: float) -> None:
        """Book what "extend" adds to the gas rows' totals (mass, energy): the fluid's rows
        sum to ∫U̇ + the boundaries' flux, so with the fictitious terms R_sub subtracted from
        every row and the covered rows C replaced by their condition, ∫U̇ = −flux + Σ_A R_sub,A +
        Σ_{A∈C} (R_A − R_sub,A), the last pass's terms completed with its update α_m M̃ Δ as
        for the walls' reaction (accept_step)."""
        rate = self._gas_rate + self.levels.alpha_m * np.einsum("ark,ak->r", self._gas_mass,
                                                                  delta)
        self.extension.add(rate, dt)

    def budget_totals(self) -> np.ndarray:
        """Fluid and bodies, less the impulse of what the subtraction removes from the momentum
        rows (the fictitious fluid's inertia and momentum flux under the bodies, net of the
        weak pressure term): the momentum the strong scheme conserves. The mass and energy rows
        keep the fictitious fluid, so it stays in those totals."""
        totals = super().budget_totals()
        totals[1:-1] -= self.fictitious.total
        if self.config.fictitious_state == "extend":  # and what "extend" adds (_book_gas_rows)
            totals[self._gas_rows] -= self.extension.total
        return totals

    def state_dict(self) -> dict:
        state = super().state_dict() | {
            "coupling/reference_pressure": self.reference_pressure.copy(),
            "coupling/fictitious_rate": self.fictitious.rate.copy(),
            "coupling/fictitious_total": self.fictitious.total.copy()}
        if self.config.fictitious_state == "extend":
            state |= {"coupling/extension_rate": self.extension.rate.copy(),
                      "coupling/extension_total": self.extension.total.copy()}
        return state

    def load_state_dict(self, state: dict) -> None:
        super().load_state_dict(state)
        arrays = {"coupling/reference_pressure": self.reference_pressure}
        if "coupling/fictitious_rate" in state:
            arrays.update({"coupling/fictitious_rate": self.fictitious.rate,
                           "coupling/fictitious_total": self.fictitious.total})
        else:  # a checkpoint from before the budget existed restarts it (Budget.load_state_dict)
            self.fictitious.rate[...] = 0.0
            self.fictitious.total[...] = 0.0
        if self.config.fictitious_state == "extend" and "coupling/extension_rate" in state:
            arrays.update({"coupling/extension_rate": self.extension.rate,
                           "coupling/extension_total": self.extension.total})
        load_state_into(state, arrays, "strong coupling", exact=False)


class StrongCoupling(CouplingBase):
    """The strong nodal-interpolation constraint (``strong``)."""

    system_class = StrongSystem
