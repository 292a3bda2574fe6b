"""The painted initial state: regions over the ambient state, in list order, at given points.

Each background samples it at its own points (the IGA fluid at Gauss points for its projection,
the FV fluid at sub-cell midpoints for its cell averages)."""

from __future__ import annotations

import numpy as np

from blastfsi.core.errors import SceneError


def _points_in_polygon(points: np.ndarray, vertices: np.ndarray) -> np.ndarray:
    """Even–odd rule for points (m, 2) and a closed polygon (k, 2)."""
    x, y = points[:, 0], points[:, 1]
    inside = np.zeros(points.shape[0], dtype=bool)
    k = vertices.shape[0]
    for i in range(k):
        x1, y1 = vertices[i]
        x2, y2 = vertices[(i + 1) % k]
        crosses = (y1 > y) != (y2 > y)
        with np.errstate(divide="ignore", invalid="ignore"):
            xcross = x1 + (y - y1) * (x2 - x1) / (y2 - y1)
        inside ^= crosses & (x < xcross)
    return inside


def region_mask(region, points: np.ndarray) -> np.ndarray:
    """Boolean mask (m,) of points inside a (non-function) region."""
    if region.shape == "disc":
        c = np.asarray(region.center, float)
        return np.sum((points - c) ** 2, axis=1) <= region.radius ** 2
    if region.shape == "rectangle":
        lo, hi = np.asarray(region.lower, float), np.asarray(region.upper, float)
        return np.all((points >= lo) & (points <= hi), axis=1)
    if region.shape == "polygon":
        return _points_in_polygon(points, np.asarray(region.vertices, float))
    raise ValueError(region.shape)  # pragma: no cover


def painted_state(config, points: np.ndarray):
    """The painted initial state of a background config (its ``ambient`` and ``regions``) at
    points (m, 2): p (m,), u (m, 2), T (m,)."""
    m = points.shape[0]
    amb = config.ambient
    p = np.full(m, float(amb.p))
    T = np.full(m, float(amb.T))
    u = np.tile(np.asarray(amb.u, float), (m, 1))
    for i, region in enumerate(config.regions):
        if region.shape == "function":
            try:
                fp, fu, fT = region.function(points)
            except Exception as err:
                raise SceneError(f"background.regions[{i}].function",
                                 f"the callable failed on points of shape {points.shape}: {err}",
                                 hint="it must map x (m, 2) to (p (m,), u (m, 2), T (m,))") from err
            p[:] = np.broadcast_to(np.asarray(fp, float), (m,))
            u[:] = np.broadcast_to(np.asarray(fu, float), (m, 2))
            T[:] = np.broadcast_to(np.asarray(fT, float), (m,))
            bad = ~(np.isfinite(p) & np.isfinite(T) & (p > 0) & (T > 0)) | ~np.isfinite(u).all(1)
            if bad.any():
                k = int(np.nonzero(bad)[0][0])
                raise SceneError(f"background.regions[{i}].function",
                                 "returned a non-positive or non-finite state",
                                 value=(float(p[k]), u[k].tolist(), float(T[k])),
                                 hint=f"at x = {points[k].tolist()}; p and T must be > 0")
            continue
        mask = region_mask(region, points)
        p[mask] = region.p
        T[mask] = region.T
        u[mask] = np.asarray(region.u, float)
    return p, u, T
