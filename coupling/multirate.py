"""Multi-rate penalty stepping: the fluid at its own step Δt, each body in N sub-steps δ = Δt/N.

``time.solid_substeps = N`` (``levels.substeps``). One step of the system:

1. **The fluid's step** (the integrator's passes over the fluid and one *stand-in* per body):
   the stand-in is the body without its stiffness: it starts from the body's displacement and
   velocity at t_n, carries its mass and drag, and the body's internal force held at F̄, that
   of the body's last sub-step extrapolated a quarter of the fluid's step ahead,
   F̄ = F_n + ¼ (F_n − F_{n−1}) (F at the ends of the last two fluid steps; zero at the start,
   where bodies are stress-free; why: below);
   its acceleration starts at (F̄ + r̃)/m, r̃ the drag's rate the fluid's step ended with, so
   that its velocity changes by exactly (F̄ Δt + J̃_P)/m. Its drag is the single-rate one,
   solved with the fluid by the same condensation (``PenaltySystem.solve_increments``), with
   C_P for a step of δ. No internal force of a body is evaluated in the fluid's passes.
2. **The bodies' sub-steps** (after the fluid accepted its step): N steps of δ of the same
   generalized-α, each body alone with its own internal force and the coupling force

       f_P = k_P (w_P − v_P) + m_P λ,     k_P w_P = Σ_q C V_P w_q Π v^f(x_q),

   the single-rate drag at δ (k_P = Σ_q C V_P w_q, implicit in the body's velocity v_P at the
   α_f level: k_P in the lumped tangent) against the fluid's velocity at the body's points of
   the fluid step's last pass, held over the sub-steps, plus one uniform acceleration λ (d,)
   per body and pass, solved with the pass (:meth:`MultiratePenaltySystem.solve_sub_step`) so
   that the pass's completed force sums to the sub-step's target G_j exactly.
3. **Impulse consistency.** G_0 = α_m g + (1 − α_m) r_0, then G_j = g, with r_0 the body's
   total coupling force's rate at t_n and g = (J̃ − δ(1 − γ) r_0) / (δ (N − 1 + γ)), J̃ = Σ_P J̃_P
   the impulse the fluid gave the stand-in: the α-weighted impulse of the N sub-steps (the
   recursion of ``AlphaImpulse``, which every total obeys) is J̃ per body. So the fluid gives
   what the body receives, the Budget closes as in single-rate, and ``<body>_fsi_impulse_*``
   (booked per sub-step) equals the body's momentum change. Point by point the body receives
   J_P, not J̃_P: the remainder J̃_P − J_P sums to zero over the body and is not handed back
   (a refund to the fictitious fluid under the body would reach the same points one fluid step
   later, the lagged per-point force that the scheme avoids); its size and its moment are
   measured in docs/verification/integrator.md.

Why the drag in the sub-steps, and against the fluid's velocity. An earlier version gave each
point its J̃_P, spread evenly over the sub-steps: exact per point, but the impulse of a
stand-in without stiffness, fixed over the step, is a force lagged by one fluid step on the
body's modes; on the coarse chamber (β = 1, N = 8) it pumped a vibration of the bar (kinetic
energy 11 242 against single-rate's 93 J/m at 1.5 ms). With the drag implicit in the sub-steps
the body's own velocity is damped as in single-rate. The target is the fluid's velocity, smooth
on the fluid's mesh, not the stand-in's interpolated velocity: the stand-in's points extrapolate
the held internal force over the step, and a drag toward that extrapolation feeds energy into a
mode of ωΔt = θ (one mode, the held force alone, κ = k/m, averaged over the phase) at
½ κ ω (2 sin θ − θ − θ cos θ) > 0 for θ ∈ (0, π). Measured on the chamber to 0.2 ms: kinetic
energy 930 J/m with the stand-in's velocity as target, 460 with the fluid's, single-rate 464.

Why the held force is extrapolated. The fictitious fluid under a body follows the stand-in, so
the sub-steps' drag pulls each mode of the body that the fluid's mesh resolves toward the
stand-in's velocity at the α_f level, v_n + α_f Δt a(t_n + e Δt), a(t_n + e Δt) the acceleration
that the held force F_n + e (F_n − F_{n−1}) gives. In a model (one mode of frequency ω,
θ = ω Δt ≪ 1, the fluid slaved to the stand-in, the drag's rate κ = k/m) the part of that pull
in phase with the mode's velocity, averaged over the step, is κ θ² (α_f (½ − e) − ⅛) v: it
feeds the mode at e = 0 (F̄ = F_n, the scheme before this one: κ θ² 5/24 at ρ∞ = 0.5), is
nearly neutral at e = ¼ (κ θ²/24) and damps at e = ½ (−κ θ²/8, whatever α_f). κ is that of the
sub-step δ, so the feed grows as N². Measured on the chamber (β = 1, N = 8) as the bar's
vibration KE − p²/2M, mean over 0.4–0.6 ms: 68.5 J/m at e = 0, 1.18 at e = ¼, 0.05 at e = ½,
single-rate 0.75. e = ½ is not taken: the extrapolation amplifies the modes with θ ≳ 1, and
where the fluid's mesh resolves them (a plate under a fluid of 1.25 mm elements, h = 1 mm) it
made them grow fast at N = 4 and 8; e = ¼ there grows as slowly as e = 0
(docs/benchmarks/multirate.md, session 10): with e = ¼ too they grow once the
body's P wave crosses a fluid element within a fluid step, c_p Δt / h_f ≳ 1, and the first step
warns from :data:`RESOLVED_COURANT` on (:func:`warn_if_resolved`).

Stability of the drag (one point: fluid mass m_f ≪ body mass m_s, drag k_c = C V):

* the fluid's step: the condensed solve at Δt, (M̃ + Πᵀ k s/(s + k) Π) Δv^f with
  k = α_f γ Δt k_c and s = α_m m_s, takes the body's mass into the fictitious fluid's
  left-hand side: stable for any k Δt/m_f, as single-rate (docs/verification/penalty_limits.md;
  the stand-in is a mass and a drag, with no stiffness of its own);
* a body: its drag is implicit, its internal force keeps its single-rate limit at δ;
* the lag: the fluid's step sees the body's stiffness only through the held force, explicit at
  Δt. Where the drag slaves a body to the fluid over a fluid step (k_c Δt/m_s = β N (c_E δ/h)²
  ≫ 1), body and fluid move as one and that stiffness is integrated explicitly at Δt = N δ,
  past the body's own limit: measured on a plate unstable from β = 10 at N = 16, and at β = 1
  there at 1.5 × its step; N = 4 stable to β = 100, and β = 1e4 at its step
  (docs/verification/integrator.md, "Multi-rate penalty stepping").

Why the fluid's velocity held at its last pass, not interpolated from t_n: the fictitious fluid
under a body follows the body within m_f/k_c ≪ δ, not linearly over Δt. The first version of
this module interpolated it, with the mismatch of impulses handed to the fluid the next step:
on a plate launched at 5 m/s (``tests/coupling/test_multirate.py``'s scene, N = 4) the first
step gave the body −0.068 kg m/s per m of drag against the fluid's −0.0012, and a momentum three
times the plate's momentum change was left in transit, oscillating.
"""

