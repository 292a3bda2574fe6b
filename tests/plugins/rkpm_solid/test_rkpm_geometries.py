"""Smoothing cells of every PD-generator geometry: annulus (full disc too), hollow square and a
triangle mesh tile the body, and the patch test passes on each."""

import math

import meshio
import numpy as np
import pytest
import scipy.sparse.linalg as spla

from blastfsi.core.config import from_mapping
from blastfsi.core.integrator import GeneralizedAlpha
from blastfsi.plugins.rkpm_solid.config import RKPMSolidConfig
from blastfsi.plugins.rkpm_solid.model import RKPMSolid


def _build(geometry, steel, **opts):
    return RKPMSolid(from_mapping(RKPMSolidConfig, {"geometry": geometry, **opts}), steel, None,
                     GeneralizedAlpha().levels)


def _patch_error(s, linfield):
    X = s.reference_positions
    g, G = linfield(X)
    m = s.material
    eps = 0.5 * (G + G.T)
    sig = m.lam * np.trace(eps) * np.eye(2) + 2 * m.mu * eps
    f = s.boundary_force(lambda p, n: n @ sig.T).ravel()
    K = s.linear_stiffness()
    far = int(np.argmax(np.linalg.norm(X - X[0], axis=1)))  # pin rotation with a far node
    comp = 1 if abs(X[far, 0] - X[0, 0]) > abs(X[far, 1] - X[0, 1]) else 0
    fixed = np.array([0, 1, 2 * far + comp])
    free = np.setdiff1d(np.arange(2 * s.n), fixed)
    d = np.zeros(2 * s.n)
    d[fixed] = g.ravel()[fixed]
    d[free] = spla.spsolve(K[free][:, free].tocsc(), f[free] - K[free][:, fixed] @ d[fixed])
    return np.max(np.abs(d - g.ravel())) / np.max(np.abs(g))


@pytest.mark.parametrize("r_inner", [0.05, 0.0])
@pytest.mark.parametrize("integration", ["scni", "scni_subcells"])
def test_annulus(steel, linfield, r_inner, integration):
    s = _build({"shape": "annulus", "center": [0.1, 0.2], "r_inner": r_inner, "r_outer": 0.15,
                "spacing": 0.01}, steel, integration=integration)
    # cells are the inscribed polygons of the sectors: area and perimeter below the exact
    # annulus values π(r_o² − r_i²) and 2π(r_o + r_i) by O((h/r)²) (measured 2e-4 and 5e-4)
    area = math.pi * (0.15**2 - r_inner**2)
    perimeter = 2 * math.pi * (0.15 + r_inner)
    _, w, _ = s.quadrature.boundary_points()
    assert s.area.sum() == pytest.approx(area, rel=2e-3) and s.area.sum() < area
    assert w.sum() == pytest.approx(perimeter, rel=2e-3) and w.sum() < perimeter
    assert _patch_error(s, linfield) < 1e-10  # measured ≤ 2.2e-12


def test_hollow_square(steel, linfield):
    s = _build({"shape": "hollow_square", "center": [0.0, 0.0], "outer": 0.2, "inner": 0.1,
                "spacing": 0.025}, steel)
    assert s.area.sum() == pytest.approx(0.2**2 - 0.1**2, rel=1e-12)
    _, w, _ = s.quadrature.boundary_points()
    assert w.sum() == pytest.approx(4 * 0.2 + 4 * 0.1, rel=1e-12)  # outer + hole perimeter
    assert _patch_error(s, linfield) < 1e-10


def test_triangle_mesh(steel, linfield, tmp_path):
    # a 10 × 6 grid of squares on [0, 1] × [0, 0.6], each cut into two triangles, interior
    # vertices moved by up to ±0.2h
    rng = np.random.default_rng(12)
    h = 0.1
    xs, ys = np.meshgrid(np.linspace(0, 1, 11), np.linspace(0, 0.6, 7), indexing="ij")
    pts = np.column_stack([xs.ravel(), ys.ravel()])
    interior = (pts[:, 0] > 0) & (pts[:, 0] < 1) & (pts[:, 1] > 0) & (pts[:, 1] < 0.6)
    pts[interior] += rng.uniform(-0.2, 0.2, size=(interior.sum(), 2)) * h
    tri = []
    for i in range(10):
        for j in range(6):
            a, b, c, d = i * 7 + j, (i + 1) * 7 + j, (i + 1) * 7 + j + 1, i * 7 + j + 1
            tri += [[a, b, c], [a, c, d]]
    path = tmp_path / "plate.vtu"
    meshio.write(str(path), meshio.Mesh(np.column_stack([pts, np.zeros(len(pts))]),
                                        [("triangle", np.array(tri))]))
    s = _build({"shape": "mesh", "path": str(path)}, steel)
    assert s.n == 120 and s.area.sum() == pytest.approx(0.6, rel=1e-12)
    assert _patch_error(s, linfield) < 1e-10
