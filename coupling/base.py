"""What every coupled system shares: one transfer per body, force bookkeeping, budgets."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from blastfsi.core.body_sums import force_sums_into
from blastfsi.core.budget import AlphaImpulse
from blastfsi.core.errors import SceneError
from blastfsi.core.interfaces import BackgroundSolver, CouplingOperator, ForegroundSolid
from blastfsi.core.levels import StepLevels
from blastfsi.core.overlap import Overlap
from blastfsi.core.state import load_state_into
from blastfsi.core.system import ParticipantSystem

from .transfer import PointTransfer

#: the background's conservation rows whose capturing ``capturing_in_bodies`` switches off
CAPTURING_ROWS_OFF = {"all": [], "no_mass": [0], "none": [0, 1, 2, 3]}
#: the rows of the residual SUPG sees that ``supg_in_bodies`` switches off ("no_momentum": the
#: background's momentum rows, where the coupling's force would balance the residual)
SUPG_ROWS_OFF = {"all": lambda bg: [], "no_momentum": lambda bg: list(bg.momentum_rows),
                 "none": lambda bg: [0, 1, 2, 3]}


class CoupledSystem(ParticipantSystem):
    """A background and bodies joined by a coupling.

    Keeps for each body: its transfer Π, the force the fluid exerts on it (``fsi_force``, (n, d)
    [N]), and the exchanged impulse and work accumulated over accepted steps (checkpointed, so a
    restart continues the budget).

    The force a pass evaluates is not the one the step applies: the last pass's update changes
    the body's acceleration (strong: the slaved kinematics; penalty: the stiff drag's linearised
    change k (Π Δv^f − Δv^s)), and with a stiff drag that change is O(1). At ``accept_step``
    each coupling completes ``fsi_force`` with it (:meth:`complete_forces`), so that
    m a_αm = F^int + fsi_force holds on every point. The impulse ``<body>_fsi_impulse_*`` is then
    that α_m-level force integrated with the integrator's weights (:class:`AlphaImpulse`), and
    for a free body Σ m Δv equals it to round-off (Σ F^int = 0). Booking Δt × the last
    evaluation's force instead overstated the impulse by 20 % on a blast-loaded plate.
    ``<body>_fsi_work`` is Σ Δt fsi_force·v_{n+1} (a rectangle rule: not exact).
    """

    def __init__(self, background: BackgroundSolver, solids: list[ForegroundSolid],
                 levels: StepLevels, overlap: bool = True, capturing_in_bodies: str = "all",
                 capturing_margin: float = 0.0, supg_in_bodies: str = "all"):
        super().__init__(background, solids, [s.block.name for s in solids], levels)
        self.overlap = Overlap(overlap)
        self._capturing_rows = CAPTURING_ROWS_OFF[capturing_in_bodies]
        self._supg_rows = SUPG_ROWS_OFF[supg_in_bodies](background)
        masked = bool(self._capturing_rows) or bool(self._supg_rows)
        self._capturing_points = background.capturing_points() if masked else None
        if masked and self._capturing_points is None:
            key, term = (("capturing_in_bodies", "capturing") if self._capturing_rows
                         else ("supg_in_bodies", "SUPG"))
            raise SceneError(f"coupling.{key}", f"the background {type(background).__name__} "
                             f"cannot switch its {term} off", hint=f'set coupling.{key} = "all"')
        self._capturing_weight = (np.ones((len(self._capturing_points), 4))
                                  if self._capturing_rows else None)
        self._supg_weight = (np.ones((len(self._capturing_points), 4))
                             if self._supg_rows else None)
        self._capturing_margin = (capturing_margin * axis_spacing(background.control_points)
                                  if masked else 0.0)
        self.vel = list(background.velocity_components)
        self.mom = list(background.momentum_rows)
        self.transfers = [PointTransfer(background, name, s.block.shape[0])
                          for name, s in zip(self.solid_names, solids)]
        self.fsi_force = [np.zeros(s.block.shape) for s in solids]
        self._force_total = [np.zeros(s.dim) for s in solids]    # Σ fsi_force, at accept_step
        # what the system's own step advances for each body (multi-rate: a stand-in, the body
        # itself sub-cycles) and the coupling force on it
        self.stepped = list(solids)
        self.stepped_force = self.fsi_force
        self.impulse = [AlphaImpulse(self.levels, s.dim) for s in solids]
        self.work = np.zeros(len(solids))

    def mask_capturing(self) -> None:
        """Switch the background's capturing (in the rows ``capturing_in_bodies`` names) and
        the rows of the residual its SUPG term sees (those ``supg_in_bodies`` names) off at its
        quadrature points within half a point spacing (max norm) of a body point, widened by
        ``capturing_margin`` background spacings, at the points' current level; before its
        residual."""
        if self._capturing_points is None:
            return
        xq = self._capturing_points
        inside = np.zeros(len(xq), bool)
        for solid in self.stepped:
            reach = (0.5 * solid.spacing + self._capturing_margin) * (1.0 + 1e-9)
            dist, _ = cKDTree(solid.positions(level=True)).query(
                xq, p=np.inf, distance_upper_bound=reach)
            inside |= np.isfinite(dist)
        for w, rows, scale in ((self._capturing_weight, self._capturing_rows,
                                self.background.scale_capturing),
                               (self._supg_weight, self._supg_rows, self.background.scale_supg)):
            if w is not None:
                w[...] = 1.0
                w[np.ix_(inside, rows)] = 0.0
                scale(w)

    def complete_forces(self, dt: float) -> None:
        """Add the last pass's update to ``fsi_force`` (class docstring); before the commit."""
        raise NotImplementedError

    def accept_step(self, t_new: float, dt: float) -> None:
        self.complete_forces(dt)
        for i, solid in enumerate(self.solids):
            power = force_sums_into(self.fsi_force[i], solid.block.q[1], self._body_scratch[i],
                                    self._force_total[i])
            self.impulse[i].add(self._force_total[i], dt)
            self.work[i] += dt * power
        super().accept_step(t_new, dt)

    def state_dict(self) -> dict:
        state = super().state_dict()
        for i, name in enumerate(self.solid_names):
            state[f"coupling/{name}/impulse"] = self.impulse[i].total.copy()
            state[f"coupling/{name}/impulse_rate"] = self.impulse[i].rate.copy()
            state[f"coupling/{name}/force"] = self.fsi_force[i].copy()
        state["coupling/work"] = self.work.copy()
        return state

    def load_state_dict(self, state: dict) -> None:
        super().load_state_dict(state)
        arrays = {"coupling/work": self.work}
        for i, name in enumerate(self.solid_names):
            arrays[f"coupling/{name}/impulse"] = self.impulse[i].total
            arrays[f"coupling/{name}/force"] = self.fsi_force[i]
            if f"coupling/{name}/impulse_rate" in state:
                arrays[f"coupling/{name}/impulse_rate"] = self.impulse[i].rate
        # the system's state holds the participants' entries too: only the coupling's are checked
        load_state_into(state, arrays, "coupling", exact=False)
        for i, name in enumerate(self.solid_names):
            if f"coupling/{name}/impulse_rate" not in state:
                # a checkpoint from before the α-weighted impulse: the rate restarts from the force
                self.impulse[i].rate[...] = self.fsi_force[i].sum(axis=0)

    def integrals(self) -> dict[str, float]:
        out = super().integrals()
        for i, name in enumerate(self.solid_names):
            force = self.fsi_force[i].sum(axis=0)
            for k in range(len(force)):
                axis = "xyz"[k]
                out[f"{name}_fsi_force_{axis}"] = float(force[k])
                out[f"{name}_fsi_impulse_{axis}"] = float(self.impulse[i].total[k])
            out[f"{name}_fsi_work"] = float(self.work[i])
            out[f"{name}_points_outside"] = float(self.transfers[i].n_outside)
        return out


