"""The peridynamic solid: orchestration of the kernels behind the ForegroundSolid interface.

Three force models share one object (chosen by ``config.model`` / ``config.update``):

* correspondence, semi-Lagrangian (default): kernel weights, RK gradient weights, volumes and
  bond vectors of the current configuration; L_i = Σ (v_j − v_i) ⊗ φ̂_ij v_j, bond-associative
  L_ij (notes §c.3), hypoelastic material per bond, force from σ_ij (notes §c.4), undamaged m;
  J_{n+1} = J_n (1 + Δt tr L_i) per point;
* correspondence, total-Lagrangian: reference weights (recomputed when damage grows), F_i and Ḟ_i
  from displacements and velocities, bond F_ij, L_ij = Ḟ_ij F_ij⁻¹, P_ij = J σ F⁻ᵀ;
* bond-based PMB: pairwise central force c s ŷ, micromodulus c matched to the plane-strain bulk
  modulus for ν = 1/4 on the bulk family, stiffened near surfaces (surface correction), bonds
  break irreversibly when s > s0 (given, or calibrated to the family from G0).

History is per pair (unordered bond), double-buffered: ``internal_force_into`` writes trial
history from the committed one; ``accept_step`` commits it, advances damage (irreversible), marks
free points (more than ``free_point_fraction`` of the bonds broken: their remaining bonds break
too, which keeps the forces pairwise) and recomputes what damage invalidates.
"""

from __future__ import annotations

import logging
import math

import numpy as np

from blastfsi.core import debug
from blastfsi.core.blocks import Block, DtLimit, check_finite
from blastfsi.core.damage import normalised_mass_loss
from blastfsi.core.errors import InstabilityError, SceneError
from blastfsi.core.interfaces import ForegroundSolid
from blastfsi.core.levels import StepLevels
from blastfsi.plugins.materials.compat import check_damage_history

from . import kernels as K
from .families import bonds_crossing, build_families
from .geometry import PointCloud, apply_velocities_into, traction_forces

log = logging.getLogger(__name__)

#: a bond with damage at or above this counts as broken
BROKEN = 1.0 - 1e-12
#: Poisson ratio implied by the bond-based model in plane strain
PMB_POISSON = 0.25


def lattice_p_speeds(xi: np.ndarray, weight: np.ndarray, micromodulus: float,
                     density: float, n_dir: int = 180) -> np.ndarray:
    """Long-wave P speed [m/s] of a PMB lattice for directions k·180°/n_dir, k = 0…n_dir−1.

    A plane wave u = U exp(i k e·x) of a family with bonds ``xi`` (m, 2) and weights |ξ|V_j
    (m,): ρ ω² U = k² Q U with the acoustic tensor Q = ½ c Σ |ξ| V_j (n·e)² n⊗n (n = ξ/|ξ|,
    from 1 − cos(k·ξ) ≈ (k·ξ)²/2); the P speed is √(λ_max(Q)/ρ).
    """
    n = xi / np.linalg.norm(xi, axis=1)[:, None]
    theta = np.arange(n_dir) * (math.pi / n_dir)
    proj = (np.cos(theta)[:, None] * n[None, :, 0] + np.sin(theta)[:, None] * n[None, :, 1])
    w = 0.5 * micromodulus * weight[None, :] * proj ** 2
    q = np.einsum("dm,ma,mb->dab", w, n, n)
    return np.sqrt(np.linalg.eigvalsh(q)[:, -1] / density)


