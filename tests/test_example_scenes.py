"""Every shipped scene file is valid and builds (the README's demo among them)."""

from pathlib import Path

import pytest

from blastfsi.core.scene import Scene
from blastfsi.core.simulation import build_parts

EXAMPLES = sorted((Path(__file__).resolve().parents[1] / "examples").glob("*.toml"))


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.stem)
def test_example_scene_is_valid_and_builds(path):
    scene = Scene.from_toml(path)
    _, solids, system = build_parts(scene)
    assert system.blocks and min(system.stable_dt()).dt > 0
    assert len(solids) == len(scene.bodies)
