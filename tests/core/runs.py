"""Small runs shared by the run-side tests: an ODE system (fast, no numba) and a fluid box."""

from blastfsi.core.odes import FirstOrderODE
from blastfsi.core.scene import Scene


def oscillator():
    """A damped 2-unknown linear system (any small system would do)."""
    return FirstOrderODE([[0.0, -3.0], [3.0, -0.1]], [1.0, 0.5])


def fluid_box(**time) -> dict:
    """A 4×4-element closed air box with a hot disc: the smallest scene with a stable-dt
    estimate and probes."""
    return {"name": "box",
            "background": {"type": "iga_fluid", "upper": [0.04, 0.04], "elements": [4, 4],
                           "ambient": {"p": 1e5, "T": 300.0},
                           "regions": [{"shape": "disc", "center": [0.02, 0.02],
                                        "radius": 0.008, "p": 3e5, "T": 600.0}]},
            "time": {"end": 1e-4, "safety": 0.5, **time},
            "output": {"fields": False, "probes": [{"name": "p_mid", "field": "p",
                                                    "point": [0.02, 0.02]}]}}


def scene(data: dict, *overrides: str) -> Scene:
    return Scene.from_dict(data, overrides)


#: the smallest scene file: a 2×2-element air box, one step of 1e-7 s
BOX_TOML = """name = "box"
[background]
type = "iga_fluid"
upper = [0.01, 0.01]
elements = [2, 2]
[time]
end = 1e-7
dt = 1e-7
[output]
fields = false
"""
