"""The peridynamic body: orchestration of the kernels behind the ForegroundSolid interface.

The body owns what every force model shares: the point cloud, the families (CSR bond lists),
masses, per-pair damage (committed and trial), free points, the reference kernel weights and
shape masses (damage output, total Lagrangian), loads and checkpoints. Its force model is chosen
once, from ``config.model`` / ``config.update`` (:mod:`.forces`), each in its own module:

* correspondence, semi-Lagrangian (default, :mod:`.forces.semi_lagrangian`);
* correspondence, total-Lagrangian (:mod:`.forces.total_lagrangian`);
* bond-based PMB (:mod:`.forces.pmb`).

History is per pair (unordered bond), double-buffered: ``internal_force_into`` writes trial
history from the committed one; ``accept_step`` commits it, advances damage (irreversible), marks
free points (more than ``free_point_fraction`` of the bonds broken: their remaining bonds break
too, which keeps the forces pairwise) and recomputes what damage invalidates.
"""

from __future__ import annotations

import logging

import numpy as np

from blastfsi.core import debug
from blastfsi.core.blocks import Block, DtLimit, check_finite
from blastfsi.core.damage import normalised_mass_loss
from blastfsi.core.errors import InstabilityError, SceneError
from blastfsi.core.interfaces import ForegroundSolid
from blastfsi.core.levels import StepLevels
from blastfsi.core.state import copies, load_state_into
from blastfsi.plugins.geometry.boxes import apply_velocities_into, traction_forces
from blastfsi.plugins.geometry.cloud import PointCloud
from blastfsi.plugins.materials.compat import check_damage_history

from . import kernels as K
from .families import BROKEN, bonds_crossing, build_families
from .forces import force_model_for

log = logging.getLogger(__name__)


