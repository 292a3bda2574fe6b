"""The bound-preserving limiter with a penalty coupling's sources (docs/verification/fluid.md §5).

The energy-exchange set-up (tests/coupling/test_energy_exchange.py: a steel plate at 40 m/s
through still air, implicit drag, 100 steps of 50 ns, 3 passes), limiter off and on, for the
conservative and the kinetic exchange: the gas's energy change, the drag's work on the plate, the
budget's imbalance, the range of T over the run and the steps in which the limiter acted::

    python benchmarks/fluid_limiter_sources.py [--steps 100] [--passes 3]
"""

from __future__ import annotations

import argparse
import platform

import attrs
import numpy as np

from blastfsi.core.simulation import Simulation
from blastfsi.tools.scenes import plate_scene


def run(exchange: str, limiter: bool, steps: int, passes: int, explicit: bool = False) -> dict:
    coupling = {"type": "penalty", "energy_exchange": exchange}
    if explicit:
        coupling["implicit_drag"] = False
    scene = plate_scene(coupling, velocity=(40.0, 0.0), end=steps * 5e-8,
                        fluid_extra={"stabilization": {"limiter": limiter}})
    scene = attrs.evolve(scene, time=attrs.evolve(scene.time, passes=passes))
    sim = Simulation(scene, write=False)
    fluid = sim.background
    start = sim.series_row()["fluid_energy"]
    t_min, t_max, limited = np.inf, -np.inf, 0
    while not sim.done():
        if hasattr(fluid, "limited_points"):
            fluid.limited_points = 0      # a running maximum: per step here
        sim.advance()
        temp = fluid.block.q[0][:, 3]
        t_min, t_max = min(t_min, temp.min()), max(t_max, temp.max())
        limited += getattr(fluid, "limited_points", 0) > 0
    row = sim.series_row()
    return {"dE": row["fluid_energy"] - start, "work": row["plate_fsi_work"],
            "imbalance": row["budget_energy_imbalance"], "T": (t_min, t_max),
            "limited": limited}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=100)
    ap.add_argument("--passes", type=int, default=3)
    args = ap.parse_args()
    print("| exchange | limiter | gas ΔE [J/m] | plate_fsi_work [J/m] | imbalance [J/m] | "
          "T min, max [K] | steps limited |")
    print("|---|---|---|---|---|---|---|")
    for exchange in ("conservative", "kinetic"):
        for limiter in (False, True):
            r = run(exchange, limiter, args.steps, args.passes)
            print(f"| {exchange} | {'on' if limiter else 'off'} | {r['dE']:.4g} | "
                  f"{r['work']:.4g} | {r['imbalance']:.4g} | {r['T'][0]:.4g}, {r['T'][1]:.4g} "
                  f"| {r['limited']} |", flush=True)
    print(f"\n(`python benchmarks/fluid_limiter_sources.py --steps {args.steps} --passes "
          f"{args.passes}`, {platform.processor() or platform.machine()}, one numba thread)")


if __name__ == "__main__":
    main()
