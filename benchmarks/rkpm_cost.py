"""Cost of the RKPM solid: build time and time per explicit step (3 passes) by body size.

Run: ``python benchmarks/rkpm_cost.py``; the table goes into docs/verification/rkpm.md.
``NUMBA_NUM_THREADS=2 python benchmarks/rkpm_cost.py --threads [--nodes 400 80]``: the internal
force of one body (kinematics, material update, Piola stress, force) and its force gather alone
on 1 and 2 threads in turn in one process (best of ``--repeat``, wall and CPU), and whether the
two thread counts give the same bits; the table goes into docs/benchmarks/rkpm.md.
"""

from __future__ import annotations

import argparse
import os
import time

import numba
import numpy as np

from blastfsi.core.config import from_mapping
from blastfsi.core.integrator import GeneralizedAlpha
from blastfsi.core.system import UncoupledSystem
from blastfsi.plugins.materials.config import J2Config
from blastfsi.plugins.materials.model import J2Material
from blastfsi.plugins.rkpm_solid import kernels as K
from blastfsi.plugins.rkpm_solid.config import RKPMSolidConfig
from blastfsi.plugins.rkpm_solid.model import RKPMSolid

LEVELS = GeneralizedAlpha().levels   # the step levels of the scene defaults (ρ∞ = 0.5, 3 passes)

MAT = J2Material(J2Config(7800.0, 200e9, 0.3, yield_stress=300e6, hardening_modulus=2e9))


def body(nx: int, ny: int, unknowns: str = "nodal", integration: str = "scni") -> RKPMSolid:
    cfg = from_mapping(RKPMSolidConfig, {
        "geometry": {"shape": "rectangle", "lower": [0, 0], "upper": [nx * 1e-3, ny * 1e-3],
                     "spacing": 1e-3},
        "unknowns": unknowns, "integration": integration, "initial_velocity": [1.0, 0.0]})
    return RKPMSolid(cfg, MAT, None, LEVELS)


def threads_table(nx: int, ny: int, repeat: int) -> None:
    """1 and 2 threads in turn on one body: the internal force and the force gather alone."""
    s = body(nx, ny, unknowns="coefficients")
    system = UncoupledSystem(LEVELS, solids=[s])
    gi = GeneralizedAlpha(0.5, 3)
    dt = s.stable_dt().dt
    for k in range(5):                                  # compile; plastic flow at the impact
        gi.step(system, k * dt, dt)
    out = np.empty((s.n, 2))
    calls = {"internal force (one pass)": lambda: s.internal_force_into(5 * dt, dt, out),
             "force gather (force_into)": lambda: K.force_into(*s._by_node, s._grad, s.area,
                                                               s._piola, out)}
    load0 = os.getloadavg()[0]
    print(f"{s.n} nodes, {s.n_cells} cells, {len(s._g_nbr)} cell–node entries; best of "
          f"{repeat} interleaved rounds")
    print("| kernel | 1 thread [ms] | 2 threads [ms] | 2 threads / 1 | CPU / wall (1, 2) "
          "| same bits |")
    print("|---|---|---|---|---|---|")
    for label, call in calls.items():
        best = {1: [np.inf, np.inf], 2: [np.inf, np.inf]}
        got = {}
        for _ in range(repeat):
            for threads in (1, 2):
                numba.set_num_threads(threads)
                t0, c0 = time.perf_counter(), time.process_time()
                call()
                wall, cpu = time.perf_counter() - t0, time.process_time() - c0
                best[threads] = [min(best[threads][0], wall), min(best[threads][1], cpu)]
                got[threads] = out.copy()
        (w1, c1), (w2, c2) = best[1], best[2]
        print(f"| {label} | {1e3 * w1:.2f} | {1e3 * w2:.2f} | {w1 / w2:.2f} | "
              f"{c1 / w1:.2f}, {c2 / w2:.2f} | {np.array_equal(got[1], got[2])} |")
    print(f"\nload average {load0:.1f} → {os.getloadavg()[0]:.1f}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--threads", action="store_true", help="1 against 2 threads on one body")
    ap.add_argument("--nodes", type=int, nargs=2, default=(400, 80), metavar=("NX", "NY"))
    ap.add_argument("--repeat", type=int, default=20)
    args = ap.parse_args()
    if args.threads:
        threads_table(*args.nodes, args.repeat)
        return
    print("| nodes | unknowns | integration | build [s] | step [ms] | ms per 1000 nodes |")
    print("|---|---|---|---|---|---|")
    for nx, ny in ((50, 10), (100, 20), (200, 40)):
        for unk in ("nodal", "coefficients"):
            for integ in ("scni", "scni_subcells"):
                t0 = time.perf_counter()
                s = body(nx, ny, unk, integ)
                build = time.perf_counter() - t0
                system = UncoupledSystem(LEVELS, solids=[s])
                gi = GeneralizedAlpha(0.5, 3)
                dt = s.stable_dt().dt
                gi.step(system, 0.0, dt)
                steps = 10
                t0 = time.perf_counter()
                for k in range(steps):
                    gi.step(system, (k + 1) * dt, dt)
                step = (time.perf_counter() - t0) / steps
                print(f"| {s.n} | {unk} | {integ} | {build:.2f} | {step * 1e3:.1f} | "
                      f"{step * 1e6 / s.n:.2f} |")


if __name__ == "__main__":
    main()