class PDSolid(ForegroundSolid):
    """A 2D peridynamic body (see the module docstring); ``forces`` is its force model."""

    dim = 2

    def __init__(self, config, material, damage, levels: StepLevels,
                 cloud: PointCloud | None = None):
        self.config = config
        self.material = material
        self.damage_model = damage
        self.levels = levels
        #: level of the force in the step, t_n + α_f Δt (the integrator's α_f)
        self.alpha_f = levels.alpha_f
        cloud = cloud if cloud is not None else config.geometry.build("geometry")
        if cloud.dim != 2:
            raise SceneError("geometry", "the PD solid is two-dimensional", value=cloud.dim)
        self.cloud = cloud
        self.reference_positions = np.ascontiguousarray(cloud.positions, dtype=float)
        #: the same points in the body frame (the cloud's exact offsets from its centre): every
        #: sum over a family uses these, so a set-up symmetric about the body's centre line
        #: stays bitwise symmetric (geometry.cloud); bond vectors are the same to rounding
        self.local_positions = np.ascontiguousarray(cloud.local_positions, dtype=float)
        self.volumes = np.ascontiguousarray(cloud.volumes, dtype=float)
        self.spacing = float(cloud.spacing)
        self.delta = float(config.horizon_factor * self.spacing)
        self.density = float(material.density)
        self.masses = self.density * self.volumes
        self.youngs_modulus = float(material.youngs_modulus)
        force_model = force_model_for(config)
        force_model.check_parts(config, damage)
        check_damage_history(material, damage)
        self.has_damage = damage is not None or force_model.breaks_bonds(config)
        n = len(self.volumes)
        self.n = n
        self.fam = build_families(self.local_positions, self.delta, config.support)
        fam = self.fam
        self._offsets = fam.offsets
        self._nbr = fam.neighbors
        self._pair_of = fam.pair_of
        self._rev = fam.reverse
        self._pairs = fam.pairs
        self._rect = config.support == "rectangular"
        npair, ndir = fam.n_pairs, fam.n_directed
        counts = fam.counts()
        if np.any(counts == 0):
            i = int(np.argmin(counts))
            raise SceneError("geometry", f"point {i} at {self.reference_positions[i]} has no "
                             f"neighbour within the horizon δ = {self.delta:g} m",
                             value=config.horizon_factor,
                             hint="increase horizon_factor or check the spacing")

        self.block = Block.zeros(f"body:{config.name}", 2, n, 2, components=("ux", "uy"))
        self._init_loads()

        # per-pair damage (committed and trial) and free points
        self._damage = np.zeros(npair)
        self._damage_trial = np.zeros(npair)
        for seg in config.precracks:
            cut = bonds_crossing(self.reference_positions, self._pairs, seg.start, seg.end)
            self._damage[cut] = 1.0
        self.free = np.zeros(n, dtype=bool)
        self._broken_frac = np.zeros(n)

        # reference weights (damage output, total Lagrangian)
        self._omega0_ref = np.empty(ndir)
        self._omega_ref = np.empty(ndir)
        self._m0_ref = np.empty(n)
        #: the directed bond i→j (i < j) of each pair
        self._pair_dir = fam.pair_directions()
        self._d_n = np.zeros((n, 2))     # committed displacement d_n
        self._have_trial = False
        self._apply_free_points()
        self.reference_weights()
        self.forces = force_model(self)
        self._debug = debug.enabled()   # read once, as the integrator does

    # ------------------------------------------------------------------ construction helpers
    def _init_loads(self):
        cfg = self.config
        apply_velocities_into(self.block, self.reference_positions, cfg.initial_velocity,
                              cfg.prescribed_velocity)
        self._body = np.asarray(cfg.body_force, dtype=float)
        self._edge_force = (traction_forces(self.reference_positions, self.volumes,
                                            cfg.tractions) if cfg.tractions else None)

    def reference_kernel_weights(self) -> None:
        """Reference kernel weights ω⁰ (undamaged) and ω (damaged) of every directed bond."""
        K.kernel_weights_into(self.local_positions, self._offsets, self._nbr, self._pair_of,
                              self._damage, self.delta, self._rect, self._omega0_ref,
                              self._omega_ref)

    def reference_weights(self) -> None:
        """Reference kernel weights and the undamaged shape mass m⁰_i = Σ_j ω⁰_ij V_j."""
        self.reference_kernel_weights()
        K.shape_mass_into(self._omega0_ref, self.volumes, self._offsets, self._nbr, self._m0_ref)

    def _apply_free_points(self) -> bool:
        """Mark free points; break their remaining bonds. True if anything changed."""
        K.broken_fraction_into(self._offsets, self._pair_of, self._damage, BROKEN,
                               self._broken_frac)
        free = self._broken_frac > self.config.free_point_fraction
        new = free & ~self.free
        if not new.any():
            return False
        self.free |= free
        own_free = np.repeat(new, np.diff(self._offsets))
        self._damage[self._pair_of[own_free]] = 1.0
        return True

    # ------------------------------------------------------------------ the interface
    def internal_force_into(self, t: float, dt: float, out: np.ndarray) -> None:
        self.forces.force_into(self.block.qa, dt, out)
        if self._body[0] != 0.0 or self._body[1] != 0.0:
            out += self._body[None, :] * self.volumes[:, None]
        if self._edge_force is not None:
            out += self._edge_force
        self._have_trial = True
        if self._debug:
            self._debug_check(out)

    def _debug_check(self, out):
        """BLASTFSI_DEBUG=1: shapes and finiteness of the kernels' outputs, named."""
        arrays = {"force": out, **self.forces.debug_arrays()}
        for name, arr in arrays.items():
            if not np.all(np.isfinite(arr)):
                bad = int(np.argwhere(~np.isfinite(arr.reshape(len(arr), -1)).all(1))[0, 0])
                raise AssertionError(f"PD body {self.config.name!r}: non-finite {name} at "
                                     f"index {bad} (kernel output)")
        if out.shape != self.block.shape:
            raise AssertionError(f"force shape {out.shape}, expected {self.block.shape}")

    def accept_step(self, t_new: float, dt: float) -> None:
        if not self._have_trial:
            np.copyto(self._d_n, self.block.q[0])
            return
        self._have_trial = False
        grew = self.forces.commit_into(dt, self._damage)
        np.copyto(self._d_n, self.block.q[0])
        if grew:
            while self._apply_free_points():
                pass
            self.forces.damage_changed()

    def stable_dt(self) -> DtLimit:
        c = self.forces.stable_speed()
        return DtLimit(self.config.dt_safety * self.spacing / c,
                       f"pd solid {self.config.name!r}: {self.config.dt_safety:g}·h/c_p "
                       f"(h = {self.spacing:.3g} m, c_p = {c:.4g} m/s)")

    def wave_speed(self) -> float:
        """Plane-strain P-wave speed [m/s] (the force model's: PMB, its lattice's mean)."""
        return self.forces.wave_speed()

    @property
    def stress_work(self) -> float:
        """Accumulated stress work [J/m] (correspondence; 0 for PMB)."""
        return self.forces.stress_work

    def damage(self) -> np.ndarray:
        out = np.zeros(self.n)
        if self.has_damage or self.config.precracks:
            K.point_average_into(self._omega0_ref, self.volumes, self._offsets, self._nbr,
                                 self._pair_of, self._damage, self._m0_ref, out)
            out[self.free] = 1.0
        return out

    @property
    def bond_damage(self) -> np.ndarray:
        """Damage per pair (n_pairs,) (read-only view)."""
        view = self._damage.view()
        view.flags.writeable = False
        return view

    def mass_loss(self) -> float:
        """Normalised solid mass loss (paper Eq. 24): mass of points with d ≥ 0.99 / total."""
        return normalised_mass_loss(self.masses, self.damage())

    def strain_energy(self) -> float:
        """Stored energy [J/m]: PMB potential, or the accumulated stress work (correspondence)."""
        return self.forces.strain_energy()

    def point_stress(self) -> np.ndarray:
        """Point Cauchy stress (n, 3, 3): kernel-weighted average of the committed bond stress."""
        return self.forces.point_stress()

    def point_data(self) -> dict[str, np.ndarray]:
        data = {"displacement": self.block.q[0].copy(), "velocity": self.block.q[1].copy(),
                "damage": self.damage(), "free": self.free.astype(np.int8),
                "jacobian": self.forces.jac.copy()}
        data.update(self.forces.point_data())
        return data

    def check(self, step: int, t: float, dt: float) -> None:
        check_finite(self.block, f"PD body {self.config.name!r}", self.reference_positions,
                     step, t, dt, self.stable_dt().dt)
        jac, spans = self.forces.jacobian_to_check()
        # free points and points whose family no longer spans the plane carry no deformation
        bad = ~(jac > 0) & ~self.free & spans
        if bad.any():
            i = int(np.argmax(bad))
            raise InstabilityError(
                f"non-positive Jacobian J = {jac[i]:.3g} in PD body {self.config.name!r}",
                step=step, time=t, where=f"point {i} at X = {self.reference_positions[i]}",
                stable_dt=self.stable_dt().dt, dt=dt,
                hint="the body inverted: reduce the time step or the loading, or add damage")

    # ------------------------------------------------------------------ checkpoints
    def _state_arrays(self) -> dict[str, np.ndarray]:
        return {**self.block.state_arrays(), "bond_damage": self._damage, "free": self.free,
                **self.forces.state_arrays()}

    def state_dict(self) -> dict:
        return copies(self._state_arrays()) | {"stress_work": float(self.stress_work)}

    def load_state_dict(self, state: dict) -> None:
        scalars = load_state_into(state, self._state_arrays(), f"PD body {self.config.name!r}",
                                  scalars=("stress_work",))
        self.block.reset_levels()
        self.forces.stress_work = scalars["stress_work"]
        self._have_trial = False
        np.copyto(self._d_n, self.block.q[0])
        self.forces.restored()