def surface_factors(n: int, own: np.ndarray, nbr: np.ndarray, weight: np.ndarray,
                    bulk: float) -> np.ndarray:
    """Per-point surface correction g (n,) of the n points of a PMB: bond i–j is stiffened by
    ½(g_i + g_j).

    A family cut by a surface or a pre-crack is short of the bulk's Σ_j |ξ|V_j (``weight`` per
    directed bond, 0 for a pre-cut one), so a uniform expansion would store less energy there.
    g solves Σ_j ½(g_i + g_j) w_ij = Σ_bulk for every point (sparse, positive definite where
    every point has a bond; conjugate gradients from g = Σ_bulk/Σ_i): each point then stores
    the bulk's energy density 2(λ + μ)e² under a uniform expansion e. Points without bonds get 1.
    """
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla

    total = np.bincount(own, weights=weight, minlength=n)
    live = total > 0
    guess = np.where(live, bulk / np.where(live, total, 1.0), 1.0)
    mat = (sp.csr_matrix((0.5 * weight, (own, nbr)), shape=(n, n))
           + sp.diags(np.where(live, 0.5 * total, 1.0)))
    rhs = np.where(live, bulk, 1.0)
    g, info = spla.cg(mat, rhs, x0=guess, rtol=1e-10, maxiter=2000)
    if info != 0 or not np.all(g > 0):
        log.warning("PMB surface correction: the exact factors did not converge (cg info %d, "
                    "min %.3g); using Σ_bulk/Σ_i per point", info, float(np.min(g)))
        return guess
    return g


