"""Smoothing cells of the stabilised conforming nodal integration, and their edge quadrature.

SCNI needs cells that tile the body (conforming): the smoothed gradient of cell c is
b̃_I(c) = (1/A_c) ∮_{∂Ω_c} Ψ_I n dΓ, and because interior edges are shared, with the same
quadrature points on both sides, Σ_c A_c b̃_I(c) = ∮_Γ Ψ_I n dΓ (the integration constraint that
makes the linear patch test pass). Cells are convex polygons given counter-clockwise as
(n_c, n_v, 2) vertex arrays; ``owner`` names the node whose material point a cell is.

Grid clouds (``rectangle``, ``hollow_square`` of the PD geometry module) use their grid cells;
``subdivide`` splits every cell into 4 quadrants (SCNI on sub-cells: four strain points per node,
which removes the spurious low-energy modes of one-point nodal integration).
"""

from __future__ import annotations

import attrs
import numpy as np


@attrs.frozen(eq=False)
class Cells:
    """Conforming smoothing cells: ``vertices`` (n_c, n_v, 2) CCW, ``owner`` (n_c,) node index."""

    vertices: np.ndarray
    owner: np.ndarray

    @property
    def n(self) -> int:
        return int(self.vertices.shape[0])

    def areas(self) -> np.ndarray:
        x, y = self.vertices[..., 0], self.vertices[..., 1]
        return 0.5 * np.sum(x * np.roll(y, -1, axis=1) - np.roll(x, -1, axis=1) * y, axis=1)

    def centroids(self) -> np.ndarray:
        x, y = self.vertices[..., 0], self.vertices[..., 1]
        xn, yn = np.roll(x, -1, axis=1), np.roll(y, -1, axis=1)
        cr = x * yn - xn * y
        a = 0.5 * cr.sum(axis=1)
        return np.column_stack([((x + xn) * cr).sum(1) / (6 * a), ((y + yn) * cr).sum(1) / (6 * a)])


def grid_cells(centres: np.ndarray, hx: float, hy: float) -> Cells:
    """Axis-aligned hx × hy boxes around ``centres`` (n, 2), one per node."""
    c = np.asarray(centres, float)
    off = np.array([[-0.5 * hx, -0.5 * hy], [0.5 * hx, -0.5 * hy], [0.5 * hx, 0.5 * hy],
                    [-0.5 * hx, 0.5 * hy]])
    return Cells(c[:, None, :] + off[None], np.arange(len(c), dtype=np.int64))


def subdivide(cells: Cells) -> Cells:
    """Split each quadrilateral into 4 by its edge midpoints and centroid (same owner)."""
    v = cells.vertices
    if v.shape[1] != 4:
        raise ValueError("subdivide handles quadrilateral cells only")
    ctr = cells.centroids()
    mid = 0.5 * (v + np.roll(v, -1, axis=1))  # mid[j] between v[j] and v[j+1]
    subs = []
    for j in range(4):
        subs.append(np.stack([v[:, j], mid[:, j], ctr, mid[:, j - 1]], axis=1))
    verts = np.stack(subs, axis=1).reshape(-1, 4, 2)
    return Cells(verts, np.repeat(cells.owner, 4))


def gauss_legendre(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Points and weights on [0, 1]."""
    x, w = np.polynomial.legendre.leggauss(n)
    return 0.5 * (x + 1.0), 0.5 * w


@attrs.frozen(eq=False)
class EdgeQuadrature:
    """Quadrature on every cell edge: ``points`` (m, 2), ``cell`` (m,), ``wn`` (m, 2) = weight ×
    outward normal, ``boundary`` (m,) bool (edge on the body's boundary)."""

    points: np.ndarray
    cell: np.ndarray
    wn: np.ndarray
    boundary: np.ndarray

    def boundary_points(self):
        """(points, weights, outward normals) of the boundary edges."""
        b = self.boundary
        w = np.linalg.norm(self.wn[b], axis=1)
        return self.points[b], w, self.wn[b] / w[:, None]


def edge_quadrature(cells: Cells, n_gauss: int, tol: float) -> EdgeQuadrature:
    """Gauss points on every edge; an edge is on the boundary when no other cell has it.

    ``tol`` [m] is the distance under which two edge midpoints are the same edge.
    """
    v = cells.vertices
    nc, nv, _ = v.shape
    a = v.reshape(-1, 2)
    b = np.roll(v, -1, axis=1).reshape(-1, 2)
    d = b - a
    normal = np.column_stack([d[:, 1], -d[:, 0]])  # outward for CCW polygons, |normal| = length
    mid = 0.5 * (a + b)
    key = np.round(mid / tol).astype(np.int64)
    _, inverse, counts = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    on_boundary = counts[inverse.ravel()] == 1
    t, w = gauss_legendre(n_gauss)
    pts = a[:, None, :] + t[None, :, None] * d[:, None, :]
    wn = w[None, :, None] * normal[:, None, :]
    cell = np.repeat(np.repeat(np.arange(nc), nv), n_gauss)
    return EdgeQuadrature(pts.reshape(-1, 2), cell, wn.reshape(-1, 2),
                          np.repeat(on_boundary, n_gauss))
