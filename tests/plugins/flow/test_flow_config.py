"""The flow config pieces shared by the IGA and FV backgrounds (plugins/flow/): one set of
classes, read the same way by both, with the same checks."""

import typing
from pathlib import Path

import pytest

from blastfsi.core.errors import SceneError
from blastfsi.core.scene import Scene
from blastfsi.plugins.flow import config as flow
from blastfsi.plugins.fv_fluid.config import FVFluidConfig
from blastfsi.plugins.iga_fluid.config import IGAFluidConfig

CHAMBER = Path(__file__).resolve().parents[3] / "examples" / "chamber_detonation.toml"
# a charge beyond the chamber's 0.2 m square (SCENES.md §1): it would paint nothing
OUTSIDE = ("background.regions=[{shape = 'disc', center = [0.5, 0.1], radius = 0.01, "
           "p = 5e8, T = 3000.0}]")


def test_both_backgrounds_read_their_states_regions_and_sides_into_the_shared_classes():
    for cls in (IGAFluidConfig, FVFluidConfig):
        hints = typing.get_type_hints(cls)
        assert hints["ambient"] is flow.GasState and hints["boundaries"] is flow.Boundaries
        assert hints["regions"] == tuple[flow.Region, ...]
        assert hints["inflow"] == hints["farfield"] == flow.GasState | None
    iga = Scene.from_toml(CHAMBER).background.config
    fv = Scene.from_toml(CHAMBER, variants=("fv",)).background.config
    assert type(iga.ambient) is type(fv.ambient) is flow.GasState
    assert type(iga.regions[0]) is type(fv.regions[0]) is flow.Region
    assert type(iga.boundaries) is type(fv.boundaries) is flow.Boundaries
    assert iga.regions == fv.regions and iga.boundaries == fv.boundaries


@pytest.mark.parametrize("variants", [(), ("fv",)])
def test_a_region_outside_the_domain_is_refused_by_either_background(variants):
    with pytest.raises(SceneError) as info:
        Scene.from_toml(CHAMBER, [OUTSIDE], variants=variants)
    assert info.value.path == "background.regions[0]" and "outside the domain" in str(info.value)
