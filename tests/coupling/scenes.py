"""Small coupled scenes for the coupling tests (a steel-like plate in an air box)."""

from blastfsi.core.scene import Scene

STEEL = {"type": "elastic", "density": 7850.0, "youngs_modulus": 200e9, "poisson_ratio": 0.3}
SLIP = {"left": "slip", "right": "slip", "bottom": "slip", "top": "slip"}


def plate_scene(coupling: dict, *, dt=5e-8, end=1e-6, elements=(8, 8), velocity=(0.0, 0.0),
                spacing=1e-3, lower=(0.015, 0.015), upper=(0.025, 0.025), damage=None,
                material=None, fluid_extra=None):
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
