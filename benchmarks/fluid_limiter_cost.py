"""Cost of the bound-preserving limiter per step of the IGA fluid (docs/benchmarks/fluid.md).

    python benchmarks/fluid_limiter_cost.py [--elements 40] [--steps 10] [--sedov 20 40 80]
                                            [--no-explosion]

Toro's cylindrical explosion (benchmarks/fluid_problems.py) with the limiter off and on, the
same steps (fixed Δt from the first CFL estimate), 1 numba thread; prints a markdown table of the
best of three process-CPU times per step and the limiter's share, and whether the runs agree
bit for bit (the limiter is inactive in this problem at these steps: its cheap test passes).
Then the cylindrical Sedov blast (tests/plugins/iga_fluid/test_limiter.py), where the limiter
acts every step and the fluid cannot run without it: the CPU share of the limiter's calls (its
limiting of the passes' iterates and of the accepted step, and the accepted step's restoration
of the totals where a pass was limited).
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


def sedov_share(n: int, steps: int) -> tuple[float, float, int]:
    """(CPU per step [s], the limiter's share of it, most points changed in a pass) over the
    first ``steps`` steps of the Sedov blast at n² (after one step that compiles). The limiter's
    calls are ``_limit_iterate`` and ``_conserve`` (also called by ``accept_step``), timed at
    the outermost of them."""
    fluid = build_background("iga_fluid", fp.sedov_config(n, limiter=True), LEVELS)
    spent, depth = [0.0], [0]

    def timed(call):
        def run(dt):
            depth[0] += 1
            t0 = time.process_time()
            call(dt)
            if depth[0] == 1:
                spent[0] += time.process_time() - t0
            depth[0] -= 1
        return run

    fluid._limit_iterate = timed(fluid._limit_iterate)
    fluid._conserve = timed(fluid._conserve)
    system = UncoupledSystem(LEVELS, background=fluid)
    integ = GeneralizedAlpha(rho_inf=0.5, passes=3)
    t = 0.0
    for k in range(steps + 1):
        if k == 1:
            spent[0] = 0.0
            t0 = time.process_time()
        dt = fluid.stable_dt().dt
        integ.step(system, t, dt)
        t += dt
    total = time.process_time() - t0
    return total / steps, spent[0] / total, fluid.limited_points


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--elements", type=int, default=40)
    ap.add_argument("--steps", type=int, default=10)
    ap.add_argument("--sedov", type=int, nargs="+", default=[20, 40],
                    help="Sedov resolutions of the second table")
    ap.add_argument("--no-explosion", action="store_true", help="the Sedov table only")
    args = ap.parse_args()
    print(f"explosion, quarter, {args.elements}² elements; {platform.machine()}, load average "
          f"{os.getloadavg()[0]:.1f} at start (shared machine: CPU times, not wall)")
    print()
    print("| degree | CPU per step, limiter off [ms] | on [ms] | extra | bitwise equal |")
    print("|---|---|---|---|---|")
    for degree in () if args.no_explosion else (1, 2, 3):
        off, y_off = cpu_per_step(args.elements, args.steps, False, degree)
        on, y_on = cpu_per_step(args.elements, args.steps, True, degree)
        print(f"| {degree} | {1e3 * off:.1f} | {1e3 * on:.1f} | {100 * (on / off - 1):+.0f} % | "
              f"{np.array_equal(y_off, y_on)} |", flush=True)
    print()
    print("| Sedov, limiter acting | CPU per step [ms] | limiter's share | extra = share / (1 − "
          "share) | most points changed |")
    print("|---|---|---|---|---|")
    for n in args.sedov:
        per, share, pts = sedov_share(n, args.steps)
        print(f"| {n}² | {1e3 * per:.1f} | {100 * share:.1f} % | {100 * share / (1 - share):.1f} % "
              f"| {pts} |", flush=True)
    print(f"\n(load average {os.getloadavg()[0]:.1f} at the end)")


if __name__ == "__main__":
    main()
