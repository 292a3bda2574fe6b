"""The RKPM solid: construction (cloud, cells, shape functions, smoothed gradients) and the
time-loop methods of :class:`~blastfsi.core.interfaces.ForegroundSolid`.

Discretisation (docs/verification/rkpm.md):

* unknowns (``unknowns``): the physical nodal displacements u_J = u(x_J) (default, the
  transformation method: d = Λ⁻¹ u with Λ_JI = Ψ_I(x_J), forces Λ⁻ᵀ f), or the RK coefficients
  d_I themselves (u(x) = Σ_I Ψ_I(x) d_I; with the lumped mass this shows spurious low-frequency
  coefficient modes at supports ≥ 2h, docs/verification/rkpm.md §4);
* kinematics, total Lagrangian at each smoothing cell c: F_c = I + Σ_I d_I ⊗ b̃_I(c),
  Ḟ_c from the velocities, L_c = Ḟ_c F_c⁻¹ to the material (history per cell);
* internal force f_I = −Σ_c A_c (1 − d_c) P_c b̃_I(c), P = J σ F⁻ᵀ (damage as stress degradation);
* lumped mass m_I = ρ Σ_{c owned by I} A_c;
* stable step: dt_safety · (ω·Δt)_lim/ω_max, ω_max from power iteration on M⁻¹K at
  construction, (ω·Δt)_lim measured for the scene's ρ∞ and passes (:mod:`.stability`).
"""

from __future__ import annotations

import logging
import math

import numpy as np
import scipy.sparse
import scipy.sparse.linalg
import scipy.spatial

from blastfsi.core.blocks import Block, DtLimit, check_finite
from blastfsi.core.damage import normalised_mass_loss
from blastfsi.core.errors import InstabilityError, SceneError
from blastfsi.core.interfaces import ForegroundSolid
from blastfsi.core.levels import StepLevels
from blastfsi.core.state import copies, load_state_into, prefixed
from blastfsi.plugins.geometry.boxes import apply_velocities_into
from blastfsi.plugins.materials.compat import (
    check_damage_history,
    check_planar_history,
    planar_keywords,
)

from . import cells as cellmod
from . import kernels as K
from .shape import shape_values, smoothed_gradients

log = logging.getLogger(__name__)

ORDER = {"linear": 1, "quadratic": 2}


def body_geometry(geometry, path="geometry"):
    """(PointCloud, Cells) of a PD-generator geometry: nodes and their smoothing cells."""
    cloud = geometry.build(path)
    if geometry.shape == "rectangle":
        size = np.subtract(geometry.upper, geometry.lower)
        n = np.rint(size / geometry.spacing)
        hx, hy = size / n
        cells = cellmod.grid_cells(cloud.positions, hx, hy)
    elif geometry.shape == "hollow_square":
        hx = hy = geometry.outer / round(geometry.outer / geometry.spacing)
        cells = cellmod.grid_cells(cloud.positions, hx, hy)
    elif geometry.shape == "annulus":
        cells = cellmod.annulus_cells(geometry.center, geometry.r_inner, geometry.r_outer,
                                      geometry.spacing)
    else:
        cells = cellmod.mesh_cells(geometry.path)
    if cells.n != cloud.n:
        raise SceneError(path, f"{cells.n} smoothing cells for {cloud.n} nodes",
                         value=geometry.shape, hint="report this: the cell and node "
                         "generators disagree")
    return cloud, cells


