"""Builders for the RKPM tests (reached through fixtures: the suite imports in importlib mode)."""

import numpy as np
import pytest

from blastfsi.core.config import from_mapping
from blastfsi.core.integrator import GeneralizedAlpha
from blastfsi.plugins.materials.config import ElasticConfig
from blastfsi.plugins.materials.model import HypoelasticMaterial
from blastfsi.plugins.rkpm_solid.config import RKPMSolidConfig
from blastfsi.plugins.rkpm_solid.model import RKPMSolid

#: the step levels of the scene defaults' integrator (ρ∞ = 0.5, 3 passes)
LEVELS = GeneralizedAlpha().levels
# steel-like round numbers: E = 200 GPa, ν = 0.3, ρ = 7800 kg/m³
STEEL = (7800.0, 200e9, 0.3)


@pytest.fixture(scope="session")
def steel():
    return HypoelasticMaterial(ElasticConfig(*STEEL))


@pytest.fixture(scope="session")
def make_solid(steel):
    """make_solid(lower, upper, h, material=steel, levels=the scene defaults' integrator levels,
    **solid options) -> RKPMSolid."""

    def make(lower=(0.0, 0.0), upper=(1.0, 0.6), h=0.1, material=None, damage=None,
             levels=LEVELS, **opts):
        table = {"geometry": {"shape": "rectangle", "lower": list(lower), "upper": list(upper),
                              "spacing": h}, **opts}
        cfg = from_mapping(RKPMSolidConfig, table, "bodies[0].solid")
        return RKPMSolid(cfg, material or steel, damage, levels)

    return make


def linear_field(X):
    """A linear displacement g(X) = g0 + G X (small: |G| ~ 1e-3) and its gradient G."""
    G = np.array([[1e-3, 2e-3], [-1.5e-3, 5e-4]])
    g0 = np.array([1e-4, -2e-4])
    return g0 + X @ G.T, G


@pytest.fixture(scope="session")
def linfield():
    return linear_field
