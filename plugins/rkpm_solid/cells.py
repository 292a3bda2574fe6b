"""Smoothing cells of the stabilised conforming nodal integration, and their edge quadrature.

SCNI needs cells that tile the body (conforming): the smoothed gradient of cell c is
b̃_I(c) = (1/A_c) ∮_{∂Ω_c} Ψ_I n dΓ, and because interior edges are shared, with the same
quadrature points on both sides, Σ_c A_c b̃_I(c) = ∮_Γ Ψ_I n dΓ (the integration constraint that
makes the linear patch test pass). Cells are convex polygons given counter-clockwise as
(n_c, n_v, 2) vertex arrays; ``owner`` names the node whose material point a cell is.

Cells per geometry of the PD generators (same node order): grid cells for ``rectangle`` and
``hollow_square``; for ``annulus`` the annular sectors as polygons whose arcs are chords through
every θ-split of both neighbouring rings (so adjacent cells share identical edges; the body is
the inscribed polygon, area error O(h²/r²)); for ``mesh`` the mesh cells themselves. Polygons
with fewer vertices are padded by repeating the last vertex (zero-length edges carry no weight).
``subdivide`` splits every cell into one quadrilateral per edge around its centroid (four
quadrants for a quadrilateral: SCNI on sub-cells).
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
    """Split each cell into [v_j, mid_j, centroid, mid_{j−1}] per edge j (same owner); cells
    from zero-length (padding) edge pairs are dropped."""
    v = cells.vertices
    nv = v.shape[1]
    ctr = cells.centroids()
    mid = 0.5 * (v + np.roll(v, -1, axis=1))  # mid[j] between v[j] and v[j+1]
    subs = [np.stack([v[:, j], mid[:, j], ctr, mid[:, j - 1]], axis=1) for j in range(nv)]
    verts = np.stack(subs, axis=1).reshape(-1, 4, 2)
    owner = np.repeat(cells.owner, nv)
    sub = Cells(verts, owner)
    scale = np.abs(cells.areas()).max()
    keep = sub.areas() > 1e-12 * scale
    return Cells(np.ascontiguousarray(verts[keep]), owner[keep])


def pad_polygons(polygons) -> np.ndarray:
    """Stack polygons of k_i vertices (k_i, 2) into (n, max k, 2), repeating last vertices."""
    kmax = max(len(p) for p in polygons)
    out = np.empty((len(polygons), kmax, 2))
    for i, p in enumerate(polygons):
        out[i, :len(p)] = p
        out[i, len(p):] = p[-1]
    return out


def annulus_cells(center, r_inner: float, r_outer: float, h: float) -> Cells:
    """The sectors of :func:`blastfsi.plugins.geometry.cloud.annulus`, same node order."""
    import math

    c = np.asarray(center, float)
    nr = int(round((r_outer - r_inner) / h))
    hr = (r_outer - r_inner) / nr
    counts = [max(int(round(2.0 * math.pi * (r_inner + (k + 0.5) * hr) / h)), 3)
              for k in range(nr)]

    def splits(k):
        return np.arange(counts[k] + 1) * (2.0 * math.pi / counts[k])

    def arc(r, t0, t1, extra):
        inside = extra[(extra > t0 + 1e-12) & (extra < t1 - 1e-12)]
        th = np.concatenate([[t0], np.sort(inside), [t1]])
        return np.column_stack([c[0] + r * np.cos(th), c[1] + r * np.sin(th)])

    polys = []
    for k in range(nr):
        ra, rb = r_inner + k * hr, r_inner + (k + 1) * hr
        below = splits(k - 1) if k > 0 else np.array([])
        above = splits(k + 1) if k + 1 < nr else np.array([])
        s = splits(k)
        for i in range(counts[k]):
            inner = arc(ra, s[i], s[i + 1], below) if ra > 0 else c[None, :]
            outer = arc(rb, s[i], s[i + 1], above)[::-1]
            poly = np.concatenate([inner, outer])[::-1]  # counter-clockwise
            polys.append(poly)
    return Cells(pad_polygons(polys), np.arange(len(polys), dtype=np.int64))


def mesh_cells(mesh) -> Cells:
    """The 2D cells of a meshio mesh (or file), counter-clockwise, in the order in which
    :func:`blastfsi.plugins.geometry.cloud.from_mesh` numbers its nodes."""
    import meshio

    if not isinstance(mesh, meshio.Mesh):
        mesh = meshio.read(str(mesh))
    pts = np.asarray(mesh.points, dtype=float)[:, :2]
    corners = {"triangle6": 3, "triangle7": 3, "quad8": 4, "quad9": 4}
    polys = []
    for block in mesh.cells:
        conn = np.asarray(block.data)
        if block.type in corners:
            conn = conn[:, :corners[block.type]]
        elif not (block.type in ("triangle", "quad") or block.type.startswith("polygon")):
            continue
        for row in conn:
            p = pts[row]
            x, y = p[:, 0], p[:, 1]
            if np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) < 0:
                p = p[::-1]
            polys.append(p)
    return Cells(pad_polygons(polys), np.arange(len(polys), dtype=np.int64))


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
    real = np.repeat(np.linalg.norm(d, axis=1) > tol, n_gauss)  # drop padding edges
    return EdgeQuadrature(pts.reshape(-1, 2)[real], cell[real], wn.reshape(-1, 2)[real],
                          np.repeat(on_boundary, n_gauss)[real])
