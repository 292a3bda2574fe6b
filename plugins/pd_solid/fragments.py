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


#: fewest points a connected component needs to count as a fragment; smaller ones are debris
#: (a point whose bonds are all broken is a component of one: it counts in the mass loss instead)
MIN_FRAGMENT_POINTS = 2


def fragment_summary(frags: Fragments, min_points: int = MIN_FRAGMENT_POINTS) -> dict[str, float]:
    """Count and size distribution of the fragments with at least ``min_points`` points.

    Keys: ``fragments`` (count), ``debris_points`` (points in smaller components),
    ``largest_mass_fraction``, ``median_mass_fraction`` and ``mean_points`` of the fragments
    (mass fractions of the whole body), ``mean_speed`` (mass-weighted mean of the fragments'
    centre-of-mass speeds [m/s]) and ``max_speed`` [m/s]. Without fragments the size entries are
    NaN.
    """
    big = frags.sizes >= min_points
    total = frags.masses.sum()
    out = {"fragments": float(big.sum()), "debris_points": float(frags.sizes[~big].sum())}
    if not big.any():
        return out | dict.fromkeys(("largest_mass_fraction", "median_mass_fraction",
                                    "mean_points", "mean_speed", "max_speed"), np.nan)
    mass = frags.masses[big]
    speed = np.linalg.norm(frags.velocities[big], axis=1)
    return out | {"largest_mass_fraction": float(mass.max() / total),
                  "median_mass_fraction": float(np.median(mass) / total),
                  "mean_points": float(frags.sizes[big].mean()),
                  "mean_speed": float(np.sum(mass * speed) / mass.sum()),
                  "max_speed": float(speed.max())}
