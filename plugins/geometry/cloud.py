"""Point clouds for meshfree solids: a node per cell with the cell's volume (area in 2D).

Public API (shared by every point-cloud solid: PD, RKPM, third-party ones)::

    cloud = rectangle(lower, upper, h)                 # node at each cell centroid
    cloud = hollow_square(center, outer, inner, h)     # square minus a centred square hole
    cloud = annulus(center, r_inner, r_outer, h)       # rings at radial spacing h, uniform in θ
    cloud = from_mesh(path_or_mesh)                    # cells of any 2D mesh meshio reads
    mask  = in_box(cloud.positions, lower, upper)      # points inside a closed box

Every generator returns a :class:`PointCloud` whose volumes sum to the exact area of the shape
(rectangle, hollow square, annulus) or of the mesh. The shapes' nodes are built about the shape's
centre (its ``origin``) as offsets that are exact mirror images across the centre lines
(``local_positions``): a solid that computes with them keeps a symmetric set-up bitwise
symmetric, which global coordinates cannot (x ↦ 2c − x is not exact in floating point).
Bad input raises :class:`~blastfsi.core.errors.SceneError` naming the key (``path``), the value
and a fix.
"""

from __future__ import annotations

import logging
import math

import attrs
import numpy as np

from blastfsi.core.errors import SceneError

log = logging.getLogger(__name__)

#: relative tolerance when a length must be a whole number of spacings
_FIT_RTOL = 1e-6


@attrs.frozen(eq=False)
class PointCloud:
    """Nodes of a body.

    positions : (n, d) reference positions [m]
    volumes : (n,) reference volumes (areas per unit thickness in 2D) [m^d]
    spacing : nominal spacing h [m]
    origin : (d,) the body frame's origin [m] (the shape's centre; None: the global origin)
    local : (n, d) positions in the body frame, computed exactly rather than as positions −
        origin (None: the positions)
    """

    positions: np.ndarray
    volumes: np.ndarray
    spacing: float
    origin: np.ndarray | None = None
    local: np.ndarray | None = None

    @property
    def local_positions(self) -> np.ndarray:
        """Positions in the body frame (origin + local = positions, to rounding) [m]."""
        return self.positions if self.local is None else self.local

    @property
    def n(self) -> int:
        return int(self.positions.shape[0])

    @property
    def dim(self) -> int:
        return int(self.positions.shape[1])

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Bounding box of the node positions (lower, upper) [m]."""
        return self.positions.min(axis=0), self.positions.max(axis=0)


def _cells(length: float, h: float, path: str, what: str) -> int:
    """Number of cells of about size h along ``length``; the cell size becomes length/n."""
    if not (h > 0 and math.isfinite(h)):
        raise SceneError(f"{path}.spacing", "must be a positive finite number", value=h)
    if not (length > 0 and math.isfinite(length)):
        raise SceneError(path, f"{what} must be positive", value=length)
    n = int(round(length / h))
    if n < 1:
        raise SceneError(f"{path}.spacing", f"{what} {length:g} m is shorter than half a "
                         "spacing", value=h, hint=f"use spacing <= {length:.6g}")
    if abs(n * h - length) > _FIT_RTOL * length:
        log.info("%s: %s %.6g m is not a whole number of spacings %.6g m; using %d cells of "
                 "%.6g m", path, what, length, h, n, length / n)
    return n


def _grid(nx: int, ny: int, hx: float, hy: float) -> np.ndarray:
    """Cell centres of an nx × ny grid centred on 0: (k − (n − 1)/2)·h, exact mirror images
    (the half-integer factor is exact, its product with h rounds symmetrically)."""
    xs = (np.arange(nx) - 0.5 * (nx - 1)) * hx
    ys = (np.arange(ny) - 0.5 * (ny - 1)) * hy
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    return np.column_stack([gx.ravel(), gy.ravel()])


def rectangle(lower, upper, h: float, path: str = "geometry") -> PointCloud:
    """Nodes at the centroids of an nx × ny grid of square cells of side h covering the box."""
    lower = np.asarray(lower, dtype=float)
    upper = np.asarray(upper, dtype=float)
    if lower.shape != (2,) or upper.shape != (2,):
        raise SceneError(path, "lower and upper must be 2-vectors", value=(lower, upper))
    size = upper - lower
    nx = _cells(size[0], h, path, "width (upper[0] - lower[0])")
    ny = _cells(size[1], h, path, "height (upper[1] - lower[1])")
    hx, hy = size[0] / nx, size[1] / ny
    center = 0.5 * (lower + upper)
    local = _grid(nx, ny, hx, hy)
    return PointCloud(center + local, np.full(len(local), hx * hy), float(max(hx, hy)),
                      center, local)


def hollow_square(center, outer: float, inner: float, h: float,
                  path: str = "geometry") -> PointCloud:
    """A square of side ``outer`` minus a centred square hole of side ``inner``, on one grid.

    The cells of an n × n grid over the outer square (n = round(outer/h)) whose centroids lie
    outside the hole are kept; the volumes sum to the exact area when the hole's edges fall on
    cell boundaries ((outer − inner)/2 a whole number of cells), otherwise to within one layer.
    """
    center = np.asarray(center, dtype=float)
    if not (0 < inner < outer):
        raise SceneError(f"{path}.inner", "the hole must be smaller than the square "
                         "(0 < inner < outer)", value=(inner, outer))
    n = _cells(outer, h, path, "outer side")
    hs = outer / n
    local = _grid(n, n, hs, hs)
    rel = np.abs(local)
    local = local[np.maximum(rel[:, 0], rel[:, 1]) > inner / 2.0]
    return PointCloud(center + local, np.full(len(local), hs * hs), float(hs), center, local)


def annulus(center, r_inner: float, r_outer: float, h: float,
            path: str = "geometry") -> PointCloud:
    """Rings at radii r_in + (k + ½)h_r, each with round(2πr/h) nodes uniformly spaced in θ.

    Each node carries the area of its annular sector, 2π r h_r / n_θ, so the volumes sum to
    π (r_out² − r_in²) exactly.
    """
    center = np.asarray(center, dtype=float)
    if not (0 <= r_inner < r_outer):
        raise SceneError(f"{path}.r_inner", "need 0 <= r_inner < r_outer",
                         value=(r_inner, r_outer))
    nr = _cells(r_outer - r_inner, h, path, "ring thickness (r_outer - r_inner)")
    hr = (r_outer - r_inner) / nr
    pts, vols = [], []
    for k in range(nr):
        r = r_inner + (k + 0.5) * hr
        nt = max(int(round(2.0 * math.pi * r / h)), 3)
        theta = (np.arange(nt) + 0.5) * (2.0 * math.pi / nt)
        pts.append(np.column_stack([r * np.cos(theta), r * np.sin(theta)]))
        vols.append(np.full(nt, 2.0 * math.pi * r * hr / nt))
    local = np.concatenate(pts)
    return PointCloud(center + local, np.concatenate(vols), float(hr), center, local)


def _polygon_area_centroid(xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Signed area (m,) and centroid (m, 2) of m polygons with k vertices each (m, k, 2)."""
    x, y = xy[..., 0], xy[..., 1]
    xn, yn = np.roll(x, -1, axis=1), np.roll(y, -1, axis=1)
    cross = x * yn - xn * y
    area = 0.5 * cross.sum(axis=1)
    cx = ((x + xn) * cross).sum(axis=1) / (6.0 * area)
    cy = ((y + yn) * cross).sum(axis=1) / (6.0 * area)
    return area, np.column_stack([cx, cy])