class CouplingBase(CouplingOperator):
    """Checks shared by the built-in couplings, then builds the system."""

    system_class: type

    def __init__(self, config, levels: StepLevels):
        self.config = config
        self.levels = levels

    def build_system(self, background, solids):
        if background is None or not solids:
            raise SceneError("coupling", "a coupling joins a background and at least one body")
        if self.requires_damage:
            for s in solids:
                if not s.has_damage:
                    raise SceneError("coupling", f"{type(self).__name__} weights by damage, but "
                                     f"body {s.block.name!r} has no damage model",
                                     hint="add a damage model to the body or use 'penalty'")
        return self.system_class(self.config, background, solids, self.levels)


def project_onto_gas(background: BackgroundSolver, solids, key: str, chosen: str,
                     other: str) -> None:
    """Project ``background``'s initial state onto the gas alone: the weight is 1 at the
    points farther than half a point spacing (max norm) from every body point, 0 at the others
    (the rule of :meth:`CoupledSystem.mask_capturing`). The option ``key`` = ``chosen`` asked
    for it; a background that cannot gets a SceneError that names ``other``, its other value."""
    project = getattr(background, "project_gas_only", None)
    if project is None:
        raise SceneError(key, f"{chosen!r} needs a background that projects its initial state "
                         "onto the gas alone", value=type(background).__name__,
                         hint=f"use {key.split('.')[-1]} = {other!r} with this background")

    def gas_weight(points: np.ndarray) -> np.ndarray:
        weight = np.ones(len(points))
        for solid in solids:
            dist, _ = cKDTree(solid.positions()).query(
                points, p=np.inf, distance_upper_bound=0.5 * solid.spacing * (1.0 + 1e-9))
            weight[np.isfinite(dist)] = 0.0
        return weight

    project(gas_weight)


def axis_spacing(points: np.ndarray) -> float:
    """Median gap between distinct control-point coordinates, on the finer axis [m]."""
    gaps = []
    for k in range(points.shape[1]):
        coords = np.unique(np.round(points[:, k], 12))
        if coords.size > 1:
            gaps.append(np.median(np.diff(coords)))
    return float(min(gaps)) if gaps else np.inf


def ctrl_spacing(points: np.ndarray) -> np.ndarray:
    """The median gap between distinct control-point coordinates, per axis (d,) [m]."""
    return np.array([np.median(np.diff(np.unique(np.round(points[:, k], 12))))
                     for k in range(points.shape[1])])


def basis_measure(background: BackgroundSolver) -> np.ndarray:
    """∫N_A dΩ of every control point of ``background`` (n_ctrl,), by the midpoint rule on a
    grid 8 × finer than the control points' spacing (the ``extend`` fills' ½ threshold)."""
    lo, hi = background.bounds()
    n = np.maximum(1, np.ceil((hi - lo) / (axis_spacing(background.control_points) / 8)))
    axes = [lo[k] + (np.arange(int(n[k])) + 0.5) * (hi[k] - lo[k]) / n[k]
            for k in range(len(lo))]
    pts = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, len(lo))
    idx, val, _, _ = background.basis_at(pts)
    cell = float(np.prod((hi - lo) / n))
    return cell * np.bincount(idx.ravel(), weights=val.ravel(),
                              minlength=len(background.control_points))
