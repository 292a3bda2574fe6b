"""A fluid-only blast in a closed box, composed in Python, written to a run directory.

Run: ``python docs/examples/fluid_blast.py [RUN_DIR]``; prints the pressure history at the wall
and the drift of total mass and energy (a closed box conserves both).
"""

import sys

from blastfsi.core.outputs import read_series
from blastfsi.core.scene import ComponentSpec, OutputConfig, ProbeSpec, Scene, TimeConfig
from blastfsi.core.simulation import Simulation
from blastfsi.plugins.iga_fluid.config import Boundaries, GasState, IGAFluidConfig, Region

fluid = IGAFluidConfig(
    lower=(0.0, 0.0), upper=(1.0, 1.0), elements=(16, 16),
    ambient=GasState(p=101325.0, T=288.15),
    regions=(Region(shape="disc", center=(0.5, 0.5), radius=0.15, p=5 * 101325.0, T=600.0),),
    boundaries=Boundaries(left="slip", right="slip", bottom="slip", top="slip"))
scene = Scene(name="fluid_blast", background=ComponentSpec("iga_fluid", fluid),
              time=TimeConfig(end=1.2e-3, safety=1.0),
              output=OutputConfig(probes=(ProbeSpec("p_wall", "p", (1.0, 0.5)),),
                                  fields_at=(6e-4,)))


def main(run_dir="runs/fluid_blast"):
    sim = Simulation(scene, run_dir=run_dir).run()
    series = read_series(sim.run_dir)
    mass, energy = series["fluid_mass"], series["fluid_energy"]
    print(f"{sim.step_index} steps; peak wall pressure {series['p_wall'].max():.4g} Pa")
    print(f"mass drift {abs(mass[-1] / mass[0] - 1):.2e}, energy drift "
          f"{abs(energy[-1] / energy[0] - 1):.2e}")
    return series


if __name__ == "__main__":
    main(*sys.argv[1:])
