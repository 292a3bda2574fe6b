"""Small coupled scenes built in Python, shared by the tests and the benchmarks: a steel-like
plate in an air box, and the blast-loaded free plate of the momentum budget (issue #5)."""

from __future__ import annotations

import attrs

from blastfsi.core.scene import Scene

STEEL = {"type": "elastic", "density": 7850.0, "youngs_modulus": 200e9, "poisson_ratio": 0.3}
SLIP = {"left": "slip", "right": "slip", "bottom": "slip", "top": "slip"}

#: the blast of the free-plate scene: a 20-bar, 1000 K charge in a closed 80 × 40 mm box on
#: 32 × 16 elements, centred 8 mm left of the plate (docs/verification/coupling.md §5)
BLAST_CHARGE = {"upper": [0.08, 0.04], "elements": [32, 16],
                "regions": [{"shape": "disc", "center": [0.012, 0.02], "radius": 0.004,
                             "p": 2e6, "T": 1000.0}]}


def plate_scene(coupling: dict, *, dt=5e-8, end=1e-6, elements=(8, 8), velocity=(0.0, 0.0),
                spacing=1e-3, lower=(0.015, 0.015), upper=(0.025, 0.025), damage=None,
                material=None, fluid_extra=None) -> Scene:
    """A PD plate (default 10 × 10 mm, steel-like) in a 40 × 40 mm slip-walled air box."""
    body = {"name": "plate",
            "solid": {"type": "pd", "geometry": {"shape": "rectangle", "lower": list(lower),
                                                 "upper": list(upper), "spacing": spacing},
                      "initial_velocity": list(velocity)},
            "material": dict(material or STEEL)}
    if damage is not None:
        body["damage"] = damage
    background = {"type": "iga_fluid", "lower": [0.0, 0.0], "upper": [0.04, 0.04],
                  "elements": list(elements), "boundaries": dict(SLIP)}
    background.update(fluid_extra or {})
    return Scene.from_dict({"name": "plate", "background": background, "bodies": [body],
                            "coupling": coupling, "time": {"end": end, "dt": dt}})


def blast_plate_scene(coupling: dict | None, *, dt: float, steps: int, passes: int = 3,
                      velocity=(0.0, 0.0), fluid_extra=None) -> Scene:
    """A free 6 × 10 mm plate beside :data:`BLAST_CHARGE`, ``steps`` steps of ``dt``;
    ``coupling`` None: the fluid alone (no plate). ``fluid_extra`` adds background keys."""
    scene = plate_scene(coupling or {"type": "penalty"}, dt=dt, end=steps * dt,
                        velocity=velocity, lower=(0.02, 0.015), upper=(0.026, 0.025),
                        fluid_extra={**BLAST_CHARGE, **(fluid_extra or {})})
    scene = attrs.evolve(scene, time=attrs.evolve(scene.time, passes=passes))
    return scene if coupling else attrs.evolve(scene, bodies=(), coupling=None)
