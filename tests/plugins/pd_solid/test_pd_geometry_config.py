"""Families, configuration and registry of the PD solid, and its error messages."""


import numpy as np
import pytest
from scipy.spatial.distance import cdist

from blastfsi.core.config import from_mapping
from blastfsi.core.errors import SceneError
from blastfsi.core.integrator import GeneralizedAlpha
from blastfsi.plugins.geometry import cloud as geometry
from blastfsi.plugins.pd_solid.config import PDSolidConfig
from blastfsi.plugins.pd_solid.families import build_families


@pytest.mark.parametrize("support", ["rectangular", "circular"])
def test_families_match_brute_force(support):
    rng = np.random.default_rng(0)
    X = rng.random((60, 2)) * 0.01
    delta = 0.0025
    fam = build_families(X, delta, support)
    d = cdist(X, X, "chebyshev" if support == "rectangular" else "euclidean")
    want = (d <= delta) & ~np.eye(60, dtype=bool)
    got = np.zeros_like(want)
    got[fam.owners(), fam.neighbors] = True
    assert np.array_equal(got, want)
    # pair bookkeeping: reverse of reverse is identity, pairs shared by both directions
    assert np.array_equal(fam.reverse[fam.reverse], np.arange(fam.n_directed))
    assert np.array_equal(fam.pair_of[fam.reverse], fam.pair_of)
    # δ = 2.5h on a grid: 24 neighbours (box), 20 (disc) — notes §c.1
    g = geometry.rectangle((0, 0), (0.02, 0.02), 0.001)
    f2 = build_families(g.positions, 0.0025, support)
    assert f2.counts().max() == (24 if support == "rectangular" else 20)


def _cfg(geom, **kw):
    return from_mapping(PDSolidConfig, {"geometry": geom, **kw}, "bodies[0].solid")


RECT = {"shape": "rectangle", "lower": [0, 0], "upper": [0.01, 0.005], "spacing": 0.001}


def test_config_bounds_and_registry_build():
    from blastfsi.core.interfaces import ForegroundSolid
    from blastfsi.core.registry import get_registry
    from blastfsi.plugins.materials.config import ElasticConfig
    from blastfsi.plugins.materials.model import HypoelasticMaterial

    cfg = _cfg(RECT, horizon_factor=3.0, support="circular")
    lo, hi = cfg.bounds()
    np.testing.assert_allclose(lo, [0, 0])
    np.testing.assert_allclose(hi, [0.01, 0.005])
    ann = _cfg({"shape": "annulus", "center": [0.09, 0.09], "r_inner": 0.02, "r_outer": 0.035,
                "spacing": 0.001})
    np.testing.assert_allclose(ann.bounds()[0], [0.055, 0.055])
    solid = get_registry().build("solid", "pd", cfg,
                                 HypoelasticMaterial(ElasticConfig(7800.0, 200e9, 0.3)), None,
                                 GeneralizedAlpha().levels)
    assert isinstance(solid, ForegroundSolid) and solid.delta == pytest.approx(0.003)


@pytest.mark.parametrize("mapping, match", [
    ({"geometry": RECT, "horizn_factor": 2.5}, "did you mean 'horizon_factor'"),
    ({"geometry": {"shape": "annulus", "center": [0, 0], "spacing": 0.001}}, "r_inner"),
    ({"geometry": {**RECT, "r_inner": 0.1}}, "does not use r_inner"),
    ({"geometry": RECT, "support": "square"}, "allowed: circular, rectangular"),
    ({"geometry": RECT, "rk_order": 3}, "not an allowed choice"),
    ({"geometry": RECT, "critical_stretch": 0.01, "fracture_energy": 1.0}, "not both"),
    ({"geometry": RECT, "initial_velocity": [1.0]}, "expected an array of 2 entries"),
])
def test_config_errors_name_the_key(mapping, match):
    with pytest.raises(SceneError, match=match):
        from_mapping(PDSolidConfig, mapping, "bodies[0].solid")


def test_build_errors(pdh):
    # 10.5 mm at h = 1 mm: round to 10 cells of 1.05 mm (the spacing reported is the cell size)
    assert pdh.rectangle_solid((0, 0), (0.0105, 0.005), 0.001).spacing == pytest.approx(1.05e-3)
    with pytest.raises(SceneError, match="shorter than half a spacing"):
        geometry.rectangle((0, 0), (0.0004, 0.005), 0.001)
    with pytest.raises(SceneError, match="degenerate family"):
        pdh.rectangle_solid((0, 0), (0.01, 0.001), 0.001)      # one row: collinear bonds
    with pytest.raises(SceneError, match="box contains no point"):
        pdh.rectangle_solid((0, 0), (0.01, 0.005), 0.001, prescribed_velocity=[
            {"lower": [1, 1], "upper": [2, 2], "velocity": [0, 0]}])
    from blastfsi.plugins.materials.config import BrittleConfig
    from blastfsi.plugins.materials.model import BrittleDamage

    with pytest.raises(SceneError, match="takes no damage model"):
        pdh.rectangle_solid((0, 0), (0.01, 0.005), 0.001, model="bond_based",
                            damage=BrittleDamage(BrittleConfig(sigma_cr=1e8)))


def test_instability_error_names_the_point(pdh):
    from blastfsi.core.errors import InstabilityError

    s = pdh.rectangle_solid((0, 0), (0.01, 0.005), 0.001)
    s.block.q[1][7, 1] = np.nan
    with pytest.raises(InstabilityError, match=r"non-finite velocity.*point 7"):
        s.check(3, 1e-6, 1e-8)


def test_point_data_fields(pdh):
    s = pdh.rectangle_solid((0, 0), (0.01, 0.005), 0.001)
    data = s.point_data()
    for key in ("displacement", "velocity", "damage", "jacobian", "stress_xx", "free"):
        assert len(data[key]) == s.n