class PDSolid(ForegroundSolid):
    """A 2D peridynamic body (see the module docstring)."""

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
        self.volumes = np.ascontiguousarray(cloud.volumes, dtype=float)
        self.spacing = float(cloud.spacing)
        self.delta = float(config.horizon_factor * self.spacing)
        self.density = float(material.density)
        self.masses = self.density * self.volumes
        self.youngs_modulus = float(material.youngs_modulus)
        self.bond_based = config.model == "bond_based"
        self.total_lagrangian = config.update == "total_lagrangian"
        if self.bond_based and damage is not None:
            raise SceneError("damage", "the bond-based model breaks bonds by critical stretch "
                             "and takes no damage model", value=type(damage).__name__,
                             hint="set solid critical_stretch = s0 and remove the damage table, "
                                  "or use model = 'correspondence'")
        check_damage_history(material, damage)
        self.has_damage = damage is not None or (self.bond_based and (
            config.critical_stretch is not None or config.fracture_energy is not None))
        n = len(self.volumes)
        self.n = n
        self.fam = build_families(self.reference_positions, self.delta, config.support)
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
        self._init_velocity()

        # per-pair damage (committed and trial) and free points
        self._damage = np.zeros(npair)
        self._damage_trial = np.zeros(npair)
        for seg in config.precracks:
            cut = bonds_crossing(self.reference_positions, self._pairs, seg.start, seg.end)
            self._damage[cut] = 1.0
        self.free = np.zeros(n, dtype=bool)
        self._broken_frac = np.zeros(n)

        # reference weights (output, total Lagrangian, degenerate-family check)
        self._k = 2 if config.rk_order == 1 else 5
        self._tol = float(config.moment_rtol) * self.delta ** 2
        self._omega0_ref = np.empty(ndir)
        self._omega_ref = np.empty(ndir)
        self._m0_ref = np.empty(n)
        self._phi_ref = np.empty((ndir, 2))
        self._rank = np.empty(n, dtype=np.int64)
        self._pair_dir = np.empty(npair, dtype=np.int64)
        own = fam.owners()
        first = own < self._nbr
        self._pair_dir[self._pair_of[first]] = np.nonzero(first)[0]
        self._x = np.empty((n, 2))
        self._d_n = np.zeros((n, 2))     # committed displacement d_n
        self._dinc = np.zeros((n, 2))
        self._force_work = np.empty((n, 2))
        self._have_trial = False
        self._last_dt = 0.0
        self.stress_work = 0.0
        self._stress_work_trial = 0.0
        self._apply_free_points()
        self._reference_weights(check=not self.bond_based)

        if self.bond_based:
            self._init_pmb()
        else:
            self._init_correspondence()

    # ------------------------------------------------------------------ construction helpers
    def _init_velocity(self):
        cfg = self.config
        apply_velocities_into(self.block, self.reference_positions, cfg.initial_velocity,
                              cfg.prescribed_velocity)
        self._body = np.asarray(cfg.body_force, dtype=float)
        self._edge_force = (traction_forces(self.reference_positions, self.volumes,
                                            cfg.tractions) if cfg.tractions else None)

    def _reference_weights(self, check: bool):
        K.kernel_weights_into(self.reference_positions, self._offsets, self._nbr, self._pair_of,
                              self._damage, self.delta, self._rect, self._omega0_ref,
                              self._omega_ref)
        K.shape_mass_into(self._omega0_ref, self.volumes, self._offsets, self._nbr, self._m0_ref)
        if self.bond_based:
            return
        K.rk_gradient_weights_into(self.reference_positions, self.volumes, self._offsets,
                                   self._nbr, self._omega_ref, self.delta, self.config.rk_order,
                                   self._tol, self._phi_ref, self._rank)
        if check:
            counts = self.fam.counts()
            # judge the families themselves: points with pre-cut bonds are the user's choice
            intact = self._broken_frac == 0.0
            bad = np.nonzero((self._rank < 2) & intact)[0]
            if len(bad):
                i = int(bad[0])
                raise SceneError(
                    "geometry", f"{len(bad)} point(s) have a degenerate family (no 2D gradient "
                    f"can be formed); point {i} at {self.reference_positions[i]} has "
                    f"{counts[i]} neighbours and moment-matrix rank {self._rank[i]} < 2 "
                    f"(horizon_factor = {self.config.horizon_factor})",
                    value=int(self._rank[i]),
                    hint="increase horizon_factor, or make the body at least a few spacings "
                         "thick (a single row of points has collinear bonds)")
            weak = np.nonzero((self._rank < self._k) & intact)[0]
            if len(weak):
                i = int(weak[0])
                log.warning("%d point(s) have a rank-deficient moment matrix for rk_order = %d "
                            "(e.g. point %d at %s: %d neighbours, rank %d < %d); the truncated "
                            "inverse keeps linear but not quadratic consistency there",
                            len(weak), self.config.rk_order, i, self.reference_positions[i],
                            counts[i], self._rank[i], self._k)

    def _init_correspondence(self):
        n, npair, ndir = self.n, self.fam.n_pairs, self.fam.n_directed
        mat = self.material
        self._hist_old = mat.initial_history(npair)
        self._hist_new = {k: v.copy() for k, v in self._hist_old.items()}
        self._cauchy = np.zeros((npair, 3, 3))
        self._cauchy_old = np.zeros((npair, 3, 3))
        self._ones_pair = np.ones(npair)
        self._stress = np.zeros((npair, 2, 2))       # σ (SL) or P (TL), in-plane
        self._grad_pair = np.zeros((npair, 2, 2))    # L (SL) or Ḟ (TL)
        self._lvel = np.zeros((npair, 2, 2))         # L per pair
        self._n_work = np.zeros((n, 2, 2))
        self._g_node = np.zeros((n, 2, 2))
        self._jac = np.ones(n)
        self._jac_trial = np.ones(n)
        self._vol_cur = self.volumes.copy()
        if self.total_lagrangian:
            self._f_node = np.zeros((n, 2, 2))
            self._f_pair = np.zeros((npair, 2, 2))
            self._j_pair = np.ones(npair)
            self._sig_level = np.zeros((npair, 2, 2))
            self._df_pair = np.zeros((npair, 2, 2))
        else:
            self._current_kernel = self.config.kernel_frame == "current"
            # reference-frame kernel: share the reference weights (kept damaged by accept_step)
            self._omega0 = np.empty(ndir) if self._current_kernel else self._omega0_ref
            self._omega = np.empty(ndir) if self._current_kernel else self._omega_ref
            self._m = np.empty(n)
            self._phi = np.empty((ndir, 2))
            self._rank_cur = np.empty(n, dtype=np.int64)

    def _init_pmb(self):
        X = self.reference_positions
        own = self.fam.owners()
        xi = X[self._nbr] - X[own]
        len_dir = np.linalg.norm(xi, axis=1)
        self._inv_len = 1.0 / len_dir
        self._len_pair = len_dir[self._pair_dir].copy()
        nu = float(getattr(self.material, "poisson_ratio", PMB_POISSON))
        if abs(nu - PMB_POISSON) > 1e-9:
            log.warning("bond-based PD has Poisson ratio %.2f in plane strain; the material's "
                        "%.3g is ignored (E is matched through the bulk modulus)",
                        PMB_POISSON, nu)
        # plane-strain 2D bulk modulus λ + μ for ν = 1/4, matched under isotropic expansion on
        # the bulk family (the largest Σ|ξ|V): W = ¼ c Σ_j |ξ| V_j e² = 2 (λ + μ) e²
        lam_mu = self.youngs_modulus / (2.0 * (1.0 + PMB_POISSON) * (1.0 - 2.0 * PMB_POISSON))
        weight = len_dir * self.volumes[self._nbr]
        full = np.bincount(own, weights=weight, minlength=self.n)
        bulk = int(np.argmax(full))
        self.micromodulus = 8.0 * lam_mu / float(full[bulk])
        self._surface = surface_factors(self.n, own, self._nbr, weight * (
            self._damage[self._pair_of] < BROKEN), float(full[bulk]))
        sel = own == bulk
        self._lattice_speeds = lattice_p_speeds(xi[sel], weight[sel],
                                                self.micromodulus, self.density)
        if self.config.fracture_energy is not None:
            # G0 = Σ over bonds across a unit length of crack x = const of ½ c s0² |ξ| V_i V_j,
            # V_i per unit length = ξ_x: G0 = ½ c s0² Σ_{ξx>0} ξ_x |ξ| V_j (bulk family)
            right = sel & (xi[:, 0] > 0)
            moment = float(np.sum(xi[right, 0] * weight[right]))
            self.critical_stretch = math.sqrt(2.0 * self.config.fracture_energy
                                              / (self.micromodulus * moment))
        else:
            self.critical_stretch = self.config.critical_stretch
        self._intact = np.empty(self.fam.n_directed, dtype=np.uint8)
        self._stretch = np.zeros(self.fam.n_pairs)
        self._update_pmb_coef()
        self._jac = np.ones(self.n)

    def _update_pmb_coef(self):
        """Intact flags per directed bond (PMB bonds are whole or broken)."""
        np.less(self._damage[self._pair_of], BROKEN, out=self._intact, casting="unsafe")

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
        qa = self.block.qa
        if self.bond_based:
            np.add(self.reference_positions, qa[0], out=self._x)
            K.pmb_force_into(self._x, self._offsets, self._nbr, self._intact, self._inv_len,
                             self.micromodulus, self._surface, self.volumes, out)
        elif self.total_lagrangian:
            self._force_tl(qa, dt, out)
        else:
            self._force_sl(qa, dt, out)
        if self._body[0] != 0.0 or self._body[1] != 0.0:
            out += self._body[None, :] * self.volumes[:, None]
        if self._edge_force is not None:
            out += self._edge_force
        self._have_trial = True
        self._last_dt = dt
        if debug.enabled():
            self._debug_check(out)

    def _debug_check(self, out):
        """BLASTFSI_DEBUG=1: shapes and finiteness of the kernels' outputs, named."""
        arrays = {"force": out}
        if not self.bond_based:
            arrays.update(cauchy=self._cauchy, stress=self._stress, rate=self._lvel)
            arrays["weights"] = self._phi_ref if self.total_lagrangian else self._phi
        for name, arr in arrays.items():
            if not np.all(np.isfinite(arr)):
                bad = int(np.argwhere(~np.isfinite(arr.reshape(len(arr), -1)).all(1))[0, 0])
                raise AssertionError(f"PD body {self.config.name!r}: non-finite {name} at "
                                     f"index {bad} (kernel output)")
        if out.shape != self.block.shape:
            raise AssertionError(f"force shape {out.shape}, expected {self.block.shape}")

    def _force_sl(self, qa, dt, out):
        x = self._x
        np.add(self.reference_positions, qa[0], out=x)
        vol = self._vol_cur
        np.multiply(self._jac, self.volumes, out=vol)
        if self._current_kernel:
            K.kernel_weights_into(x, self._offsets, self._nbr, self._pair_of, self._damage,
                                  self.delta, self._rect, self._omega0, self._omega)
        K.shape_mass_into(self._omega0, vol, self._offsets, self._nbr, self._m)
        K.rk_gradient_weights_into(x, vol, self._offsets, self._nbr, self._omega, self.delta,
                                   self.config.rk_order, self._tol, self._phi, self._rank_cur)
        self._stress_update(self._increment(qa), dt)
        K.level_stress_into(self._cauchy_old, self._cauchy, self.alpha_f, self._stress)
        K.bond_force_into(self._stress, x, vol, self._offsets, self._nbr, self._pair_of,
                          self._rev, self._omega, self._m, self._phi, self._n_work, out)

    def _force_tl(self, qa, dt, out):
        y = self._x
        X = self.reference_positions
        np.add(X, qa[0], out=y)
        K.nodal_gradient_into(y, self.volumes, self._offsets, self._nbr, self._phi_ref,
                              self._f_node)
        K.bond_gradient_into(y, X, self._pairs, self._f_node, self._f_pair)
        self._stress_update(self._increment(qa), dt)
        K.level_stress_into(self._cauchy_old, self._cauchy, self.alpha_f, self._sig_level)
        K.piola_into(self._sig_level, self._f_pair, self._j_pair, self._stress)
        K.bond_force_into(self._stress, X, self.volumes, self._offsets, self._nbr,
                          self._pair_of, self._rev, self._omega_ref, self._m0_ref,
                          self._phi_ref, self._n_work, out)

    def _stress_update(self, dinc, dt):
        """Trial stress σ_{n+1} from the step's displacement increment Δd (n, 2).

        G = ∂Δd/∂x_α from the weights of the last evaluation (SL: current φ̂ and volumes at x_α;
        TL: G = ΔF F_α⁻¹), the midpoint rate L = G (I − (α_f − ½) G)⁻¹/Δt, then the material.
        Also the trial J_{n+1}.
        """
        if self.total_lagrangian:
            K.nodal_gradient_into(dinc, self.volumes, self._offsets, self._nbr, self._phi_ref,
                                  self._g_node)
            K.bond_gradient_into(dinc, self.reference_positions, self._pairs, self._g_node,
                                 self._df_pair)
            K.tl_velocity_gradient_into(self._f_pair, self._df_pair, self._grad_pair,
                                        self._j_pair)
        else:
            K.nodal_gradient_into(dinc, self._vol_cur, self._offsets, self._nbr, self._phi,
                                  self._g_node)
            K.bond_gradient_into(dinc, self._x, self._pairs, self._g_node, self._grad_pair)
        K.midpoint_rate_into(self._grad_pair, self.alpha_f - 0.5, dt, self._lvel)
        self.material.update_stress_into(self._lvel, dt, self._hist_old, self._hist_new,
                                         self._cauchy)
        if self.total_lagrangian:
            f = self._f_node
            np.multiply(f[:, 0, 0], f[:, 1, 1], out=self._jac_trial)
            self._jac_trial -= f[:, 0, 1] * f[:, 1, 0]
        else:
            # G_node = ∂Δd/∂x_α per point: J_{n+1}/J_n = det(I + (1−α)G)/det(I − αG)
            # a point whose (damaged) family no longer spans the plane has no gradient: keeps J
            K.jacobian_ratio_into(self._g_node, self.alpha_f, self._rank_cur, self._jac_trial)
            self._jac_trial *= self._jac

    def _increment(self, qa) -> np.ndarray:
        """The step's displacement increment Δd = (d_α − d_n)/α_f (n, 2)."""
        buf = self._dinc
        np.subtract(qa[0], self._d_n, out=buf)
        buf *= 1.0 / self.alpha_f
        return buf

    def accept_step(self, t_new: float, dt: float) -> None:
        if not self._have_trial:
            np.copyto(self._d_n, self.block.q[0])
            return
        self._have_trial = False
        if self.bond_based:
            np.copyto(self._d_n, self.block.q[0])
            self._accept_pmb()
            return
        # the committed stress follows the final displacement d_{n+1}, not the last pass's
        # iterate: committing the latter makes the 3-pass scheme weakly unstable (|λ| = 1.007 at
        # ωΔt = 0.9, docs/verification/pd_solid.md)
        np.subtract(self.block.q[0], self._d_n, out=self._dinc)
        self._stress_update(self._dinc, dt)
        np.copyto(self._d_n, self.block.q[0])
        self._accumulate_stress_work(dt)
        for key, new in self._hist_new.items():
            np.copyto(self._hist_old[key], new)
        np.copyto(self._cauchy_old, self._cauchy)
        np.copyto(self._jac, self._jac_trial)
        if self.damage_model is not None:
            self.damage_model.update_damage_into(self._cauchy, self._hist_new, self._damage,
                                                 self._damage_trial)
            np.maximum(self._damage_trial, self._damage, out=self._damage_trial)
            if np.any(self._damage_trial > self._damage):
                np.copyto(self._damage, self._damage_trial)
                self._damage_grew()

    def _damage_grew(self):
        while self._apply_free_points():
            pass
        if self.bond_based:
            self._update_pmb_coef()
        elif self.total_lagrangian:
            self._reference_weights(check=False)
        else:  # semi-Lagrangian weights are rebuilt at every evaluation; refresh output weights
            K.kernel_weights_into(self.reference_positions, self._offsets, self._nbr,
                                  self._pair_of, self._damage, self.delta, self._rect,
                                  self._omega0_ref, self._omega_ref)

    def _accept_pmb(self):
        K.pair_stretch_into(self._x, self._pairs, self._len_pair, self._stretch)
        s0 = self.critical_stretch
        if s0 is None:
            return
        snap = self._stretch > s0
        if np.any(snap & (self._damage < 1.0)):
            self._damage[snap] = 1.0
            self._damage_grew()

    def _accumulate_stress_work(self, dt):
        """Stress power over the step: Σ_p C_p J_p ½(σ_n + σ_{n+1}) : L_p Δt.

        C_p = V_i V_j ω_p (1/m_i + 1/m_j) are the pair weights of the force (current volumes and
        weights in SL; reference ones and J_p = det F_p in TL), L_p the step's rate.
        """
        if self.total_lagrangian:
            vol, m, omega, jac = self.volumes, self._m0_ref, self._omega_ref, self._j_pair
        else:
            vol, m, omega, jac = self._vol_cur, self._m, self._omega, self._ones_pair
        self.stress_work += dt * K.stress_power(self._cauchy_old, self._cauchy, self._lvel,
                                                self._pairs, self._pair_dir, omega, m, vol, jac)

    def stable_dt(self) -> DtLimit:
        # the bond-based lattice is not exactly isotropic: its fastest direction sets the step
        c = float(self._lattice_speeds.max()) if self.bond_based else self.wave_speed()
        return DtLimit(self.config.dt_safety * self.spacing / c,
                       f"pd solid {self.config.name!r}: {self.config.dt_safety:g}·h/c_p "
                       f"(h = {self.spacing:.3g} m, c_p = {c:.4g} m/s)")

    def wave_speed(self) -> float:
        """Plane-strain P-wave speed [m/s].

        Bond-based: the long-wave P speed of the bulk family's own lattice, averaged over the
        directions of propagation (ν = 1/4; ``lattice_p_speeds`` for the spread).
        """
        if self.bond_based:
            return float(self._lattice_speeds.mean())
        return float(self.material.wave_speed())

    def lattice_p_speeds(self) -> np.ndarray:
        """Bond-based: long-wave P speed of the bulk family [m/s] for directions 0°, 1°, …, 179°."""
        return self._lattice_speeds.copy()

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
        if self.bond_based:
            x = self.reference_positions + self.block.q[0]
            s = np.empty(self.fam.n_pairs)
            K.pair_stretch_into(x, self._pairs, self._len_pair, s)
            i, j = self._pairs[:, 0], self._pairs[:, 1]
            stiff = 0.5 * (self._surface[i] + self._surface[j])
            return float(0.5 * self.micromodulus * np.sum(
                (1 - self._damage) * stiff * s * s * self._len_pair * self.volumes[i]
                * self.volumes[j]))
        return self.stress_work

    def point_stress(self) -> np.ndarray:
        """Point Cauchy stress (n, 3, 3): kernel-weighted average of the committed bond stress."""
        out = np.zeros((self.n, 3, 3))
        if self.bond_based:
            return out
        tmp = np.empty(self.n)
        for a in range(3):
            for b in range(3):
                K.point_average_into(self._omega0_ref, self.volumes, self._offsets, self._nbr,
                                     self._pair_of, np.ascontiguousarray(self._cauchy_old[:, a, b]),
                                     self._m0_ref, tmp)
                out[:, a, b] = tmp
        return out

    def point_data(self) -> dict[str, np.ndarray]:
        data = {"displacement": self.block.q[0].copy(), "velocity": self.block.q[1].copy(),
                "damage": self.damage(), "free": self.free.astype(np.int8),
                "jacobian": self._jac.copy()}
        if not self.bond_based:
            s = self.point_stress()
            data.update(stress_xx=s[:, 0, 0], stress_yy=s[:, 1, 1], stress_xy=s[:, 0, 1],
                        stress_zz=s[:, 2, 2])
            if "eqps" in self._hist_old:
                tmp = np.empty(self.n)
                K.point_average_into(self._omega0_ref, self.volumes, self._offsets, self._nbr,
                                     self._pair_of, self._hist_old["eqps"], self._m0_ref, tmp)
                data["plastic_strain"] = tmp
        return data

    def check(self, step: int, t: float, dt: float) -> None:
        check_finite(self.block, f"PD body {self.config.name!r}", self.reference_positions,
                     step, t, dt, self.stable_dt().dt)
        jac = self._jac if self.bond_based or not self.total_lagrangian else self._jac_trial
        rank = self._rank if self.bond_based or self.total_lagrangian else self._rank_cur
        # free points and points whose family no longer spans the plane carry no deformation
        bad = ~(jac > 0) & ~self.free & (self.bond_based or rank >= 2)
        if bad.any():
            i = int(np.argmax(bad))
            raise InstabilityError(
                f"non-positive Jacobian J = {jac[i]:.3g} in PD body {self.config.name!r}",
                step=step, time=t, where=f"point {i} at X = {self.reference_positions[i]}",
                stable_dt=self.stable_dt().dt, dt=dt,
                hint="the body inverted: reduce the time step or the loading, or add damage")

    # ------------------------------------------------------------------ checkpoints
    def state_dict(self) -> dict:
        state = {f"q{i}": q.copy() for i, q in enumerate(self.block.q)}
        state["bond_damage"] = self._damage.copy()
        state["free"] = self.free.copy()
        state["jacobian"] = self._jac.copy()
        state["stress_work"] = float(self.stress_work)
        if not self.bond_based:
            for key, arr in self._hist_old.items():
                state[f"history/{key}"] = arr.copy()
            state["cauchy_old"] = self._cauchy_old.copy()
        return state

    def load_state_dict(self, state: dict) -> None:
        for i, q in enumerate(self.block.q):
            q[...] = state[f"q{i}"]
            self.block.qa[i][...] = state[f"q{i}"]
        self._damage[...] = state["bond_damage"]
        self.free[...] = state["free"]
        self._jac[...] = state["jacobian"]
        self.stress_work = float(state["stress_work"])
        if not self.bond_based:
            for key, arr in self._hist_old.items():
                arr[...] = state[f"history/{key}"]
                self._hist_new[key][...] = arr
            self._cauchy_old[...] = state["cauchy_old"]
        self._have_trial = False
        np.copyto(self._d_n, self.block.q[0])
        if self.bond_based:
            self._update_pmb_coef()
        else:
            K.kernel_weights_into(self.reference_positions, self._offsets, self._nbr,
                                  self._pair_of, self._damage, self.delta, self._rect,
                                  self._omega0_ref, self._omega_ref)
            if self.total_lagrangian:
                self._reference_weights(check=False)
