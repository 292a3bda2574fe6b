"""Correspondence, semi-Lagrangian (the default): kernel weights, RK gradient weights, volumes
and bond vectors of the current configuration; L_i = Σ (v_j − v_i) ⊗ φ̂_ij v_j, bond-associative
L_ij (notes §c.3), hypoelastic material per bond, force from σ_ij (notes §c.4), undamaged m;
J_{n+1} = J_n (1 + Δt tr L_i) per point.
"""

from __future__ import annotations

import numpy as np

from .. import kernels as K
from .correspondence import CorrespondenceForces


class SemiLagrangianForces(CorrespondenceForces):
    """Weights of the current configuration (module docstring)."""

    def __init__(self, body):
        super().__init__(body)
        n, ndir = body.n, body.fam.n_directed
        self._current_kernel = body.config.kernel_frame == "current"
        # reference-frame kernel: share the body's reference weights (kept damaged by it)
        self._omega0 = np.empty(ndir) if self._current_kernel else body._omega0_ref
        self._omega = np.empty(ndir) if self._current_kernel else body._omega_ref
        self._m = np.empty(n)
        self._phi = np.empty((ndir, 2))
        self._rank_cur = np.empty(n, dtype=np.int64)
        self._ones_pair = np.ones(body.fam.n_pairs)

    def force_into(self, qa, dt, out):
        body, fam = self.body, self.body.fam
        x, vol = self._x, self._vol_cur
        K.current_configuration_into(body.local_positions, qa[0], self.jac, body.volumes, x, vol)
        if self._current_kernel:
            K.kernel_weights_into(x, fam.offsets, fam.neighbors, fam.pair_of, body._damage,
                                  body.delta, body._rect, self._omega0, self._omega)
        K.shape_mass_into(self._omega0, vol, fam.offsets, fam.neighbors, self._m)
        K.rk_gradient_weights_into(x, vol, fam.offsets, fam.neighbors, self._omega, body.delta,
                                   body.config.rk_order, self._tol, self._phi, self._rank_cur)
        self._stress_update(self._increment(qa), dt)
        K.level_stress_into(self._cauchy_old, self._cauchy, body.alpha_f, self._stress)
        K.bond_force_into(self._stress, x, vol, fam.offsets, fam.neighbors, fam.pair_of,
                          fam.reverse, self._omega, self._m, self._phi, fam.pairs,
                          body._pair_dir, self._pair_work, self._n_work, out)

    def _increment_gradient_into(self, dinc):
        fam = self.body.fam
        K.nodal_gradient_into(dinc, self._vol_cur, fam.offsets, fam.neighbors, self._phi,
                              self._g_node)
        K.bond_gradient_into(dinc, self._x, fam.pairs, self._g_node, self._grad_pair)

    def _trial_jacobian(self):
        # G_node = ∂Δd/∂x_α per point: J_{n+1}/J_n = det(I + (1−α)G)/det(I − αG)
        # a point whose (damaged) family no longer spans the plane has no gradient: keeps J
        K.jacobian_ratio_into(self._g_node, self.body.alpha_f, self._rank_cur, self._jac_trial)
        self._jac_trial *= self.jac

    def _work_weights(self):
        return self._vol_cur, self._m, self._omega, self._ones_pair

    def damage_changed(self):
        # the weights are rebuilt at every evaluation; refresh the body's output weights and
        # the tolerances of the families that lost bonds
        self.body.reference_kernel_weights()
        self._judge_damaged_families()

    def jacobian_to_check(self):
        return self.jac, self._rank_cur >= 2

    def debug_arrays(self):
        return {**super().debug_arrays(), "weights": self._phi}
