"""Point clouds of the shared geometry (plugins/geometry/cloud.py): volumes sum to the exact
area of each shape, the rings of an annulus, a mesh's cells become points."""

import math

import numpy as np
import pytest

from blastfsi.core.errors import SceneError
from blastfsi.plugins.geometry import cloud as geometry


def test_rectangle_and_hollow_square_volumes_are_exact():
    c = geometry.rectangle((0.09, 0.085), (0.15, 0.115), 0.002)   # the chamber bar, coarse
    assert c.n == 30 * 15                                           # SCENES.md: 30 × 15 nodes
    assert c.volumes.sum() == pytest.approx(0.06 * 0.03, rel=1e-12)
    hs = geometry.hollow_square((0.12, 0.12), 0.1, 0.05, 0.001)     # the ductile block, fine
    assert hs.volumes.sum() == pytest.approx(0.1 ** 2 - 0.05 ** 2, rel=1e-12)
    rel = np.abs(hs.positions - 0.12)
    assert np.all(np.maximum(rel[:, 0], rel[:, 1]) > 0.025)
    # medium level h = 1.5 mm: 100/1.5 is not whole, so 67 cells of 1.4925 mm; the hole edge
    # cuts cells, the area is right to within one layer of cells around the hole
    hm = geometry.hollow_square((0.12, 0.12), 0.1, 0.05, 0.0015)
    assert hm.spacing == pytest.approx(0.1 / 67, rel=1e-12)
    assert abs(hm.volumes.sum() - (0.1 ** 2 - 0.05 ** 2)) <= 4 * 0.05 * hm.spacing


def test_annulus_rings_and_area():
    a = geometry.annulus((0.09, 0.09), 0.02, 0.035, 0.001)          # the brittle cylinder, fine
    r = np.linalg.norm(a.positions - 0.09, axis=1)
    radii = np.unique(np.round(r, 12))
    np.testing.assert_allclose(radii, 0.02 + (np.arange(15) + 0.5) * 0.001, rtol=1e-12)
    assert a.volumes.sum() == pytest.approx(math.pi * (0.035 ** 2 - 0.02 ** 2), rel=1e-12)
    # uniform θ spacing on each ring, close to h
    ring = np.isclose(r, radii[0])
    theta = np.sort(np.arctan2(*(a.positions[ring] - 0.09).T[::-1]))
    gaps = np.diff(theta)
    assert np.ptp(gaps) < 1e-9 and abs(gaps[0] * radii[0] / 0.001 - 1) < 0.05


def test_mesh_cells_become_points(tmp_path):
    import meshio

    # 2 × 1 quads and 2 triangles of a unit square strip: areas 0.5, 0.5 (quads) + 0.25 × 2
    pts = np.array([[0, 0], [1, 0], [2, 0], [0, 1], [1, 1], [2, 1], [3, 0.5]], float) * 0.01
    cells = [("quad", np.array([[0, 1, 4, 3], [1, 2, 5, 4]])),
             ("triangle", np.array([[2, 6, 5], [2, 5, 6]]))]   # second one clockwise
    path = tmp_path / "body.vtu"
    meshio.write(str(path), meshio.Mesh(np.column_stack([pts, np.zeros(7)]), cells))
    c = geometry.from_mesh(path)
    assert c.n == 4
    np.testing.assert_allclose(c.volumes, [1e-4, 1e-4, 0.5e-4, 0.5e-4], rtol=1e-12)
    np.testing.assert_allclose(c.positions[0], [0.005, 0.005], rtol=1e-12)
    np.testing.assert_allclose(c.positions[2], [(0.02 + 0.03 + 0.02) / 3, 0.005], rtol=1e-12)
    with pytest.raises(SceneError, match="cannot read the mesh"):
        geometry.from_mesh(tmp_path / "missing.msh")
