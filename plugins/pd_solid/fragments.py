"""Fragments: connected components of the graph of intact bonds (scipy.sparse.csgraph)."""

from __future__ import annotations

import attrs
import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components


@attrs.frozen(eq=False)
class Fragments:
    """count; labels (n,) fragment of each point; masses (count,) [kg/m];
    velocities (count, d) centre-of-mass velocities [m/s]; sizes (count,) points per fragment."""

    count: int
    labels: np.ndarray
    masses: np.ndarray
    velocities: np.ndarray
    sizes: np.ndarray


def find_fragments(pairs: np.ndarray, bond_damage: np.ndarray, masses: np.ndarray,
                   velocities: np.ndarray, intact_below: float = 1.0) -> Fragments:
    """Fragments of a body whose bonds ``pairs`` (n_pairs, 2) carry ``bond_damage``.

    A bond is intact while its damage is below ``intact_below``; a point without intact bonds
    is a fragment of its own.
    """
    n = len(masses)
    keep = bond_damage < intact_below
    p = pairs[keep]
    graph = coo_matrix((np.ones(len(p)), (p[:, 0], p[:, 1])), shape=(n, n))
    count, labels = connected_components(graph, directed=False)
    mass = np.bincount(labels, weights=masses, minlength=count)
    mom = np.stack([np.bincount(labels, weights=masses * velocities[:, k], minlength=count)
                    for k in range(velocities.shape[1])], axis=1)
    sizes = np.bincount(labels, minlength=count)
    return Fragments(int(count), labels, mass, mom / mass[:, None], sizes)


def solid_fragments(solid, intact_below: float = 1.0) -> Fragments:
    """Fragments of a :class:`~.model.PDSolid` at its current state."""
    return find_fragments(solid.fam.pairs, solid.bond_damage, solid.masses, solid.block.q[1],
                          intact_below)