from __future__ import annotations

import logging

import numpy as np

from blastfsi.core.blocks import Block, Tangent
from blastfsi.core.budget import AlphaImpulse
from blastfsi.core.errors import InstabilityError, SceneError
from blastfsi.core.integrator import GeneralizedAlpha
from blastfsi.core.state import load_state_into

from .penalty import PenaltySystem
from .penalty_kernels import body_residual_into

log = logging.getLogger(__name__)

# c_p Δt / h_f, the body's P wave's crossings of a fluid element per fluid step, from which the
# sub-steps let a body's resolved modes grow: a plate (h = 1 mm, its stable sub-step) under
# fluids of 1.25–4 mm elements at N = 2, 4, 8 grew at 0.98 and above, decayed at 0.95 and below
# (docs/benchmarks/multirate.md, session 10, "Where the growth starts")
RESOLVED_COURANT = 0.9


class StandIn:
    """A body as the fluid's step sees it: its mass, volumes and drag, its displacement and
    velocity at t_n, and a held internal force ``force`` (F̄, :meth:`hold`)."""

    def __init__(self, solid):
        self.solid = solid
        self.dim = solid.dim
        shape = solid.block.shape
        self.block = Block(name=solid.block.name, order=2, q=[np.zeros(shape) for _ in range(3)],
                           fixed=solid.block.fixed)
        self.reference_positions = solid.reference_positions
        self.volumes, self.masses = solid.volumes, solid.masses
        self.spacing = solid.spacing
        self.force = np.zeros(shape)
        self.previous = np.zeros(shape)   # F_{n−1}: the body's internal force one fluid step ago

    def hold(self, internal: np.ndarray) -> None:
        """F̄ = F_n + ¼ (F_n − F_{n−1}) from the body's internal force F_n at the end of its
        sub-steps: the force a quarter of the next fluid step ahead (module docstring: why)."""
        np.subtract(internal, self.previous, out=self.force)
        self.force *= 0.25
        self.force += internal
        np.copyto(self.previous, internal)

    def start(self, drag_rate: np.ndarray) -> None:
        """The body's displacement and velocity at t_n; the acceleration (F̄ + r̃)/m that the
        held force and the drag's rate ``drag_rate`` give (fixed rows: the body's)."""
        q, body = self.block.q, self.solid.block
        np.copyto(q[0], body.q[0])
        np.copyto(q[1], body.q[1])
        np.add(self.force, drag_rate, out=q[2])
        q[2] /= self.masses[:, None]
        q[2][body.fixed] = body.q[2][body.fixed]

    def positions(self, level: bool = False) -> np.ndarray:
        disp = self.block.qa[0] if level else self.block.q[0]
        return self.reference_positions + disp

    def internal_force_into(self, t: float, dt: float, out: np.ndarray) -> None:
        np.copyto(out, self.force)


