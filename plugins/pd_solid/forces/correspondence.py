"""What the two correspondence force models share: the bond-associative stress update, the
commit of history, stress and J, the damage model (and bond breaking by a critical stretch from
the fracture energy, :mod:`.stretch`), the stress work and the stress output.

Per pair (unordered bond) the history is double-buffered: :meth:`force_into` writes the trial
history from the committed one; :meth:`commit_into` recomputes the stress at the final
displacement and commits it. The update (semi- or total-Lagrangian) says how the displacement
increment becomes a bond rate (:meth:`_increment_gradient_into`) and how J follows.
"""

from __future__ import annotations

import abc
import logging

import numpy as np

from blastfsi.core.errors import SceneError
from blastfsi.core.state import prefixed
from blastfsi.plugins.materials.compat import check_planar_history, planar_keywords

from .. import kernels as K
from .base import ForceModel
from .stretch import StretchBreaker, bulk_bond_weights, critical_stretch, micromodulus

log = logging.getLogger(__name__)


class CorrespondenceForces(ForceModel):
    """RK-PD correspondence with bond-associative stabilisation (notes §c.3–c.4)."""

    def __init__(self, body):
        super().__init__(body)
        n, npair, ndir = body.n, body.fam.n_pairs, body.fam.n_directed
        cfg = body.config
        # reference RK gradient weights (total Lagrangian; the degenerate-family check)
        self._k = 2 if cfg.rk_order == 1 else 5
        self._tol_floor = float(cfg.moment_rtol) * body.delta ** 2
        self._tol_judged = self._moment_tolerances()
        self._damage0 = body._damage.copy()  # the start's (pre-cracks): the intact families
        self._tol = np.full((n, 2), self._tol_floor)
        self._phi_ref = np.empty((ndir, 2))
        self._rank = np.empty(n, dtype=np.int64)
        self._reference_gradients()
        self._check_families()
        mat = body.material
        self._planar = planar_keywords(mat)  # the history is plane strain (materials.compat)
        self._hist_old = mat.initial_history(npair)
        self._hist_new = {k: v.copy() for k, v in self._hist_old.items()}
        self._cauchy = np.zeros((npair, 3, 3))
        self._cauchy_old = np.zeros((npair, 3, 3))
        self._stress = np.zeros((npair, 2, 2))       # σ (SL) or P (TL), in-plane
        self._grad_pair = np.zeros((npair, 2, 2))    # L (SL) or Ḟ (TL)
        self._lvel = np.zeros((npair, 2, 2))         # L per pair
        self._n_work = np.zeros((n, 2, 2))
        self._pair_work = np.zeros((npair, 6))      # the bond force's per-pair terms
        self._g_node = np.zeros((n, 2, 2))
        self.jac = np.ones(n)
        self._jac_trial = np.ones(n)
        self._vol_cur = body.volumes.copy()
        self._x = np.empty((n, 2))
        self._dinc = np.zeros((n, 2))
        self.critical_stretch = self._critical_stretch()
        self._breaker = (None if self.critical_stretch is None
                         else StretchBreaker(body, self.critical_stretch))

    @classmethod
    def breaks_bonds(cls, config) -> bool:
        return config.critical_stretch is not None or config.fracture_energy is not None

    def _critical_stretch(self) -> float | None:
        """s0: given, or from G0 on the bulk family (None: no breaking).

        A pair holds the energy V_i V_j ω (1/m_i + 1/m_j) W(ε_p) (the potential whose gradient
        the force is, m undamaged), so breaking it releases the share ω V_j/m of W, not the
        PMB's |ξ| V_j/Σ|ξ|V: the PMB calibration of :mod:`.stretch` with the kernel shares
        ω V_j in place of |ξ| V_j and W = 2(λ + μ)s0² (a uniform expansion, plane strain), i.e.
        G0 = 4(λ + μ) s0² Σ_{ξx>0} ξx ω V_j / Σ_j ω V_j. With the PMB's weights the crack
        would take 0.49 G0 on the rectangular family at m = 2.5 (fracture.md §C.4)."""
        body, cfg = self.body, self.body.config
        if cfg.fracture_energy is None:
            return cfg.critical_stretch
        mat = body.material
        nu = float(mat.poisson_ratio)
        lam_mu = float(mat.youngs_modulus) / (2.0 * (1.0 + nu) * (1.0 - 2.0 * nu))
        xi, _, _, bulk = bulk_bond_weights(body)  # the bulk point: a full family
        share = body._omega0_ref * body.volumes[body.fam.neighbors]
        sel = body.fam.owners() == bulk
        return critical_stretch(cfg.fracture_energy, micromodulus(lam_mu, float(share[sel].sum())),
                                xi[sel], share[sel], cfg.fracture_energy_cut)

    def _moment_tolerances(self) -> np.ndarray:
        """Per point (n, 2), the eigenvalue of M below which a direction of the order's basis
        (column 0) and of the linear one (column 1) is dropped once its family has lost bonds:
        moment_rtol·δ², or the fraction ``damaged_family_ratio`` (config, default 0.01) of the
        smallest eigenvalue its intact family has (the reference configuration at the start,
        pre-cracks cut), the larger. The
        weights φ ∝ M⁻¹, so a kept direction's weights grow at most 1/ratio-fold over the
        intact family's; a damaged family that rests on a few weak bonds falls back to the
        linear basis, or to a gradient along its span only (fracture.md §C.5). Intact families
        keep moment_rtol·δ² (``_judge_damaged_families``)."""
        body, fam = self.body, self.body.fam
        ratio = float(body.config.damaged_family_ratio)
        if ratio == 0.0:  # off: every family keeps the floor
            return np.full((body.n, 2), self._tol_floor)
        low = np.empty((body.n, 2))
        K.moment_eigen_min_into(body.local_positions, body.volumes, fam.offsets, fam.neighbors,
                                body._omega_ref, body.delta, body.config.rk_order, low)
        return np.maximum(self._tol_floor, ratio * low)

    def _judge_damaged_families(self) -> None:
        """The tolerances of the families that lost bonds since the start become the judged
        ones (``_moment_tolerances``); intact ones keep the floor, so runs without new damage
        are unchanged."""
        body, fam = self.body, self.body.fam
        K.damaged_family_tolerance_into(fam.offsets, fam.pair_of, body._damage, self._damage0,
                                        self._tol_judged, self._tol_floor, self._tol)

    def _reference_gradients(self) -> None:
        body, fam = self.body, self.body.fam
        K.rk_gradient_weights_into(body.local_positions, body.volumes, fam.offsets,
                                   fam.neighbors, body._omega_ref, body.delta,
                                   body.config.rk_order, self._tol, self._phi_ref, self._rank)

    def _check_families(self) -> None:
        body = self.body
        counts = body.fam.counts()
        # judge the families themselves: points with pre-cut bonds are the user's choice
        intact = body._broken_frac == 0.0
        bad = np.nonzero((self._rank < 2) & intact)[0]
        if len(bad):
            i = int(bad[0])
            raise SceneError(
                "geometry", f"{len(bad)} point(s) have a degenerate family (no 2D gradient "
                f"can be formed); point {i} at {body.reference_positions[i]} has "
                f"{counts[i]} neighbours and moment-matrix rank {self._rank[i]} < 2 "
                f"(horizon_factor = {body.config.horizon_factor})",
                value=int(self._rank[i]),
                hint="increase horizon_factor, or make the body at least a few spacings "
                     "thick (a single row of points has collinear bonds)")
        weak = np.nonzero((self._rank < self._k) & intact)[0]
        if len(weak):
            i = int(weak[0])
            log.warning("%d point(s) have a rank-deficient moment matrix for rk_order = %d "
                        "(e.g. point %d at %s: %d neighbours, rank %d < %d); the truncated "
                        "inverse keeps linear but not quadratic consistency there",
                        len(weak), body.config.rk_order, i, body.reference_positions[i],
                        counts[i], self._rank[i], self._k)

    # ------------------------------------------------------------------ the step
    @abc.abstractmethod
    def _increment_gradient_into(self, dinc: np.ndarray) -> None:
        """The increment's bond gradient into ``_grad_pair`` (and ``_g_node``) from the weights
        of the last evaluation."""

    @abc.abstractmethod
    def _trial_jacobian(self) -> None:
        """The trial J_{n+1} into ``_jac_trial``."""

    @abc.abstractmethod
    def _work_weights(self) -> tuple:
        """(V, m, ω, J per pair) of the force, for the stress work."""

    def _stress_update(self, dinc, dt):
        """Trial stress σ_{n+1} from the step's displacement increment Δd (n, 2).

        G = ∂Δd/∂x_α from the weights of the last evaluation (SL: current φ̂ and volumes at x_α;
        TL: G = ΔF F_α⁻¹), the midpoint rate L = G (I − (α_f − ½) G)⁻¹/Δt, then the material.
        Also the trial J_{n+1}.
        """
        self._increment_gradient_into(dinc)
        K.midpoint_rate_into(self._grad_pair, self.body.alpha_f - 0.5, dt, self._lvel)
        self.body.material.update_stress_into(self._lvel, dt, self._hist_old, self._hist_new,
                                              self._cauchy, **self._planar)
        self._trial_jacobian()

    def _increment(self, qa) -> np.ndarray:
        """The step's displacement increment Δd = (d_α − d_n)/α_f (n, 2)."""
        K.increment_into(qa[0], self.body._d_n, 1.0 / self.body.alpha_f, self._dinc)
        return self._dinc

    def commit_into(self, dt, damage) -> bool:
        body = self.body
        # the committed stress follows the final displacement d_{n+1}, not the last pass's
        # iterate: committing the latter makes the 3-pass scheme weakly unstable (|λ| = 1.007 at
        # ωΔt = 0.9, docs/verification/pd_solid.md)
        np.subtract(body.block.q[0], body._d_n, out=self._dinc)
        self._stress_update(self._dinc, dt)
        self._accumulate_stress_work(dt)
        # the trial buffers become the committed ones, by swapping, not copying (≈ 1.7 MB a
        # step on the demo's bar): every evaluation rewrites each trial entry from the committed
        self._hist_old, self._hist_new = self._hist_new, self._hist_old
        self._cauchy_old, self._cauchy = self._cauchy, self._cauchy_old
        np.copyto(self.jac, self._jac_trial)
        grew = False
        if body.damage_model is not None:
            trial = body._damage_trial
            body.damage_model.update_damage_into(self._cauchy_old, self._hist_old, damage, trial)
            np.maximum(trial, damage, out=trial)
            if np.any(trial > damage):
                np.copyto(damage, trial)
                grew = True
        if self._breaker is not None:
            grew = self._breaker.break_into(body.block.q[0], damage) or grew
        return grew

    def _accumulate_stress_work(self, dt):
        """Stress power over the step: Σ_p C_p J_p ½(σ_n + σ_{n+1}) : L_p Δt.

        C_p = V_i V_j ω_p (1/m_i + 1/m_j) are the pair weights of the force (current volumes and
        weights in SL; reference ones and J_p = det F_p in TL), L_p the step's rate.
        """
        vol, m, omega, jac = self._work_weights()
        self.stress_work += dt * K.stress_power(self._cauchy_old, self._cauchy, self._lvel,
                                                self.body.fam.pairs, self.body._pair_dir, omega,
                                                m, vol, jac)

    def restored(self) -> None:
        check_planar_history(self.body.material, self._hist_old,
                             f"PD body {self.body.config.name!r}")
        for key, arr in self._hist_old.items():
            np.copyto(self._hist_new[key], arr)
        self.damage_changed()

    # ------------------------------------------------------------------ output
    def wave_speed(self) -> float:
        return float(self.body.material.wave_speed())

    def strain_energy(self) -> float:
        """The accumulated stress work [J/m]."""
        return self.stress_work

    def point_stress(self) -> np.ndarray:
        """Kernel-weighted average of the committed bond stress (n, 3, 3)."""
        body, fam = self.body, self.body.fam
        out = np.zeros((body.n, 3, 3))
        tmp = np.empty(body.n)
        for a in range(3):
            for b in range(3):
                K.point_average_into(body._omega0_ref, body.volumes, fam.offsets, fam.neighbors,
                                     fam.pair_of, np.ascontiguousarray(self._cauchy_old[:, a, b]),
                                     body._m0_ref, tmp)
                out[:, a, b] = tmp
        return out

    def point_data(self) -> dict[str, np.ndarray]:
        body, fam = self.body, self.body.fam
        s = self.point_stress()
        data = dict(stress_xx=s[:, 0, 0], stress_yy=s[:, 1, 1], stress_xy=s[:, 0, 1],
                    stress_zz=s[:, 2, 2])
        if "eqps" in self._hist_old:
            tmp = np.empty(body.n)
            K.point_average_into(body._omega0_ref, body.volumes, fam.offsets, fam.neighbors,
                                 fam.pair_of, self._hist_old["eqps"], body._m0_ref, tmp)
            data["plastic_strain"] = tmp
        return data

    def state_arrays(self) -> dict[str, np.ndarray]:
        return {"jacobian": self.jac, **prefixed("history", self._hist_old),
                "cauchy_old": self._cauchy_old}

    def debug_arrays(self) -> dict[str, np.ndarray]:
        return {"cauchy": self._cauchy, "stress": self._stress, "rate": self._lvel}
