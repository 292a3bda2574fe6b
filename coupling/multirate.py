"""Multi-rate penalty stepping: the fluid at its own step Δt, each body in N sub-steps δ = Δt/N.

``time.solid_substeps = N`` (``levels.substeps``). One step of the system:

1. **The fluid's step** (the integrator's passes over the fluid and one *stand-in* per body):
   the stand-in is the body without its stiffness: it starts from the body's displacement and
   velocity at t_n, carries its mass and drag, and the body's internal force held at F̄, that
   of the body's last sub-step (zero at the start, where bodies are stress-free);
   its acceleration starts at (F̄ + r̃)/m, r̃ the drag's rate the fluid's step ended with, so
   that its velocity changes by exactly (F̄ Δt + J̃_P)/m. Its drag is the single-rate one,
   solved with the fluid by the same condensation (``PenaltySystem.solve_increments``), with
   C_P for a step of δ. No internal force of a body is evaluated in the fluid's passes.
2. **The bodies' sub-steps** (after the fluid accepted its step): N steps of δ of the same
   generalized-α, each body alone with its own internal force, and as coupling force the
   impulse the fluid gave its stand-in: J̃_P, the drag on point P integrated over the step
   with the generalized-α weights (completed with the last update, as in single-rate).
3. **Impulse consistency, exactly.** The body's coupling force per sub-step is s_0 =
   α_m g + (1 − α_m) r_0, then s_j = g, with r_0 the force's rate at t_n and
   g = (J̃_P − δ(1 − γ) r_0) / (δ (N − 1 + γ)): its α-weighted impulse over the N sub-steps
   (the recursion of ``AlphaImpulse``, which every total obeys) is J̃_P, point by point. So
   the fluid gives what the body receives, the Budget closes as in single-rate, and
   ``<body>_fsi_impulse_*`` (booked per sub-step) equals the body's momentum change.

Stability of the drag (one point: fluid mass m_f ≪ body mass m_s, drag k_c = C V):

* the fluid's step: the condensed solve at Δt, (M̃ + Πᵀ k s/(s + k) Π) Δv^f with
  k = α_f γ Δt k_c and s = α_m m_s, takes the body's mass into the fictitious fluid's
  left-hand side: stable for any k Δt/m_f, as single-rate (docs/verification/penalty_limits.md;
  the stand-in is a mass and a drag, with no stiffness of its own);
* a body: the coupling force is explicit on it, the implicit drag's answer for the stand-in;
  its internal force keeps its single-rate limit at δ. Its feedback on the drag comes one fluid
  step later (the next stand-in starts from the body), and where the drag slaves the body to
  the fluid that lag has a limit of its own: measured unstable from β = 10 at N = 4, and on the
  coarse chamber (β = 1, N = 8) a vibration of the bar that single-rate does not have grows
  over the run, since the stand-in's per-point impulse, without the body's stiffness, is not
  the body's (docs/verification/integrator.md, "Multi-rate penalty stepping"). So the
  option is off by default.

Why not the body's drag against the fluid velocity interpolated in time: the fictitious fluid
under a body follows the body within m_f/k_c ≪ δ, not linearly over Δt. Measured on a plate
launched at 5 m/s (``tests/coupling/test_multirate.py``'s scene, N = 4): the first step gave the
body −0.068 kg m/s per m of drag against the fluid's −0.0012, and carrying the difference over to
the fluid left a momentum in transit three times the plate's momentum change, oscillating.
"""

from __future__ import annotations

import numpy as np

from blastfsi.core.blocks import Block, Tangent
from blastfsi.core.budget import AlphaImpulse
from blastfsi.core.errors import InstabilityError, SceneError
from blastfsi.core.integrator import GeneralizedAlpha
from blastfsi.core.state import load_state_into

from .penalty import PenaltySystem