#: first-order cell types whose corner nodes, in meshio order, trace the polygon
_POLYGON_CELLS = ("triangle", "quad", "polygon")
_HIGHER_ORDER = {"triangle6": 3, "triangle7": 3, "quad8": 4, "quad9": 4}


def from_mesh(mesh, spacing: float | None = None, path: str = "geometry") -> PointCloud:
    """A node per 2D cell (triangles, quads, polygons) of a meshio mesh or file, at its centroid.

    ``spacing`` defaults to the square root of the mean cell area. Cells with clockwise vertex
    order are accepted (their area is taken with its absolute value).
    """
    import meshio

    if not isinstance(mesh, meshio.Mesh):
        try:
            mesh = meshio.read(str(mesh))
        except Exception as err:  # meshio raises many kinds; name the file and the cause
            raise SceneError(f"{path}.path", f"cannot read the mesh: {err}", value=str(mesh),
                             hint="give a file meshio reads (.msh, .vtu, .xdmf, .obj, ...)") \
                from None
    pts2 = np.asarray(mesh.points, dtype=float)[:, :2]
    cents, areas = [], []
    for block in mesh.cells:
        kind = block.type
        conn = np.asarray(block.data)
        if kind in _HIGHER_ORDER:
            conn = conn[:, :_HIGHER_ORDER[kind]]
        elif not (kind in _POLYGON_CELLS or kind.startswith("polygon")):
            continue
        area, cen = _polygon_area_centroid(pts2[conn])
        cents.append(cen)
        areas.append(np.abs(area))
    if not cents:
        types = sorted({b.type for b in mesh.cells})
        raise SceneError(f"{path}.path", "the mesh has no 2D cells", value=types,
                         hint="mesh the body with triangles, quads or polygons")
    vol = np.concatenate(areas)
    if np.any(vol <= 0):
        bad = int(np.argmin(vol))
        raise SceneError(f"{path}.path", f"cell {bad} has zero area", value=float(vol[bad]),
                         hint="remove degenerate cells from the mesh")
    h = float(spacing) if spacing is not None else float(np.sqrt(vol.mean()))
    return PointCloud(np.concatenate(cents), vol, h)


def in_box(points: np.ndarray, lower, upper) -> np.ndarray:
    """Boolean mask (n,) of points inside the closed box [lower, upper]."""
    lower = np.asarray(lower, dtype=float)
    upper = np.asarray(upper, dtype=float)
    return np.all((points >= lower) & (points <= upper), axis=1)
