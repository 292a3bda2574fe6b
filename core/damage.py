"""The normalised solid mass loss of the paper (Eq. 24), for any solid that reports damage."""

from __future__ import annotations

import numpy as np

#: point damage from which a point counts as lost (fully damaged)
FULL_DAMAGE = 0.99


def normalised_mass_loss(masses: np.ndarray, damage: np.ndarray) -> float:
    """Mass of the points with damage ≥ FULL_DAMAGE over the total mass."""
    return float(masses[damage >= FULL_DAMAGE].sum() / masses.sum())