class RKPMSolid(ForegroundSolid):
    """A 2D RKPM body with stabilised conforming nodal integration."""

    dim = 2

    def __init__(self, config, material, damage, levels: StepLevels, cloud=None, cells=None):
        self.config = config
        self.material = material
        self.damage_model = damage
        self.levels = levels
        if (cloud is None) != (cells is None):
            raise ValueError("pass both cloud and cells, or neither")
        if cloud is None:
            cloud, cells = body_geometry(config.geometry)
        check_damage_history(material, damage)
        self.cloud = cloud
        self.spacing = float(cloud.spacing)
        h = self.spacing
        nodes = np.array(cloud.positions, dtype=float)
        if config.jitter > 0:
            rng = np.random.default_rng(config.seed)
            nodes += rng.uniform(-config.jitter, config.jitter, size=nodes.shape) * h
        self.reference_positions = np.ascontiguousarray(nodes)
        n = len(nodes)
        self.n = n
        self.order = ORDER[config.basis]
        self.support_length = float(config.support_length_factor * h)
        self.rect = config.support == "rectangular"
        self.node_cells = cells
        icells = cellmod.subdivide(cells) if config.integration == "scni_subcells" else cells
        self.cells = icells
        self.area = np.ascontiguousarray(icells.areas())
        if np.any(self.area <= 0):
            raise SceneError("geometry", "smoothing cells must be counter-clockwise polygons "
                             "with positive area", value=float(self.area.min()))
        self.owner = np.ascontiguousarray(icells.owner, dtype=np.int64)
        self.volumes = np.bincount(self.owner, self.area, minlength=n)
        if np.any(self.volumes <= 0):
            i = int(np.argmin(self.volumes))
            raise SceneError("geometry", f"node {i} owns no smoothing cell", value=i)
        self.density = float(material.density)
        self.masses = self.density * self.volumes
        self.youngs_modulus = float(material.youngs_modulus)
        self.has_damage = damage is not None

        tree = scipy.spatial.cKDTree(self.reference_positions)
        self.quadrature = cellmod.edge_quadrature(icells, config.edge_points, tol=1e-6 * h)
        (self._g_off, self._g_nbr, self._grad), self._qshape = smoothed_gradients(
            self.quadrature, icells.n, self.area, self.reference_positions,
            self.support_length, self.rect, self.order, "solid", tree)
        self._by_node = K.node_entries(self._g_off, self._g_nbr, n)  # the force's gather order
        # Ψ_I at the nodes: physical displacement for output, u(x_J) = Σ_I Ψ_I(x_J) d_I
        self._n_off, self._n_nbr, self._n_val = shape_values(
            self.reference_positions, self.reference_positions, self.support_length, self.rect,
            self.order, "solid", tree)
        self._tree = tree
        self.nodal = config.unknowns == "nodal"
        if self.nodal:
            lam = scipy.sparse.csr_matrix((self._n_val, self._n_nbr, self._n_off),
                                          shape=(n, n))
            self._lu = scipy.sparse.linalg.splu(lam.tocsc())

        nc = icells.n
        self.n_cells = nc
        self._hist_old = material.initial_history(nc)
        self._hist_new = material.initial_history(nc)
        self._planar = planar_keywords(material)  # the history is plane strain (materials.compat)
        self._F = np.zeros((nc, 2, 2))
        self._F[:, 0, 0] = self._F[:, 1, 1] = 1.0
        self._fd = np.zeros((n, 2))
        self._J = np.ones(nc)
        self._cauchy = np.zeros((nc, 3, 3))
        self._piola = np.zeros((nc, 2, 2))
        self._piola_old = np.zeros((nc, 2, 2))
        self._F_old = self._F.copy()
        self._F_end = self._F.copy()
        self._J_end = np.ones(nc)
        self._L_inc = np.zeros((nc, 2, 2))
        self._dF = np.zeros((nc, 2, 2))
        self._P_sum = np.zeros((nc, 2, 2))
        self._piola_end = np.zeros((nc, 2, 2))
        self._damage = np.zeros(nc)
        self._damage_trial = np.zeros(nc)
        self._scale = np.ones(nc)
        self._have_trial = False
        self.stress_work = 0.0

        self.block = Block.zeros(f"body:{config.name}", 2, n, 2, components=("ux", "uy"))
        self._init_velocity()
        self._body = np.asarray(config.body_force, dtype=float)[None, :] * self.volumes[:, None]
        self._has_body = bool(np.any(self._body != 0))
        self.omega_max = self._estimate_omega_max()
        #: ω·Δt limit of the integrator's explicit step on an order-2 block (measured)
        self.omega_dt_limit = levels.omega_dt_limit()
        log.debug("rkpm body %r: %d nodes, %d smoothing cells, support %.3g m, %d gradient "
                  "entries", config.name, n, nc, self.support_length, len(self._g_nbr))

    # ------------------------------------------------------------------ construction helpers
    def _init_velocity(self):
        cfg = self.config
        apply_velocities_into(self.block, self.reference_positions, cfg.initial_velocity,
                              cfg.prescribed_velocity)

    # ------------------------------------------------------------------ time loop
    def internal_force_into(self, t: float, dt: float, out: np.ndarray) -> None:
        d = self.coefficients(self.block.qa[0])
        K.kinematics_into(self._g_off, self._g_nbr, self._grad, d, self._F, self._J)
        # the stress at the α-level configuration: advance the material from t_n by the
        # displacement increment (not by v_α Δt, which would give the end-of-step stress and
        # make the scheme dissipative, docs/verification/rkpm.md §3)
        K.incremental_gradient_into(self._F, self._F_old, dt, self._L_inc)
        self.material.update_stress_into(self._L_inc, dt, self._hist_old, self._hist_new,
                                         self._cauchy, **self._planar)
        K.piola_into(self._F, self._J, self._cauchy, self._scale, self._piola)
        if self.nodal:
            K.force_into(*self._by_node, self._grad, self.area, self._piola, self._fd)
            out[...] = self._lu.solve(self._fd, trans="T")
        else:
            K.force_into(*self._by_node, self._grad, self.area, self._piola, out)
        if self._has_body:
            out += self._body
        self._have_trial = True

    def accept_step(self, t_new: float, dt: float) -> None:
        if not self._have_trial:
            return
        self._have_trial = False
        # commit the material at the end-of-step configuration F_{n+1}
        K.kinematics_into(self._g_off, self._g_nbr, self._grad,
                          self.coefficients(self.block.q[0]), self._F_end, self._J_end)
        K.incremental_gradient_into(self._F_end, self._F_old, dt, self._L_inc)
        self.material.update_stress_into(self._L_inc, dt, self._hist_old, self._hist_new,
                                         self._cauchy, **self._planar)
        K.piola_into(self._F_end, self._J_end, self._cauchy, self._scale, self._piola_end)
        # stress work over the step, trapezoidal in P : dF
        np.subtract(self._F_end, self._F_old, out=self._dF)
        self._P_sum[...] = self._piola_old
        self._P_sum += self._piola_end
        self.stress_work += float(0.5 * np.einsum("c,cij,cij->", self.area, self._P_sum,
                                                  self._dF))
        np.copyto(self._F_old, self._F_end)
        for key, new in self._hist_new.items():
            np.copyto(self._hist_old[key], new)
        if self.damage_model is not None:
            self.damage_model.update_damage_into(self._cauchy, self._hist_new, self._damage,
                                                 self._damage_trial)
            np.maximum(self._damage_trial, self._damage, out=self._damage_trial)
            if np.any(self._damage_trial > self._damage):
                np.copyto(self._damage, self._damage_trial)
                np.subtract(1.0, self._damage, out=self._scale)
                # the committed Piola stress carries the new degradation
                K.piola_into(self._F_end, self._J_end, self._cauchy, self._scale,
                             self._piola_end)
        np.copyto(self._piola_old, self._piola_end)

    def stable_dt(self) -> DtLimit:
        dt = self.config.dt_safety * self.omega_dt_limit / self.omega_max
        return DtLimit(dt, f"rkpm solid {self.config.name!r}: {self.config.dt_safety:g}·"
                           f"{self.omega_dt_limit:.3g}/ω_max (ω_max = {self.omega_max:.4g} rad/s "
                           f"by power iteration; ω·Δt limit of {self.levels.label}; h/c_p = "
                           f"{self.spacing / self.material.wave_speed():.3g} s)")

    def wave_speed(self) -> float:
        """The material's plane-strain P-wave speed [m/s]."""
        return self.material.wave_speed()

    def _estimate_omega_max(self, iters: int = 60, margin: float = 1.02) -> float:
        """sqrt of the largest eigenvalue of M⁻¹K (undamaged small-strain stiffness in the
        unknowns' space), by power iteration; ``margin`` covers its convergence from below."""
        k = self.linear_stiffness()
        minv = 1.0 / np.repeat(self.masses, 2)
        rng = np.random.default_rng(12345)
        x = rng.standard_normal(2 * self.n)
        lam = 0.0
        for _ in range(iters):
            if self.nodal:
                y = self._lu.solve(x.reshape(-1, 2)).ravel()
                y = self._lu.solve((k @ y).reshape(-1, 2), trans="T").ravel()
            else:
                y = k @ x
            y *= minv
            lam_new = float(np.linalg.norm(y) / np.linalg.norm(x))
            x = y / np.linalg.norm(y)
            if abs(lam_new - lam) <= 1e-4 * lam_new:
                lam = lam_new
                break
            lam = lam_new
        return margin * math.sqrt(lam)

    def coefficients(self, nodal_values: np.ndarray) -> np.ndarray:
        """RK coefficients (n, k) of a field given by the block's unknowns (n, k)."""
        if self.nodal:
            return self._lu.solve(np.ascontiguousarray(nodal_values, dtype=float))
        return nodal_values

    def damage(self) -> np.ndarray:
        return self._per_node(self._damage)

    def _per_node(self, values):
        """Area-weighted mean over each node's smoothing cells."""
        return np.bincount(self.owner, self.area * values, minlength=self.n) / self.volumes

    def mass_loss(self) -> float:
        """Normalised mass loss (paper Eq. 24): mass of nodes with d ≥ 0.99 over the total."""
        return normalised_mass_loss(self.masses, self.damage())

    def strain_energy(self) -> float:
        """Accumulated stress work Σ_c A_c ∫ P : dF [J/m] (trapezoidal per step)."""
        return self.stress_work

    def kinetic_energy(self) -> float:
        """½ Σ m_I |v_I|² [J/m] with the lumped mass and the coefficient velocities."""
        return float(0.5 * np.sum(self.masses[:, None] * self.block.q[1] ** 2))

    def nodal_values(self, unknowns: np.ndarray) -> np.ndarray:
        """Physical values at the nodes (n, k) of a field given by the block's unknowns."""
        return unknowns.copy() if self.nodal else self.interpolate(unknowns)

    def interpolate(self, coefficients: np.ndarray) -> np.ndarray:
        """Field values at the nodes, Σ_I Ψ_I(x_J) c_I (n, k), from RK coefficients (n, k)."""
        coefficients = np.ascontiguousarray(coefficients, dtype=float)
        out = np.empty_like(coefficients)
        K.interpolate_into(self._n_off, self._n_nbr, self._n_val, coefficients, out)
        return out

    def shape_matrix(self, points: np.ndarray) -> scipy.sparse.csr_matrix:
        """Sparse (m, n) matrix of Ψ_I(x_p) at reference points (m, 2)."""
        off, nbr, val = shape_values(np.asarray(points, float), self.reference_positions,
                                     self.support_length, self.rect, self.order, "points",
                                     self._tree)
        return scipy.sparse.csr_matrix((val, nbr, off), shape=(len(points), self.n))

    def point_data(self) -> dict[str, np.ndarray]:
        s = self._hist_old["stress"]
        r = self._hist_old["rotation"]
        sig = np.einsum("cab,cbd,ced->cae", r, s, r)
        data = {"displacement": self.nodal_values(self.block.q[0]),
                "velocity": self.nodal_values(self.block.q[1]),
                "damage": self.damage(),
                "stress_xx": self._per_node(sig[:, 0, 0]),
                "stress_yy": self._per_node(sig[:, 1, 1]),
                "stress_xy": self._per_node(sig[:, 0, 1]),
                "stress_zz": self._per_node(sig[:, 2, 2]),
                "jacobian": self._per_node(self._J_end)}
        if "eqps" in self._hist_old:
            data["plastic_strain"] = self._per_node(self._hist_old["eqps"])
        return data

    def check(self, step: int, t: float, dt: float) -> None:
        check_finite(self.block, f"RKPM body {self.config.name!r}", self.reference_positions,
                     step, t, dt, self.stable_dt().dt)
        bad = ~(self._J_end > 0)
        if bad.any():
            c = int(np.argmax(bad))
            i = int(self.owner[c])
            raise InstabilityError(
                f"non-positive Jacobian J = {self._J_end[c]:.3g} in RKPM body "
                f"{self.config.name!r}", step=step, time=t,
                where=f"smoothing cell {c} of node {i} at X = {self.reference_positions[i]}",
                stable_dt=self.stable_dt().dt, dt=dt,
                hint="the body inverted: reduce the time step or the loading, or add damage")

    # ------------------------------------------------------------------ linear analysis
    def linear_stiffness(self) -> scipy.sparse.csr_matrix:
        """Small-strain plane-strain stiffness K (2n, 2n) in RK-coefficient space, dofs
        interleaved (2I + component), from the same smoothed gradients: K = Σ_c A_c B_cᵀ C B_c
        (undamaged). With nodal unknowns the stiffness is Λ⁻ᵀ K Λ⁻¹ (see :meth:`to_unknowns`)."""
        e, nu = self.youngs_modulus, self.material.poisson_ratio
        lam = e * nu / ((1 + nu) * (1 - 2 * nu))
        mu = e / (2 * (1 + nu))
        rows = np.repeat(np.arange(self.n_cells), np.diff(self._g_off))
        bx = scipy.sparse.csr_matrix((self._grad[:, 0], (rows, self._g_nbr)),
                                     shape=(self.n_cells, self.n))
        by = scipy.sparse.csr_matrix((self._grad[:, 1], (rows, self._g_nbr)),
                                     shape=(self.n_cells, self.n))
        a = scipy.sparse.diags(self.area)
        kxx = (lam + 2 * mu) * bx.T @ a @ bx + mu * by.T @ a @ by
        kyy = (lam + 2 * mu) * by.T @ a @ by + mu * bx.T @ a @ bx
        kxy = lam * bx.T @ a @ by + mu * by.T @ a @ bx
        k = scipy.sparse.bmat([[kxx, kxy], [kxy.T, kyy]]).tocsr()
        perm = np.arange(2 * self.n).reshape(2, self.n).T.ravel()  # interleave x, y
        return k[perm][:, perm].tocsr()

    def to_unknowns(self, coefficient_force: np.ndarray) -> np.ndarray:
        """A force (n, k) conjugate to the RK coefficients, expressed for the block's unknowns."""
        if self.nodal:
            return self._lu.solve(np.ascontiguousarray(coefficient_force, float), trans="T")
        return coefficient_force

    def boundary_force(self, traction) -> np.ndarray:
        """Forces (n, 2) [N/m] conjugate to the RK coefficients of a traction
        ``traction(points (m,2), normals (m,2)) → (m, 2)`` [Pa] on the body's boundary, on the
        SCNI edge quadrature points (:meth:`to_unknowns` maps them to the block's unknowns)."""
        quad = self.quadrature
        b = quad.boundary
        pts, w, nrm = quad.boundary_points()
        t = np.asarray(traction(pts, nrm), dtype=float)
        q_off, q_nbr, q_val = self._qshape
        rows_all = np.repeat(np.arange(len(quad.points)), np.diff(q_off))
        keep = b[rows_all]
        # map quadrature point index → boundary index
        bidx = -np.ones(len(quad.points), dtype=np.int64)
        bidx[np.nonzero(b)[0]] = np.arange(b.sum())
        r = bidx[rows_all[keep]]
        out = np.zeros((self.n, 2))
        for c in range(2):
            np.add.at(out[:, c], q_nbr[keep], q_val[keep] * w[r] * t[r, c])
        return out

    # ------------------------------------------------------------------ checkpoints
    def _state_arrays(self) -> dict[str, np.ndarray]:
        return {**self.block.state_arrays(), "cell_damage": self._damage, "F_old": self._F_old,
                "piola_old": self._piola_old, **prefixed("history", self._hist_old)}

    def state_dict(self) -> dict:
        return copies(self._state_arrays()) | {"stress_work": float(self.stress_work)}

    def load_state_dict(self, state: dict) -> None:
        scalars = load_state_into(state, self._state_arrays(), f"RKPM body {self.config.name!r}",
                                  scalars=("stress_work",))
        self.block.reset_levels()
        self.stress_work = scalars["stress_work"]
        np.subtract(1.0, self._damage, out=self._scale)
        check_planar_history(self.material, self._hist_old, f"RKPM body {self.config.name!r}")
        for key, arr in self._hist_old.items():
            np.copyto(self._hist_new[key], arr)
        self._have_trial = False