class MultiratePenaltySystem(PenaltySystem):
    """The penalty system of :mod:`coupling.penalty` with its bodies in ``levels.substeps``
    sub-steps per step (module docstring)."""

    no_substeps_reason = None

    def __init__(self, config, background, solids, levels):
        if not config.implicit_drag:
            raise SceneError("coupling.implicit_drag", "multi-rate stepping needs the implicit "
                             "drag (the explicit drag's limit is not analysed for sub-steps)",
                             value=False, hint="set coupling.implicit_drag = true or "
                                               "time.solid_substeps = 1")
        super().__init__(config, background, solids, levels)
        self.substeps = levels.substeps
        self._resolution_checked = False
        self.stepped = [StandIn(s) for s in solids]
        self.stepped_force = [np.zeros(s.block.shape) for s in solids]
        self.blocks = [background.block] + [s.block for s in self.stepped]
        self._sub_integrator = GeneralizedAlpha(levels=levels)
        self._cycle = _SubSteps(self)
        self._t_n = 0.0
        shapes = [s.block.shape for s in solids]
        # per point: the drag on the stand-in over the fluid's step (its rate is the
        # recursion's memory)
        self.stand_in_impulse = [AlphaImpulse(levels, shape) for shape in shapes]
        # per body, over one fluid step: k w (the drag's target), the lumped left-hand side
        # α_m m + α_f γ δ k, k / LHS on the free rows, m on the free rows, the denominator of λ
        self._drag_target = [np.zeros(shape) for shape in shapes]
        self._sub_lhs = [np.zeros(shape) for shape in shapes]
        self._sub_ratio = [np.zeros(shape) for shape in shapes]
        self._free_mass = [np.zeros(shape) for shape in shapes]
        self._lambda_scale = [np.zeros(shape[1]) for shape in shapes]
        self._sub_total = [np.zeros(shape[1]) for shape in shapes]    # G_j
        self._sub_update = [np.zeros(shape) for shape in shapes]     # −α_f γ δ k Δ
        self._scratch = [np.zeros(shape) for shape in shapes]
        n_sub = len(self._fractions)
        self._drag_q_target = [np.zeros((n_sub * shape[0], shape[1])) for shape in shapes]

    def begin_step(self, t: float, dt: float) -> None:
        super().begin_step(t, dt)
        if not self._resolution_checked:   # the first step: the fluid's step is known now
            warn_if_resolved(self.background, self.solids, self.substeps, dt)
            self._resolution_checked = True
        self._t_n = t
        for stand_in, impulse in zip(self.stepped, self.stand_in_impulse):
            stand_in.start(impulse.rate)

    def accept_step(self, t_new: float, dt: float) -> None:
        self.complete_forces(dt)  # the stand-ins' drag, completed with the last update
        for i in range(len(self.solids)):
            self.stand_in_impulse[i].add(self.stepped_force[i], dt)
        self.background.accept_step(t_new, dt)
        self._sub_step_bodies(dt)
        self.accept_budget(dt)

    def _sub_step_bodies(self, dt: float) -> None:
        n, p = self.substeps, self.levels
        delta = dt / n
        c = p.alpha_f * p.gamma * delta
        n_sub = len(self._fractions)
        g = []
        for i, solid in enumerate(self.solids):
            k, m, free = self._solid_drag[i], self._solid_mass[i], ~solid.block.fixed
            # k w = Σ_q C V w_q Π v^f(x_q) per point, from the fluid's last pass
            np.multiply(self._cv[i][:, None], self._fluid_velocity[i], out=self._drag_q_target[i])
            np.sum(self._drag_q_target[i].reshape(-1, n_sub, solid.dim), axis=1,
                   out=self._drag_target[i])
            np.multiply(m, p.alpha_m, out=self._sub_lhs[i])
            self._sub_lhs[i] += c * k
            np.divide(k, self._sub_lhs[i], out=self._sub_ratio[i])
            self._sub_ratio[i][~free] = 0.0
            np.multiply(m, free, out=self._free_mass[i])
            # λ = (G − Σ f − c Σ (k/LHS) R) / (Σ m − c Σ (k/LHS) m)   (solve_sub_step)
            np.sum(m, axis=0, out=self._lambda_scale[i])
            self._lambda_scale[i] -= c * (self._sub_ratio[i] * m).sum(axis=0)
            r_0 = self.impulse[i].rate
            g.append((self.stand_in_impulse[i].step.sum(axis=0) - delta * (1.0 - p.gamma) * r_0)
                     / (delta * (n - 1 + p.gamma)))
        for j in range(n):
            for i in range(len(self.solids)):
                target = self._sub_total[i]
                if j == 0:
                    np.multiply(self.impulse[i].rate, 1.0 - p.alpha_m, out=target)
                    target += p.alpha_m * g[i]
                else:
                    np.copyto(target, g[i])
            self._sub_integrator.step(self._cycle, self._t_n + j * delta, delta)
        for stand_in, internal in zip(self.stepped, self._internal):
            stand_in.hold(internal)

    def sub_step_residual(self, i: int, t: float, delta: float) -> Tangent:
        """Body i's residual m a − F^int − k (w − v) of a sub-step's pass (λ is added by
        :meth:`solve_sub_step`), its lumped mass and drag as tangent."""
        solid = self.solids[i]
        block = solid.block
        solid.internal_force_into(t, delta, self._internal[i])
        force, k = self.fsi_force[i], self._solid_drag[i]
        np.multiply(k, block.qa[1], out=force)
        np.subtract(self._drag_target[i], force, out=force)
        body_residual_into(self._solid_mass[i], block.qa[2], self._internal[i], force,
                           block.fixed, block.residual)
        return Tangent(by_order=[None, k, self._solid_mass[i]])

    def solve_sub_step(self, delta: float, levels, deltas) -> None:
        """The lumped solve (α_m m + α_f γ δ k) Δ = −R of each body's pass, with the uniform
        acceleration λ that makes the pass's completed coupling force f + m λ − α_f γ δ k Δ sum
        to the target G_j: with Δ_P = −(R_P − m_P λ)/LHS_P on the free rows (0 on the fixed
        ones) that sum is Σ f + c Σ (k/LHS) R + λ (Σ m − c Σ (k/LHS) m), linear in λ; its
        factor is Σ α_m m²/LHS > 0."""
        c = levels.alpha_f * levels.gamma * delta
        for i, solid in enumerate(self.solids):
            block = solid.block
            res, force, work = block.residual, self.fsi_force[i], self._scratch[i]
            np.multiply(self._sub_ratio[i], res, out=work)
            lam = self._sub_total[i] - force.sum(axis=0) - c * work.sum(axis=0)
            lam /= self._lambda_scale[i]
            np.multiply(self._solid_mass[i], lam, out=work)
            force += work
            np.multiply(self._free_mass[i], lam, out=work)
            res -= work
            out = deltas[block.name]
            np.divide(res, self._sub_lhs[i], out=out)
            np.negative(out, out=out)          # 0 on the fixed rows: their residual is 0
            np.multiply(self._solid_drag[i], -c, out=self._sub_update[i])
            self._sub_update[i] *= out

    def accept_sub_step(self, t_new: float, delta: float) -> None:
        """Book one sub-step of every body (coupling impulse and work), completed with the
        last pass's drag change, then commit it."""
        for i, solid in enumerate(self.solids):
            force = self.fsi_force[i]
            force += self._sub_update[i]
            self.impulse[i].add(force.sum(axis=0), delta)
            self.work[i] += delta * float(np.sum(force * solid.block.q[1]))
            solid.accept_step(t_new, delta)

    def explain_instability(self, err, dt: float):
        """Name the sub-steps: the held force has a limit of its own (module docstring)."""
        return InstabilityError(
            err.what, step=err.step, time=err.time, where=err.where, dt=dt,
            stable_dt=err.stable_dt,
            hint=f"{err.hint + '; ' if err.hint else ''}the bodies took {self.substeps} "
                 "sub-steps per fluid step, and where the drag slaves a body to the fluid "
                 "the fluid's step integrates the body's stiffness explicitly (measured on a "
                 "plate: beta >= 10 at 16 sub-steps, and beta = 1 there at 1.5 x its step, "
                 "docs/verification/integrator.md): set time.solid_substeps = 1 (single-rate) "
                 "or a smaller N, or lower time.dt")

    def integrals(self) -> dict[str, float]:
        return super().integrals() | {"solid_substeps": float(self.substeps)}

    def _arrays(self) -> dict[str, np.ndarray]:
        arrays = {}
        for i, name in enumerate(self.solid_names):
            key = f"coupling/{name}/multirate"
            arrays |= {f"{key}/stand_in_rate": self.stand_in_impulse[i].rate,
                       f"{key}/held_force": self.stepped[i].force,
                       f"{key}/previous_force": self.stepped[i].previous}
        return arrays

    def state_dict(self) -> dict:
        return super().state_dict() | {k: v.copy() for k, v in self._arrays().items()}

    def load_state_dict(self, state: dict) -> None:
        super().load_state_dict(state)
        load_state_into(state, self._arrays(), "multi-rate penalty coupling", exact=False)


