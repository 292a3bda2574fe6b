"""Cost of the bound-preserving limiter per step of the IGA fluid (docs/benchmarks/fluid.md).

    python benchmarks/fluid_limiter_cost.py [--elements 40] [--steps 10]

Toro's cylindrical explosion (benchmarks/fluid_problems.py) with the limiter off and on, the
same steps (fixed Δt from the first CFL estimate), 1 numba thread; prints a markdown table of the
best of three process-CPU times per step and the limiter's share, and whether the runs agree
bit for bit (the limiter is inactive in this problem at these steps).
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import fluid_problems as fp  # noqa: E402

from blastfsi.core.integrator import GeneralizedAlpha  # noqa: E402
from blastfsi.core.simulation import build_background
from blastfsi.core.system import UncoupledSystem  # noqa: E402
from blastfsi.plugins.iga_fluid.config import Stabilization  # noqa: E402

LEVELS = GeneralizedAlpha().levels   # the step levels of the scene defaults (ρ∞ = 0.5, 3 passes)


def cpu_per_step(n: int, steps: int, limiter: bool, degree: int) -> tuple[float, np.ndarray]:
    best, y = np.inf, None
    for _ in range(3):
        fluid = build_background("iga_fluid", fp.explosion_config(n, degree=degree,
                                             stabilization=Stabilization(limiter=limiter)), LEVELS)
        system = UncoupledSystem(LEVELS, background=fluid)
        integ = GeneralizedAlpha(rho_inf=0.5, passes=3)
        dt = fluid.stable_dt().dt
        integ.step(system, 0.0, dt)                 # compile, warm caches
        t0 = time.process_time()
        for k in range(steps):
            integ.step(system, (k + 1) * dt, dt)
        best = min(best, (time.process_time() - t0) / steps)
        y = fluid.block.q[0].copy()
    return best, y


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--elements", type=int, default=40)
    ap.add_argument("--steps", type=int, default=10)
    args = ap.parse_args()
    print(f"explosion, quarter, {args.elements}² elements; {platform.machine()}, load average "
          f"{os.getloadavg()[0]:.1f} at start (shared machine: CPU times, not wall)")
    print()
    print("| degree | CPU per step, limiter off [ms] | on [ms] | extra | bitwise equal |")
    print("|---|---|---|---|---|")
    for degree in (1, 2, 3):
        off, y_off = cpu_per_step(args.elements, args.steps, False, degree)
        on, y_on = cpu_per_step(args.elements, args.steps, True, degree)
        print(f"| {degree} | {1e3 * off:.1f} | {1e3 * on:.1f} | {100 * (on / off - 1):+.0f} % | "
              f"{np.array_equal(y_off, y_on)} |", flush=True)


if __name__ == "__main__":
    main()
