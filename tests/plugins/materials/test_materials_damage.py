"""Damage laws on hand-built states with hand-computed answers (formulation-notes §d.3, §d.4)."""

import numpy as np
import pytest

from blastfsi.core.config import from_mapping
from blastfsi.core.errors import SceneError
from blastfsi.plugins.materials.config import BrittleConfig, DuctileConfig
from blastfsi.plugins.materials.model import BrittleDamage, DuctileDamage, check_compatible

MPA = 1e6


@pytest.fixture
def ductile():
    # the C-SHELL example values ε_th = 0.2, ε_cr = 0.25 (formulation-notes §d.3)
    return DuctileDamage(DuctileConfig(eps_th=0.2, eps_cr=0.25))


def test_ductile_ramp_hand_values(ductile):
    eqps = np.array([0.1, 0.2, 0.2125, 0.225, 0.25, 0.3])
    # (ε̄p − 0.2)/0.05 clipped to [0, 1]: 0, 0, 0.25, 0.5, 1, 1
    want = np.array([0.0, 0.0, 0.25, 0.5, 1.0, 1.0])
    out = np.full(6, -1.0)
    ductile.update_damage_into(None, {"eqps": eqps}, np.zeros(6), out)
    assert out == pytest.approx(want, abs=1e-12)


def test_ductile_is_irreversible(ductile):
    eqps = np.array([0.1, 0.225, 0.225, 0.3])
    old = np.array([0.7, 0.3, 0.6, 0.0])  # damage reached earlier
    out = np.empty(4)
    ductile.update_damage_into(None, {"eqps": eqps}, old, out)
    # max(old, ramp): max(0.7, 0) = 0.7, max(0.3, 0.5) = 0.5, max(0.6, 0.5) = 0.6, 1
    assert out == pytest.approx([0.7, 0.5, 0.6, 1.0], abs=1e-12)


@pytest.fixture
def brittle():
    # σ_cr = 100 MPa, r_th = 0.99 (formulation-notes §d.4), tension only
    return BrittleDamage(BrittleConfig(sigma_cr=100 * MPA))


def _stress(s11=0.0, s22=0.0, s12=0.0, s33=0.0):
    return np.array([[s11, s12, 0.0], [s12, s22, 0.0], [0.0, 0.0, s33]]) * MPA


def test_brittle_hand_values(brittle):
    states = np.stack([
        _stress(s11=99.0),                 # σ1/σ_cr = 0.99 = r_th → 0
        _stress(s11=99.5),                 # 0.995 → (0.995 − 0.99)/0.01 = 0.5
        _stress(s12=100.0),                # pure shear: σ1 = |σ12| = 100 → r = 1 → 1
        _stress(s11=60, s22=60, s12=39.5),  # σ1 = 60 + 39.5 = 99.5 → 0.5
        _stress(s11=10, s22=-20, s33=99.8),  # plane strain, σ33 is the largest → 0.8
        _stress(s11=-500.0),               # compression with no σ_c → 0
        _stress(s11=150.0),                # beyond σ_cr → 1
    ])
    out = np.empty(len(states))
    brittle.update_damage_into(states, {}, np.zeros(len(states)), out)
    assert out == pytest.approx([0.0, 0.5, 1.0, 0.5, 0.8, 0.0, 1.0], abs=1e-9)


def test_brittle_compression_and_irreversibility():
    # σ_c = 200 MPa (compressive magnitude)
    model = BrittleDamage(BrittleConfig(sigma_cr=100 * MPA, sigma_c=200 * MPA))
    states = np.stack([
        _stress(s11=-199.0),  # −σ_min/σ_c = 0.995 → 0.5
        _stress(s11=-190.0),  # 0.95 < r_th → 0, keeps old 0.9
        _stress(s11=99.5, s22=-199.8),  # tension 0.5, compression (0.999 − 0.99)/0.01 = 0.9
        _stress(s11=50.0),    # nothing, and the old 0.2 stays
    ])
    old = np.array([0.0, 0.9, 0.0, 0.2])
    out = np.empty(4)
    model.update_damage_into(states, {}, old, out)
    assert out == pytest.approx([0.5, 0.9, 0.9, 0.2], abs=1e-9)


def test_bad_damage_configs_are_scene_errors():
    with pytest.raises(SceneError, match="eps_cr"):
        from_mapping(DuctileConfig, {"eps_th": 0.3, "eps_cr": 0.25}, "bodies[0].damage")
    with pytest.raises(SceneError, match="did you mean 'sigma_cr'"):
        from_mapping(BrittleConfig, {"sigma_crit": 1e8}, "bodies[0].damage")
    with pytest.raises(SceneError, match="r_th"):
        from_mapping(BrittleConfig, {"sigma_cr": 1e8, "r_th": 1.0}, "bodies[0].damage")


def test_ductile_needs_a_plastic_material(elastic, j2_linear, ductile, brittle):
    with pytest.raises(SceneError, match="eqps"):
        check_compatible(elastic, ductile)
    check_compatible(j2_linear, ductile)
    check_compatible(elastic, brittle)
    check_compatible(elastic, None)
    with pytest.raises(SceneError, match="j2"):
        ductile.update_damage_into(None, {"stress": np.zeros((1, 3, 3))}, np.zeros(1),
                                   np.zeros(1))
