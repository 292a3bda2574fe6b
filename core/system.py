"""Systems without coupling: a fluid alone, or solids alone (each body on its own).

Couplings build their own :class:`~blastfsi.core.interfaces.System`; this one serves scenes that
hold only one kind of participant, and is the base the couplings' systems share: it owns the
list of participants, their checkpoint state, stability limits, checks and integrals.
"""

from __future__ import annotations

import numpy as np

from .blocks import DtLimit, Tangent
from .body_sums import mass_sums_into
from .budget import Budget
from .damage import normalised_mass_loss
from .errors import SceneError
from .interfaces import BackgroundSolver, ForegroundSolid, System
from .levels import StepLevels


class ParticipantSystem(System):
    """Shared plumbing: checkpoint state, stability limits, checks, integrals and the budget.

    ``levels`` are the step levels of the integrator that advances the system; every
    participant must have been built with the same (its ``levels``), or the system refuses it.
    With a background that reports :meth:`~BackgroundSolver.boundary_rates`, the system keeps a
    :class:`~blastfsi.core.budget.Budget` of (mass, momentum, energy) over fluid and bodies,
    whose impulses use those levels' weights.

    ``levels.substeps`` > 1 (multi-rate) needs a system that sub-cycles its bodies inside its
    step; any other refuses it with :attr:`no_substeps_reason`.
    """

    #: why this system cannot sub-cycle its bodies (None: it can)
    no_substeps_reason: str | None = ("only a penalty coupling sub-cycles its bodies inside "
                                      "the fluid's step")

    def __init__(self, background: BackgroundSolver | None, solids: list[ForegroundSolid],
                 solid_names: list[str] | None, levels: StepLevels):
        self.background = background
        self.solids = list(solids)
        self.solid_names = solid_names or [f"body{i}" for i in range(len(self.solids))]
        self.levels = levels
        for name, part in self.participants():
            if part.levels != levels:
                raise SceneError("time", f"{name} ({type(part).__name__}) was built for "
                                 f"{part.levels.label}, but the system is advanced with "
                                 f"{levels.label}",
                                 hint="build every participant with the integrator's levels "
                                      "(Simulation does this from [time])")
        if levels.substeps > 1 and self.no_substeps_reason is not None:
            raise SceneError("time.solid_substeps", f"{type(self).__name__} cannot take "
                             f"{levels.substeps} body sub-steps per step: "
                             f"{self.no_substeps_reason}", value=levels.substeps,
                             hint="set time.solid_substeps = 1")
        self.dim = background.dim if background is not None else self.solids[0].dim
        self.blocks = []
        self._forces = [np.zeros(s.block.shape) for s in self.solids]
        # each body's products for the loops of .body_sums (n d,)
        self._body_scratch = [np.empty(s.block.q[1].size) for s in self.solids]
        self.budget = Budget(levels, self.dim) if background is not None else None

    def begin_step(self, t: float, dt: float) -> None:
        if self.budget is not None and not self.budget.started:
            self.budget.start(self.budget_totals())

    def budget_totals(self) -> np.ndarray:
        """(mass, momentum (d,), energy) of fluid and bodies together (d + 2,); a body's
        energy is kinetic plus :meth:`~ForegroundSolid.strain_energy`."""
        fluid = self.background.integrals()
        totals = np.array([fluid[q] for q in self.budget.quantities], float)
        for solid, scratch in zip(self.solids, self._body_scratch):
            m, v = solid.masses, solid.block.q[1]
            mass, kinetic = mass_sums_into(m, v, scratch)
            totals[0] += mass
            totals[1:-1] += m @ v
            totals[-1] += kinetic + solid.strain_energy()
        return totals

    def lhs_mass(self) -> np.ndarray | None:
        """The background's lumped ∂R/∂Ẏ of the last pass where the system changed it (None:
        the background's own)."""
        return None

    def _momentum_scale(self) -> float:
        """Σ|ρu| dV of the fluid plus Σ m|v| of the bodies [kg m/s per unit thickness]."""
        scale = self.background.integrals().get("momentum_magnitude", np.nan)
        for solid in self.solids:
            scale += float(solid.masses @ np.linalg.norm(solid.block.q[1], axis=1))
        return scale

    def participants(self):
        if self.background is not None:
            yield "background", self.background
        yield from zip(self.solid_names, self.solids)

    def state_dict(self) -> dict:
        state = {}
        for name, part in self.participants():
            for key, value in part.state_dict().items():
                state[f"{name}/{key}"] = value
        if self.budget is not None:
            state.update(self.budget.state_dict())
        return state

    def load_state_dict(self, state: dict) -> None:
        for name, part in self.participants():
            prefix = f"{name}/"
            part.load_state_dict({k[len(prefix):]: v for k, v in state.items()
                                  if k.startswith(prefix)})
        if self.budget is not None:
            self.budget.load_state_dict(state)

    def accept_step(self, t_new: float, dt: float) -> None:
        for _, part in self.participants():
            part.accept_step(t_new, dt)
        self.accept_budget(dt)

    def accept_budget(self, dt: float) -> None:
        """Book the step in the budget; after every participant accepted it."""
        rates = (self.background.boundary_rates(self.lhs_mass())
                 if self.background is not None else None)
        if rates is not None:
            self.budget.accept(self.budget_totals(), rates, dt)

    def stable_dt(self) -> list[DtLimit]:
        """Each participant's limit; a body's times ``levels.substeps`` (the system's step
        holds that many of the body's)."""
        n = self.levels.substeps
        limits = []
        for name, part in self.participants():
            own = part.stable_dt()
            if n > 1 and part is not self.background:
                own = DtLimit(n * own.dt, f"body {name!r} in {n} sub-steps: {own.reason}")
            limits.append(own)
        return limits

    def check(self, step: int, t: float, dt: float) -> None:
        for _, part in self.participants():
            part.check(step, t, dt)

    def integrals(self) -> dict[str, float]:
        out: dict[str, float] = {}
        if self.background is not None:
            for key, value in self.background.integrals().items():
                out[f"fluid_{key}"] = float(value)
        for name, solid in zip(self.solid_names, self.solids):
            out.update(solid_integrals(name, solid))
        if self.budget is not None and self.budget.sides:
            out.update(self.budget.columns())
            out["budget_momentum_scale"] = self._momentum_scale()
        return out


