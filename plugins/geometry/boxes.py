"""Boxes of points on a cloud: prescribed velocities and edge tractions (in place on a solid's
block, or as nodal forces). Shared by every point-cloud solid.

A box is anything with ``lower`` and ``upper`` corners (:class:`.config.VelocityBox`, a solid's
traction box); a box that holds no point is a :class:`~blastfsi.core.errors.SceneError` at its
key path.
"""

from __future__ import annotations

import numpy as np

from blastfsi.core.errors import SceneError

from .cloud import in_box


def points_in_box(points: np.ndarray, box, path: str) -> np.ndarray:
    """Mask of the points inside ``box`` (with ``lower`` and ``upper``); SceneError at ``path``
    if there are none."""
    mask = in_box(points, box.lower, box.upper)
    if not mask.any():
        raise SceneError(path, "the box contains no point", value=(box.lower, box.upper),
                         hint="enlarge it to cover the nodes (cell centroids)")
    return mask


def apply_velocities_into(block, reference_positions: np.ndarray, initial_velocity,
                          prescribed_velocity) -> None:
    """Set a solid block's initial velocity and fix its prescribed components (in place).

    ``initial_velocity`` is a vector (d,) or a callable f(X (n, d)) -> (n, d);
    ``prescribed_velocity`` a sequence of boxes with ``lower``, ``upper``, ``velocity`` and
    ``components``: the points inside get that velocity on those components and
    ``block.fixed`` set there.
    """
    vel = block.q[1]
    if callable(initial_velocity):
        val = np.asarray(initial_velocity(reference_positions.copy()), dtype=float)
        if val.shape != vel.shape or not np.all(np.isfinite(val)):
            raise SceneError("initial_velocity", f"the callable must return finite values "
                             f"of shape {vel.shape}", value=getattr(val, "shape", val))
        vel[...] = val
    else:
        vel[...] = np.asarray(initial_velocity, dtype=float)[None, :]
    for k, box in enumerate(prescribed_velocity):
        mask = points_in_box(reference_positions, box, f"prescribed_velocity[{k}]")
        for c in box.components:
            vel[mask, c] = box.velocity[c]
            block.fixed[mask, c] = True
    block.qa[1][...] = vel


def traction_forces(reference_positions: np.ndarray, volumes: np.ndarray, boxes) -> np.ndarray:
    """Nodal forces (n, d) [N/m] of edge tractions, each box's ``traction`` × ``length`` spread
    over the points inside it in proportion to their volumes."""
    force = np.zeros_like(reference_positions)
    for k, box in enumerate(boxes):
        mask = points_in_box(reference_positions, box, f"tractions[{k}]")
        share = volumes[mask] / volumes[mask].sum()
        force[mask] += box.length * share[:, None] * np.asarray(box.traction, float)[None, :]
    return force