def warn_if_resolved(background, solids, substeps: int, dt: float) -> None:
    """Log a warning for each body whose P wave crosses :data:`RESOLVED_COURANT` or more of the
    fluid's smallest element in a fluid step ``dt``: there the fluid resolves modes of the body
    with ω Δt ≳ π, and the sub-steps let them grow (a measured limit on one body, not a certain
    failure, hence no SceneError). A background without an ``h_min`` or a body without a
    ``wave_speed`` (NaN, the interfaces' defaults) is not checked."""
    h_fluid = background.h_min
    if not h_fluid > 0.0:
        return
    for solid in solids:
        courant = solid.wave_speed() * dt / h_fluid
        if courant >= RESOLVED_COURANT:       # False for NaN
            log.warning("body %r: its P wave (%.4g m/s) crosses %.2f fluid elements (%.3g m, "
                        "%.2f x its point spacing) per fluid step of %.3g s; from %.2f on, "
                        "time.solid_substeps = %d let a body's modes grow where the fluid "
                        "resolves them (measured on a plate, docs/benchmarks/multirate.md, "
                        "session 10, \"Where the growth starts\"): check its vibration against "
                        "a single-rate run, or lower time.dt, time.solid_substeps, or refine "
                        "the body", solid.block.name, solid.wave_speed(), courant, h_fluid,
                        h_fluid / solid.spacing, dt, RESOLVED_COURANT, substeps)


class _SubSteps:
    """The bodies alone over one sub-step, for the integrator."""

    explicit_background = None        # bodies only: every block through the passes

    def __init__(self, owner: MultiratePenaltySystem):
        self.owner = owner
        self.blocks = [s.block for s in owner.solids]

    def begin_step(self, t: float, dt: float) -> None:
        pass

    def evaluate(self, t: float, dt: float) -> dict[str, Tangent]:
        return {block.name: self.owner.sub_step_residual(i, t, dt)
                for i, block in enumerate(self.blocks)}

    def solve_increments(self, tangents, dt, levels, deltas) -> bool:
        self.owner.solve_sub_step(dt, levels, deltas)
        return True

    def after_pass(self, t: float, dt: float) -> None:
        pass

    def accept_step(self, t_new: float, dt: float) -> None:
        self.owner.accept_sub_step(t_new, dt)
