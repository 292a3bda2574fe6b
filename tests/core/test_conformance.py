"""Run the conformance suite over every registered component that offers an example config.

A plugin installed by entry point is covered here without a test of its own.
"""

import attrs
import pytest

from blastfsi.core import testing
from blastfsi.core.config import from_mapping
from blastfsi.core.registry import get_registry
from blastfsi.core.scene import TimeConfig

REG = get_registry()
TIME = TimeConfig(end=1e-6)


def _examples(kind):
    return [pytest.param(c, id=c.name) for c in REG.components(kind) if c.example is not None]


def _config(comp):
    cfg = comp.example()
    return cfg if not isinstance(cfg, dict) else from_mapping(comp.config, cfg, comp.name)


def _elastic():
    comp = REG.get("material", "elastic")
    return REG.build("material", "elastic", _config(comp))


def _suite_params(suite, kind):
    return [pytest.param(comp, name, id=f"{comp.name}-{name}")
            for comp in [p.values[0] for p in _examples(kind)]
            for name in dir(suite) if name.startswith("test_")]


@pytest.mark.parametrize("comp, check", _suite_params(testing.MaterialConformance, "material"))
def test_materials(comp, check):
    suite = testing.MaterialConformance()
    suite.make = lambda: REG.build("material", comp.name, _config(comp))
    getattr(suite, check)()


@pytest.mark.parametrize("comp, check", _suite_params(testing.DamageConformance, "damage"))
def test_damage_models(comp, check):
    suite = testing.DamageConformance()
    suite.make = lambda: REG.build("damage", comp.name, _config(comp))
    getattr(suite, check)()


@pytest.mark.parametrize("comp, check", _suite_params(testing.SolidConformance, "solid"))
def test_solids(comp, check):
    suite = testing.SolidConformance()
    suite.make = lambda: REG.build("solid", comp.name, _config(comp), _elastic(), None, TIME)
    getattr(suite, check)()


@pytest.mark.parametrize("comp, check",
                         _suite_params(testing.BackgroundConformance, "background"))
def test_backgrounds(comp, check):
    suite = testing.BackgroundConformance()
    suite.make = lambda: REG.build("background", comp.name, _config(comp), TIME)
    getattr(suite, check)()


@pytest.mark.parametrize("comp, check", _suite_params(testing.CouplingConformance, "coupling"))
def test_couplings(comp, check):
    backgrounds = _examples("background")
    solids = _examples("solid")
    if not backgrounds or not solids:
        pytest.skip("needs a registered background and solid with example configs")
    bg, so = backgrounds[0].values[0], next(p.values[0] for p in solids
                                            if p.values[0].name == "pd")
    suite = testing.CouplingConformance()
    suite.make = lambda: REG.build("coupling", comp.name, _config(comp), TIME)
    cfg = _config(bg)
    if hasattr(cfg, "regions"):  # the suite wants uniform gas at rest: drop the example's charge
        cfg = attrs.evolve(cfg, regions=())
    suite.make_background = lambda: REG.build("background", bg.name, cfg, TIME)
    damage = None
    if comp.name == "damaged_penalty":
        damage = REG.build("damage", "brittle", _config(REG.get("damage", "brittle")))

    def make_solid():
        solid = REG.build("solid", so.name, _config(so), _elastic(), damage, TIME)
        solid.block.name = "body"
        return solid

    suite.make_solid = make_solid
    getattr(suite, check)()
