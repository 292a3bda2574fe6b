"""Bond-based PMB: pairwise central force c s ŷ.

The micromodulus c is matched to the plane-strain bulk modulus for ν = 1/4 on the bulk family,
stiffened near surfaces (surface correction); bonds break irreversibly when s > s0 (given, or
calibrated to the family from the fracture energy G0).
"""

from __future__ import annotations

import logging
import math

import numpy as np

from blastfsi.core.errors import SceneError

from .. import kernels as K
from ..families import BROKEN
from .base import ForceModel
from .stretch import bulk_bond_weights, critical_stretch, micromodulus

log = logging.getLogger(__name__)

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


class PMBForces(ForceModel):
    """Bond-based PMB (module docstring). Whole or broken bonds; J stays 1."""

    @classmethod
    def check_parts(cls, config, damage) -> None:
        if damage is not None:
            raise SceneError("damage", "the bond-based model breaks bonds by critical stretch "
                             "and takes no damage model", value=type(damage).__name__,
                             hint="set solid critical_stretch = s0 and remove the damage table, "
                                  "or use model = 'correspondence'")

    @classmethod
    def breaks_bonds(cls, config) -> bool:
        return config.critical_stretch is not None or config.fracture_energy is not None

    def __init__(self, body):
        super().__init__(body)
        fam = body.fam
        own = fam.owners()
        xi, weight, full, bulk = bulk_bond_weights(body)
        len_dir = np.linalg.norm(xi, axis=1)
        self._inv_len = 1.0 / len_dir
        self._len_pair = len_dir[body._pair_dir].copy()
        nu = float(getattr(body.material, "poisson_ratio", PMB_POISSON))
        if abs(nu - PMB_POISSON) > 1e-9:
            log.warning("bond-based PD has Poisson ratio %.2f in plane strain; the material's "
                        "%.3g is ignored (E is matched through the bulk modulus)",
                        PMB_POISSON, nu)
        # plane-strain 2D bulk modulus λ + μ for ν = 1/4, matched under isotropic expansion on
        # the bulk family (the largest Σ|ξ|V)
        lam_mu = body.youngs_modulus / (2.0 * (1.0 + PMB_POISSON) * (1.0 - 2.0 * PMB_POISSON))
        self.micromodulus = micromodulus(lam_mu, float(full[bulk]))
        self._surface = surface_factors(body.n, own, fam.neighbors, weight * (
            body._damage[fam.pair_of] < BROKEN), float(full[bulk]))
        sel = own == bulk
        self._lattice_speeds = lattice_p_speeds(xi[sel], weight[sel],
                                                self.micromodulus, body.density)
        fracture_energy = body.config.fracture_energy
        if fracture_energy is not None:
            self.critical_stretch = critical_stretch(fracture_energy, self.micromodulus,
                                                     xi[sel], weight[sel],
                                                     body.config.fracture_energy_cut)
        else:
            self.critical_stretch = body.config.critical_stretch
        self._x = np.empty((body.n, 2))
        self._intact = np.empty(fam.n_directed, dtype=np.uint8)
        self._stretch = np.zeros(fam.n_pairs)
        self.damage_changed()
        self.jac = np.ones(body.n)

    def damage_changed(self) -> None:
        """Intact flags per directed bond (PMB bonds are whole or broken)."""
        np.less(self.body._damage[self.body.fam.pair_of], BROKEN, out=self._intact,
                casting="unsafe")

    def force_into(self, qa, dt, out):
        body, fam = self.body, self.body.fam
        np.add(body.local_positions, qa[0], out=self._x)
        K.pmb_force_into(self._x, fam.offsets, fam.neighbors, self._intact, self._inv_len,
                         self.micromodulus, self._surface, body.volumes, out)

    def commit_into(self, dt, damage) -> bool:
        # the stretch of the last evaluation's positions decides which bonds snap
        K.pair_stretch_into(self._x, self.body.fam.pairs, self._len_pair, self._stretch)
        s0 = self.critical_stretch
        if s0 is None:
            return False
        snap = self._stretch > s0
        if np.any(snap & (damage < 1.0)):
            damage[snap] = 1.0
            return True
        return False

    def wave_speed(self) -> float:
        """The long-wave P speed of the bulk family's own lattice, averaged over the directions
        of propagation (ν = 1/4; :meth:`lattice_p_speeds` for the spread)."""
        return float(self._lattice_speeds.mean())

    def stable_speed(self) -> float:
        # the lattice is not exactly isotropic: its fastest direction sets the step
        return float(self._lattice_speeds.max())

    def lattice_p_speeds(self) -> np.ndarray:
        """Long-wave P speed of the bulk family [m/s] for directions 0°, 1°, …, 179°."""
        return self._lattice_speeds.copy()

    def strain_energy(self) -> float:
        """The bond potential ½ c Σ_p (1 − d_p) ½(g_i + g_j) s_p² |ξ_p| V_i V_j [J/m]."""
        body = self.body
        x = body.local_positions + body.block.q[0]
        s = np.empty(body.fam.n_pairs)
        K.pair_stretch_into(x, body.fam.pairs, self._len_pair, s)
        i, j = body.fam.pairs[:, 0], body.fam.pairs[:, 1]
        stiff = 0.5 * (self._surface[i] + self._surface[j])
        return float(0.5 * self.micromodulus * np.sum(
            (1 - body._damage) * stiff * s * s * self._len_pair * body.volumes[i]
            * body.volumes[j]))

    def jacobian_to_check(self):
        return self.jac, True
