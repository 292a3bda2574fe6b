"""Correspondence, total-Lagrangian: reference weights (recomputed when damage grows), F_i and
Ḟ_i from displacements and velocities, bond F_ij, L_ij = Ḟ_ij F_ij⁻¹, P_ij = J σ F⁻ᵀ.
"""

from __future__ import annotations

import numpy as np

from .. import kernels as K
from .correspondence import CorrespondenceForces


class TotalLagrangianForces(CorrespondenceForces):
    """Weights of the reference configuration (module docstring)."""

    def __init__(self, body):
        super().__init__(body)
        n, npair = body.n, body.fam.n_pairs
        self._f_node = np.zeros((n, 2, 2))
        self._f_pair = np.zeros((npair, 2, 2))
        self._j_pair = np.ones(npair)
        self._sig_level = np.zeros((npair, 2, 2))
        self._df_pair = np.zeros((npair, 2, 2))

    def force_into(self, qa, dt, out):
        body, fam = self.body, self.body.fam
        y = self._x
        X = body.local_positions
        np.add(X, qa[0], out=y)
        K.nodal_gradient_into(y, body.volumes, fam.offsets, fam.neighbors, self._phi_ref,
                              self._f_node)
        if self._blind.size:
            self._f_node[self._blind] += self._unseen
        K.bond_gradient_into(y, X, fam.pairs, self._f_node, self._f_pair)
        self._stress_update(self._increment(qa), dt)
        K.level_stress_into(self._cauchy_old, self._cauchy, body.alpha_f, self._sig_level)
        K.piola_into(self._sig_level, self._f_pair, self._j_pair, self._stress)
        K.bond_force_into(self._stress, X, body.volumes, fam.offsets, fam.neighbors,
                          fam.pair_of, fam.reverse, body._omega_ref, body._m0_ref,
                          self._phi_ref, fam.pairs, body._pair_dir, self._pair_work,
                          self._n_work, out)

    def _reference_gradients(self):
        """The weights, and where a family spans one direction or none (rank < 2: its bonds
        along one line, or all broken), the part of F it cannot see: I − Σ_j ξ_ij ⊗ φ_ij V_j,
        so F = I there, not 0 (a body neither stretched nor sheared across a crack face's
        unseen direction; with F singular L = Ḟ F⁻¹ was not finite, found when the damaged
        families' test became the default: fracture.md §C.8)."""
        super()._reference_gradients()
        body, fam = self.body, self.body.fam
        self._blind = np.flatnonzero(self._rank < 2)
        if self._blind.size:
            seen = np.empty((body.n, 2, 2))
            K.nodal_gradient_into(body.local_positions, body.volumes, fam.offsets,
                                  fam.neighbors, self._phi_ref, seen)
            self._unseen = np.eye(2) - seen[self._blind]

    def _increment_gradient_into(self, dinc):
        body, fam = self.body, self.body.fam
        K.nodal_gradient_into(dinc, body.volumes, fam.offsets, fam.neighbors, self._phi_ref,
                              self._g_node)
        K.bond_gradient_into(dinc, body.local_positions, fam.pairs, self._g_node,
                             self._df_pair)
        K.tl_velocity_gradient_into(self._f_pair, self._df_pair, self._grad_pair, self._j_pair)

    def _trial_jacobian(self):
        f = self._f_node
        np.multiply(f[:, 0, 0], f[:, 1, 1], out=self._jac_trial)
        self._jac_trial -= f[:, 0, 1] * f[:, 1, 0]

    def _work_weights(self):
        return self.body.volumes, self.body._m0_ref, self.body._omega_ref, self._j_pair

    def damage_changed(self):
        # the reference weights carry the damage: recompute them and the gradient weights
        self.body.reference_weights()
        self._judge_damaged_families()
        self._reference_gradients()

    def jacobian_to_check(self):
        return self._jac_trial, self._rank >= 2

    def debug_arrays(self):
        return {**super().debug_arrays(), "weights": self._phi_ref}