def solid_integrals(name: str, solid: ForegroundSolid) -> dict[str, float]:
    """Mass, momentum and kinetic energy of a solid from its block (per unit thickness in 2D)."""
    m = solid.masses
    v = solid.block.q[1]
    out = {f"{name}_mass": float(m.sum())}
    for i in range(v.shape[1]):
        out[f"{name}_momentum_{'xyz'[i]}"] = float(m @ v[:, i])
    out[f"{name}_kinetic_energy"] = float(0.5 * np.sum(m[:, None] * v * v))
    com = (m[:, None] * solid.positions()).sum(axis=0) / m.sum()
    for i in range(v.shape[1]):
        out[f"{name}_com_{'xyz'[i]}"] = float(com[i])
    if solid.has_damage:
        out[f"{name}_mass_loss"] = normalised_mass_loss(m, solid.damage())
    return out


class UncoupledSystem(ParticipantSystem):
    """A fluid alone, or solids that each advance on their own (no coupling).

    Fluid residual: the background solver's. Solid residual: ``R = M a − F(d, v)`` with the
    lumped mass as the tangent.
    """

    def __init__(self, levels: StepLevels, background: BackgroundSolver | None = None,
                 solids: list[ForegroundSolid] | None = None, solid_names=None):
        if background is None and not solids:
            raise ValueError("an uncoupled system needs a background solver or at least one solid")
        if background is not None and solids:
            raise ValueError("a fluid together with solids needs a coupling operator")
        super().__init__(background, solids or [], solid_names, levels)
        if background is not None:
            self.blocks.append(background.block)
            if background.explicit_update:       # nothing couples to it: the integrator's
                self.explicit_background = background   # fast path (core/integrator.py)
        self._solid_mass = []
        for solid in self.solids:
            self.blocks.append(solid.block)
            self._solid_mass.append(np.repeat(solid.masses[:, None], solid.dim, axis=1))

    def evaluate(self, t: float, dt: float) -> dict[str, Tangent]:
        tangents = {}
        if self.background is not None:
            tangents[self.background.block.name] = self.background.residual_into(t, dt)
        for solid, mass, force in zip(self.solids, self._solid_mass, self._forces):
            solid.internal_force_into(t, dt, force)
            block = solid.block
            np.multiply(mass, block.qa[2], out=block.residual)
            block.residual -= force
            block.residual[block.fixed] = 0.0
            tangents[block.name] = Tangent.mass_only(2, mass)
        return tangents
