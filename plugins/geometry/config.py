"""Scene parameters of a point-cloud body's shape (frozen attrs), shared by every point-cloud
solid (PD, RKPM, third-party ones), and the boxes of prescribed velocity.

Example (TOML, under a solid's table)::

    [bodies.solid.geometry]
    shape = "rectangle"
    lower = [0.09, 0.085]
    upper = [0.15, 0.115]
    spacing = 0.002
"""

from __future__ import annotations

import contextlib
import functools
import io
import math
import os
from typing import Literal

import attrs
import numpy as np

from blastfsi.core.config import meta, non_negative, positive
from blastfsi.core.errors import SceneError

_SHAPE_KEYS = {
    "rectangle": ("lower", "upper"),
    "hollow_square": ("center", "outer", "inner"),
    "annulus": ("center", "r_inner", "r_outer"),
    "mesh": ("path",),
}



@attrs.frozen
class GeometryConfig:
    """The body's shape and node spacing (the point clouds of :mod:`.cloud`)."""

    shape: Literal["rectangle", "hollow_square", "annulus", "mesh"] = attrs.field(
        metadata=meta("rectangle | hollow_square | annulus | mesh"))
    spacing: float | None = attrs.field(
        default=None, validator=positive,
        metadata=meta("node spacing h (required except for a mesh, where it defaults to "
                      "sqrt(mean cell area))", "m"))
    lower: tuple[float, float] | None = attrs.field(
        default=None, metadata=meta("rectangle: lower-left corner", "m"))
    upper: tuple[float, float] | None = attrs.field(
        default=None, metadata=meta("rectangle: upper-right corner", "m"))
    center: tuple[float, float] | None = attrs.field(
        default=None, metadata=meta("hollow_square, annulus: centre", "m"))
    outer: float | None = attrs.field(default=None, validator=positive,
                                      metadata=meta("hollow_square: outer side", "m"))
    inner: float | None = attrs.field(default=None, validator=positive,
                                      metadata=meta("hollow_square: side of the hole", "m"))
    r_inner: float | None = attrs.field(default=None, validator=non_negative,
                                        metadata=meta("annulus: inner radius", "m"))
    r_outer: float | None = attrs.field(default=None, validator=positive,
                                        metadata=meta("annulus: outer radius", "m"))
    path: str | None = attrs.field(default=None,
                                   metadata=meta("mesh: a file meshio reads (2D cells)"))

    def __attrs_post_init__(self):
        needed = _SHAPE_KEYS[self.shape]
        missing = [k for k in needed if getattr(self, k) is None]
        if missing:
            raise ValueError(f"shape {self.shape!r} needs {', '.join(missing)} "
                             f"(it uses {', '.join(needed)})")
        if self.shape != "mesh" and self.spacing is None:
            raise ValueError(f"shape {self.shape!r} needs spacing = h [m]")
        others = [k for keys in _SHAPE_KEYS.values() for k in keys
                  if k not in needed and getattr(self, k) is not None]
        if others:
            raise ValueError(f"shape {self.shape!r} does not use {', '.join(sorted(set(others)))}"
                             f"; remove them (it uses {', '.join(needed)})")
        if self.shape == "rectangle" and not all(u > lo for lo, u in zip(self.lower, self.upper)):
            raise ValueError(f"rectangle needs upper > lower in each direction "
                             f"(got lower={self.lower}, upper={self.upper})")
        if self.shape == "hollow_square" and not self.inner < self.outer:
            raise ValueError(f"hollow_square needs inner < outer (got {self.inner}, {self.outer})")
        if self.shape == "annulus" and not self.r_inner < self.r_outer:
            raise ValueError(f"annulus needs r_inner < r_outer (got {self.r_inner}, "
                             f"{self.r_outer})")
        if self.shape == "mesh":
            try:
                _mesh_cloud(self.path, self.spacing)
            except SceneError as err:  # named "geometry.path" by the reader: ours is "path"
                raise SceneError("path", err.message, err.value, err.hint) from None

    def build(self, path: str = "geometry"):
        """The :class:`~.cloud.PointCloud` of this shape."""
        from . import cloud as geometry

        if self.shape == "rectangle":
            return geometry.rectangle(self.lower, self.upper, self.spacing, path)
        if self.shape == "hollow_square":
            return geometry.hollow_square(self.center, self.outer, self.inner, self.spacing, path)
        if self.shape == "annulus":
            return geometry.annulus(self.center, self.r_inner, self.r_outer, self.spacing, path)
        cloud = _mesh_cloud(self.path, self.spacing)[0]  # read and checked with the scene
        return geometry.PointCloud(cloud.positions.copy(), cloud.volumes.copy(), cloud.spacing)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Bounding box (lower, upper) of the shape [m] (of the mesh's cells for a mesh)."""
        if self.shape == "rectangle":
            return np.array(self.lower, float), np.array(self.upper, float)
        if self.shape == "hollow_square":
            c = np.array(self.center, float)
            return c - self.outer / 2, c + self.outer / 2
        if self.shape == "annulus":
            c = np.array(self.center, float)
            return c - self.r_outer, c + self.r_outer
        lo, hi = _mesh_cloud(self.path, self.spacing)[1]
        return lo.copy(), hi.copy()

    def area(self) -> float:
        """Area of the shape [m²] (of the mesh's cells for a mesh)."""
        if self.shape == "rectangle":
            return float(np.prod(np.subtract(self.upper, self.lower)))
        if self.shape == "hollow_square":
            return self.outer ** 2 - self.inner ** 2
        if self.shape == "annulus":
            return math.pi * (self.r_outer ** 2 - self.r_inner ** 2)
        return float(_mesh_cloud(self.path, self.spacing)[0].volumes.sum())

    def node_count(self) -> int:
        """Number of nodes the point cloud will hold (area / h², before it is built)."""
        if self.shape == "mesh":
            return len(_mesh_cloud(self.path, self.spacing)[0].volumes)
        return int(math.ceil(self.area() / self.spacing / self.spacing))

    def contains(self, points) -> np.ndarray:
        """Whether points (m, 2) lie strictly inside the shape (a mesh: its bounding box)."""
        x = np.asarray(points, float)
        if self.shape in ("rectangle", "mesh"):
            lo, hi = self.bounds()
            return np.all((x > lo) & (x < hi), axis=1)
        d = x - np.asarray(self.center, float)
        if self.shape == "hollow_square":
            r = np.abs(d).max(axis=1)
            return (r < self.outer / 2) & (r > self.inner / 2)
        r = np.hypot(d[:, 0], d[:, 1])
        return (r < self.r_outer) & (r > self.r_inner)


def _mesh_cloud(path: str, spacing: float | None):
    """(point cloud, (lower, upper) of the mesh's points) of a mesh file, read once per version
    of the file (the scene checks it, sizes it and bounds it before the solid builds it)."""
    try:
        stamp = os.stat(path).st_mtime_ns
    except OSError:
        raise SceneError("geometry.path", "no such mesh file", value=path,
                         hint="give the path of a file meshio reads (.msh, .vtu, .obj, ...)"
                         ) from None
    return _read_mesh(path, spacing, stamp)


@functools.lru_cache(maxsize=8)
def _read_mesh(path: str, spacing: float | None, stamp: int):
    import meshio

    from .cloud import from_mesh

    try:  # meshio prints its own complaint and calls sys.exit on a file it cannot parse
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
            mesh = meshio.read(path)
    except (Exception, SystemExit) as err:
        raise SceneError("geometry.path", f"cannot read the mesh: {err or type(err).__name__}",
                         value=path, hint="give a file meshio reads (.msh, .vtu, .xdmf, .obj, "
                         "...)") from None
    pts = np.asarray(mesh.points, float)[:, :2]
    return from_mesh(mesh, spacing), (pts.min(axis=0), pts.max(axis=0))


@attrs.frozen
class VelocityBox:
    """Points inside the closed box [lower, upper] move with a fixed velocity (components given)."""

    lower: tuple[float, float] = attrs.field(metadata=meta("lower corner", "m"))
    upper: tuple[float, float] = attrs.field(metadata=meta("upper corner", "m"))
    velocity: tuple[float, float] = attrs.field(metadata=meta("prescribed velocity", "m/s"))
    components: tuple[int, ...] = attrs.field(
        default=(0, 1), metadata=meta("which components are prescribed (0 = x, 1 = y)"))

    def __attrs_post_init__(self):
        if not self.components or any(c not in (0, 1) for c in self.components):
            raise ValueError(f"components must be a non-empty subset of (0, 1) "
                             f"(got {self.components})")
        if not all(u >= lo for lo, u in zip(self.lower, self.upper)):
            raise ValueError(f"box needs upper >= lower (got lower={self.lower}, "
                             f"upper={self.upper})")


def lattice_neighbours(factor: float, circular: bool, closed: bool = True) -> int:
    """Nodes of a unit square lattice within ``factor`` spacings of a node, itself included: in
    a box (|i|, |j| ≤ factor) or a disc (i² + j² ≤ factor²); ``closed=False``: strictly within
    (a kernel that vanishes on its support's edge)."""
    eps = 1e-9 if closed else -1e-9  # a node on the edge, up to round-off, is in or out
    reach = math.floor(factor + eps)
    steps = range(-reach, reach + 1)
    if not circular:
        return len(steps) ** 2
    return sum(1 for i in steps for j in steps if i * i + j * j <= factor * factor + eps)
