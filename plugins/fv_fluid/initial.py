"""Initial cell averages: regions painted over the ambient state, averaged over each cell.

The painted state is sampled at ``ic_subcells``² midpoints per cell, turned into conservation
variables U = (ρ, ρu, ρv, ρE) there and averaged. An average of admissible states is admissible
(ρ > 0 and ρe > 0 form a convex set in U), so the cell states stay positive however strong the
jump, and mass and energy are those of the sampled field. The deviation from the ambient state
is what is averaged, so a region-free domain gets the ambient state exactly.
"""

from __future__ import annotations

import numpy as np

from blastfsi.plugins.flow.regions import painted_state


def initial_cell_averages(config, gas_r: float, gamma: float) -> np.ndarray:
    """U (nx ny, 4) per cell, cells numbered i + nx j."""
    nx, ny = config.cells
    dx, dy = config.spacing
    k = config.ic_subcells
    sub = (np.arange(k) + 0.5) / k
    cx = config.lower[0] + dx * (np.arange(nx)[:, None] + sub[None, :])      # (nx, k)
    cy = config.lower[1] + dy * (np.arange(ny)[:, None] + sub[None, :])      # (ny, k)
    # points ordered (j, b, i, a): cell (i, j), sub-point (a, b)
    xs = np.broadcast_to(cx[None, None, :, :], (ny, k, nx, k))
    ys = np.broadcast_to(cy[:, :, None, None], (ny, k, nx, k))
    pts = np.stack([xs.ravel(), ys.ravel()], axis=1)
    p, u, T = painted_state(config, pts)
    amb = config.ambient

    def conservative(p, u, T):
        rho = p / (gas_r * T)
        return np.stack([rho, rho * u[..., 0], rho * u[..., 1],
                         p / (gamma - 1.0) + 0.5 * rho * np.sum(u**2, axis=-1)], axis=-1)

    u_amb = conservative(np.float64(amb.p), np.asarray(amb.u, float), np.float64(amb.T))
    dev = (conservative(p, u, T) - u_amb).reshape(ny, k, nx, k, 4).mean(axis=(1, 3))
    return (u_amb + dev).reshape(nx * ny, 4)
