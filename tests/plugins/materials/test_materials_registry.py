"""The materials plugin registers through the entry point and builds checked objects."""

import math

import numpy as np
import pytest

from blastfsi.core.config import from_mapping
from blastfsi.core.errors import SceneError
from blastfsi.core.interfaces import DamageModel, Material
from blastfsi.core.registry import get_registry

STEEL = {"density": 7800.0, "youngs_modulus": 200e9, "poisson_ratio": 0.3}


def test_names_registered():
    reg = get_registry()
    assert {"elastic", "j2"} <= set(reg.names("material"))
    assert {"ductile", "brittle"} <= set(reg.names("damage"))


@pytest.mark.parametrize("name,extra", [("elastic", {}),
                                        ("j2", {"yield_stress": 300e6}),
                                        ("j2", {"yield_stress": 300e6, "saturation_stress": 4e8,
                                                "saturation_rate": 10.0})])
def test_build_material_from_table(name, extra):
    reg = get_registry()
    cfg = from_mapping(reg.get("material", name).config, {**STEEL, **extra}, "bodies[0].material")
    m = reg.build("material", name, cfg)
    assert isinstance(m, Material)
    assert (m.density, m.youngs_modulus, m.poisson_ratio) == (7800.0, 200e9, 0.3)
    # plane-strain P wave: (λ + 2μ) = E(1 − ν)/((1 + ν)(1 − 2ν)) = 200e9·0.7/(1.3·0.4) Pa
    assert m.wave_speed() == pytest.approx(math.sqrt(200e9 * 0.7 / (1.3 * 0.4) / 7800.0),
                                           rel=1e-14)
    hist = m.initial_history(3)
    assert set(hist) == set(m.history_layout())
    for k, trail in m.history_layout().items():
        assert hist[k].shape == (3, *trail)


@pytest.mark.parametrize("name,table", [("ductile", {"eps_th": 0.2, "eps_cr": 0.25}),
                                        ("brittle", {"sigma_cr": 1e8}),
                                        ("brittle", {"sigma_cr": 1e8, "sigma_c": 5e8})])
def test_build_damage_from_table(name, table):
    reg = get_registry()
    cfg = from_mapping(reg.get("damage", name).config, table, "bodies[0].damage")
    assert isinstance(reg.build("damage", name, cfg), DamageModel)


@pytest.mark.parametrize("table,match", [
    ({**STEEL, "yield_stres": 3e8}, "did you mean 'yield_stress'"),
    ({**STEEL, "yield_stress": -3e8}, "yield_stress must be a positive"),
    ({**STEEL, "poisson_ratio": 0.5, "yield_stress": 3e8}, r"\(-1, 0.5\)"),
    ({**STEEL, "yield_stress": 3e8, "saturation_stress": 2e8, "saturation_rate": 5.0},
     "at least yield_stress"),
    ({**STEEL, "yield_stress": 3e8, "saturation_stress": 4e8}, "saturation_rate must be"),
    ({**STEEL, "yield_stress": 3e8, "saturation_rate": 4.0}, "without saturation_stress"),
])
def test_bad_material_tables(table, match):
    cls = get_registry().get("material", "j2").config
    with pytest.raises(SceneError, match=match):
        from_mapping(cls, table, "bodies[0].material")


def test_debug_flag_checks_shapes(monkeypatch):
    monkeypatch.setenv("BLASTFSI_DEBUG", "1")     # read when the material is built
    reg = get_registry()
    m = reg.build("material", "elastic", from_mapping(reg.get("material", "elastic").config, STEEL))
    old, new = m.initial_history(2), m.initial_history(2)
    with pytest.raises(ValueError, match="cauchy_out"):
        m.update_stress_into(np.zeros((2, 2, 2)), 1e-6, old, new, np.zeros((3, 3, 3)))
    with pytest.raises(ValueError, match="lacks 'rotation'"):
        m.update_stress_into(np.zeros((2, 2, 2)), 1e-6, {"stress": old["stress"],
                             "stretch": old["stretch"]}, new, np.zeros((2, 3, 3)))
