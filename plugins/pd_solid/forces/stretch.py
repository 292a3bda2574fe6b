"""Bond breaking by critical stretch, calibrated to the family from the fracture energy G0.

Shared by the bond-based PMB (its own micromodulus, the pair weights |ξ| V_j) and the
correspondence model (the same calibration on the pair weights ω V_j its energy is shared by,
``CorrespondenceForces._critical_stretch``): bonds break when s > s0, as in the correspondence
fracture of Warren et al. 2009, with s0 from G0 as in Silling & Askari 2005;
docs/verification/fracture.md.
"""

from __future__ import annotations

import math

import numpy as np

from .. import kernels as K


def bulk_bond_weights(body) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """(ξ of every directed bond (m, 2), its weight |ξ| V_j (m,), Σ_j |ξ| V_j per point (n,),
    the bulk point: the one with the largest sum, a full family)."""
    fam = body.fam
    X = body.local_positions
    own = fam.owners()
    xi = X[fam.neighbors] - X[own]
    weight = np.linalg.norm(xi, axis=1) * body.volumes[fam.neighbors]
    full = np.bincount(own, weights=weight, minlength=body.n)
    return xi, weight, full, int(np.argmax(full))


def micromodulus(lam_mu: float, full_sum: float) -> float:
    """The PMB micromodulus c [Pa/m^3] that stores the plane-strain bulk energy 2(λ + μ)e² under
    a uniform expansion e on a family with Σ_j |ξ| V_j = ``full_sum``: ¼ c Σ e² = 2(λ + μ) e²
    (with the weights ω V_j and their sum, the same factor for the correspondence pairs)."""
    return 8.0 * lam_mu / full_sum


def cut_moment(xi: np.ndarray, weight: np.ndarray, cut: str = "axis") -> float:
    """The energy per unit length (over ½ c s0²) that a straight crack releases when it breaks
    every bond of the bulk family (``xi``, ``weight``) across it: Σ_{ξ·n>0} (ξ·n) w_j, the bonds
    from a unit length of the crack's one side (V_i per unit length = ξ·n).

    ``cut = "axis"``: the crack x = const (n = +x), the grid's y axis; ``"mean"``: averaged over
    the crack's direction, the orientation average of max(0, ξ·n) being |ξ|/π, so
    Σ_j |ξ| w_j / π (fracture.md §C.9: on a lattice the axis is the cheapest cut, and s0 on it
    makes every other direction tougher than G0)."""
    if cut == "axis":
        right = xi[:, 0] > 0
        return float(np.sum(xi[right, 0] * weight[right]))
    if cut == "mean":
        return float(np.sum(np.linalg.norm(xi, axis=1) * weight)) / math.pi
    raise ValueError(f"unknown cut {cut!r} (axis or mean)")


def critical_stretch(fracture_energy: float, micro: float, xi: np.ndarray,
                     weight: np.ndarray, cut: str = "axis") -> float:
    """s0 such that breaking every bond of the bulk family (``xi``, ``weight``) across a straight
    crack takes G0: G0 = ½ c s0² · :func:`cut_moment` (the crack along the grid's axis, or the
    mean over directions)."""
    return math.sqrt(2.0 * fracture_energy / (micro * cut_moment(xi, weight, cut)))


class StretchBreaker:
    """Breaks bonds (pair damage → 1) whose stretch exceeds s0 at the committed positions."""

    def __init__(self, body, s0: float):
        self.body = body
        self.s0 = float(s0)
        pairs = body.fam.pairs
        X = body.local_positions
        self._len_pair = np.linalg.norm(X[pairs[:, 1]] - X[pairs[:, 0]], axis=1)
        self._x = np.empty((body.n, 2))
        self._stretch = np.zeros(body.fam.n_pairs)
        self._snap = np.zeros(body.fam.n_pairs, dtype=bool)

    def break_into(self, displacement: np.ndarray, damage: np.ndarray) -> bool:
        """Set damage = 1 where s > s0 at X + ``displacement``; True when a bond broke."""
        np.add(self.body.local_positions, displacement, out=self._x)
        K.pair_stretch_into(self._x, self.body.fam.pairs, self._len_pair, self._stretch)
        np.greater(self._stretch, self.s0, out=self._snap)
        if not np.any(self._snap) or np.all(damage[self._snap] >= 1.0):
            return False
        damage[self._snap] = 1.0
        return True
