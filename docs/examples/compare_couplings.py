"""Compose a coupled scene in Python (no TOML) and compare couplings on it.

A steel plate launched at 5 m/s through still air in a closed 40 mm box, run under the strong,
penalty and damaged-penalty couplings; prints the plate's final speed and the impulse the air
took from it. Run: ``python docs/examples/compare_couplings.py``.
"""

import attrs

from blastfsi.core.scene import BodySpec, ComponentSpec, OutputConfig, Scene, TimeConfig
from blastfsi.core.simulation import Simulation
from blastfsi.coupling.config import DamagedPenaltyConfig, PenaltyConfig, StrongConfig
from blastfsi.plugins.geometry.config import GeometryConfig
from blastfsi.plugins.iga_fluid.config import Boundaries, IGAFluidConfig
from blastfsi.plugins.materials.config import DuctileConfig, J2Config
from blastfsi.plugins.pd_solid.config import PDSolidConfig

fluid = IGAFluidConfig(lower=(0.0, 0.0), upper=(0.04, 0.04), elements=(8, 8),
                       boundaries=Boundaries(left="slip", right="slip", bottom="slip", top="slip"))
plate = BodySpec(
    name="plate",
    solid=ComponentSpec("pd", PDSolidConfig(
        geometry=GeometryConfig(shape="rectangle", lower=(0.015, 0.015), upper=(0.025, 0.025),
                                spacing=1e-3),
        initial_velocity=(5.0, 0.0))),
    material=ComponentSpec("j2", J2Config(density=7850.0, youngs_modulus=200e9,
                                          poisson_ratio=0.3, yield_stress=400e6,
                                          hardening_modulus=1e9)),
    damage=ComponentSpec("ductile", DuctileConfig(eps_th=0.18, eps_cr=0.2)))
base = Scene(name="plate_in_air", background=ComponentSpec("iga_fluid", fluid), bodies=(plate,),
             coupling=ComponentSpec("penalty", PenaltyConfig(beta=1.0)),
             time=TimeConfig(end=1e-6, dt=5e-8), output=OutputConfig(fields=False))


def main():
    results = {}
    for name, config in [("strong", StrongConfig()), ("penalty", PenaltyConfig(beta=1.0)),
                         ("damaged_penalty", DamagedPenaltyConfig(beta=1.0))]:
        scene = attrs.evolve(base, coupling=ComponentSpec(name, config))
        sim = Simulation(scene, write=False).run()
        totals = sim.system.integrals()
        results[name] = (totals["plate_momentum_x"] / totals["plate_mass"],
                         totals["plate_fsi_impulse_x"])
        print(f"{name:16s} plate speed {results[name][0]:.6f} m/s, "
              f"impulse from the air {results[name][1]:.3e} N s/m")
    return results


if __name__ == "__main__":
    main()
