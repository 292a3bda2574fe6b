"""Every shipped scene file builds under each of its variants (the README's demo among them), and
the paper's time steps are where SCENES.md puts them."""

import tomllib
from pathlib import Path

import pytest

from blastfsi.core.scene import Scene
from blastfsi.core.simulation import build_parts

EXAMPLES = sorted((Path(__file__).resolve().parents[1] / "examples").glob("*.toml"))
#: mesh-level variants; every other variant is a coupling (or β) and combines with a level
LEVELS = ("medium", "fine")


def _variants(path: Path) -> list[str]:
    return list(tomllib.loads(path.read_text(encoding="utf-8")).get("variants", {}))


def _combinations():
    for path in EXAMPLES:
        names = _variants(path)
        yield path, ()
        for name in names:
            yield path, (name,)
        for level in (n for n in names if n in LEVELS):
            for other in (n for n in names if n not in LEVELS):
                yield path, (level, other)


def _builds(path: Path, variants) -> Scene:
    scene = Scene.from_toml(path, variants=list(variants))
    _, solids, system = build_parts(scene)
    assert system.blocks and min(system.stable_dt()).dt > 0
    assert len(solids) == len(scene.bodies)
    return scene


@pytest.mark.parametrize("path, variants", list(_combinations()),
                         ids=lambda v: v.stem if isinstance(v, Path) else "+".join(v) or "default")
def test_example_scene_builds_under_its_variants(path, variants):
    _builds(path, variants)


def _dt(stem: str, *variants: str) -> float:
    return Scene.from_toml(Path(EXAMPLES[0]).parent / f"{stem}.toml", variants=list(variants)
                           ).time.dt


# SCENES.md: the paper's strong step is 8× (chamber) or 4× (fracture examples) the penalty step
# at each level, and both halve with the spacing (chamber: 1, 0.5, 0.25 µs strong; fracture:
# 0.4, 0.3, 0.2 µs, i.e. in proportion to h = 2, 1.5, 1 mm).
@pytest.mark.parametrize("stem, ratio, spacings", [
    ("chamber_detonation", 8.0, (2e-3, 1e-3, 5e-4)),
    ("ductile_block", 4.0, (2e-3, 1.5e-3, 1e-3)),
    ("brittle_cylinder", 4.0, (2e-3, 1.5e-3, 1e-3)),
])
def test_paper_time_steps_scale_with_spacing_and_coupling(stem, ratio, spacings):
    penalty = [_dt(stem), _dt(stem, "medium"), _dt(stem, "fine")]
    strong = [_dt(stem, "strong"), _dt(stem, "medium", "strong_medium"),
              _dt(stem, "fine", "strong_fine")]
    for p, s, h in zip(penalty, strong, spacings):
        assert s == pytest.approx(ratio * p, rel=1e-12)
        assert p / h == pytest.approx(penalty[0] / spacings[0], rel=1e-12)