class StandIn:
    """A body as the fluid's step sees it: its mass, volumes and drag, its displacement and
    velocity at t_n, and a held internal force ``force`` (F̄)."""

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
        self.stepped = [StandIn(s) for s in solids]
        self.stepped_force = [np.zeros(s.block.shape) for s in solids]
        self.blocks = [background.block] + [s.block for s in self.stepped]
        self._sub_integrator = GeneralizedAlpha(levels=levels)
        self._cycle = _SubSteps(self)
        self._t_n = 0.0
        shapes = [s.block.shape for s in solids]
        # per point: the drag on the stand-in over the fluid's step, the force on the body over
        # its sub-steps (their rates are the recursions' memory)
        self.stand_in_impulse = [AlphaImpulse(levels, shape) for shape in shapes]
        self.point_impulse = [AlphaImpulse(levels, shape) for shape in shapes]
        self._target_rate = [np.zeros(shape) for shape in shapes]

    def begin_step(self, t: float, dt: float) -> None:
        super().begin_step(t, dt)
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
        for i in range(len(self.solids)):
            # g of the module docstring: the α-weighted impulse of the N forces is J̃
            g = self._target_rate[i]
            np.multiply(self.point_impulse[i].rate, -delta * (1.0 - p.gamma), out=g)
            g += self.stand_in_impulse[i].step
            g /= delta * (n - 1 + p.gamma)
        for j in range(n):
            for i in range(len(self.solids)):
                force = self.fsi_force[i]
                if j == 0:
                    np.multiply(self.point_impulse[i].rate, 1.0 - p.alpha_m, out=force)
                    force += p.alpha_m * self._target_rate[i]
                else:
                    np.copyto(force, self._target_rate[i])
            self._sub_integrator.step(self._cycle, self._t_n + j * delta, delta)
        for stand_in, internal in zip(self.stepped, self._internal):
            np.copyto(stand_in.force, internal)

    def sub_step_residual(self, i: int, t: float, delta: float) -> Tangent:
        """Body i's residual m a − F^int − s_j of a sub-step, its lumped mass as tangent."""
        solid = self.solids[i]
        block = solid.block
        solid.internal_force_into(t, delta, self._internal[i])
        np.multiply(self._solid_mass[i], block.qa[2], out=block.residual)
        block.residual -= self._internal[i]
        block.residual -= self.fsi_force[i]
        block.residual[block.fixed] = 0.0
        return Tangent.mass_only(2, self._solid_mass[i])

    def accept_sub_step(self, t_new: float, delta: float) -> None:
        """Book one sub-step of every body (coupling impulse and work), then commit it."""
        for i, solid in enumerate(self.solids):
            force = self.fsi_force[i]
            self.impulse[i].add(force.sum(axis=0), delta)
            self.point_impulse[i].add(force, delta)
            self.work[i] += delta * float(np.sum(force * solid.block.q[1]))
            solid.accept_step(t_new, delta)

    def explain_instability(self, err, dt: float):
        """Name the sub-steps: the lagged feedback has a limit of its own (module docstring)."""
        return InstabilityError(
            err.what, step=err.step, time=err.time, where=err.where, dt=dt,
            stable_dt=err.stable_dt,
            hint=f"{err.hint + '; ' if err.hint else ''}the bodies took {self.substeps} "
                 "sub-steps per fluid step, whose lagged drag feedback is unstable where the "
                 "drag slaves a body to the fluid (measured: beta >= 10 at 4 sub-steps, "
                 "docs/verification/integrator.md): set time.solid_substeps = 1, or lower "
                 "time.dt")

    def integrals(self) -> dict[str, float]:
        return super().integrals() | {"solid_substeps": float(self.substeps)}

    def _arrays(self) -> dict[str, np.ndarray]:
        arrays = {}
        for i, name in enumerate(self.solid_names):
            key = f"coupling/{name}/multirate"
            arrays |= {f"{key}/stand_in_rate": self.stand_in_impulse[i].rate,
                       f"{key}/point_rate": self.point_impulse[i].rate,
                       f"{key}/held_force": self.stepped[i].force}
        return arrays

    def state_dict(self) -> dict:
        return super().state_dict() | {k: v.copy() for k, v in self._arrays().items()}

    def load_state_dict(self, state: dict) -> None:
        super().load_state_dict(state)
        load_state_into(state, self._arrays(), "multi-rate penalty coupling", exact=False)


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
        return False

    def after_pass(self, t: float, dt: float) -> None:
        pass

    def accept_step(self, t_new: float, dt: float) -> None:
        self.owner.accept_sub_step(t_new, dt)
