"""Throughput of the IGA fluid's hot loop: control-point updates per second per corrector pass.

    python benchmarks/fluid_residual.py [--elements 80] [--repeat 20] [--threads 1 2]
    NUMBA_NUM_THREADS=2 python benchmarks/fluid_residual.py --elements 40 --default-only
        # the medium chamber's fluid: the 2-thread speed-up of its residual, with CPU / wall
    NUMBA_NUM_THREADS=2 python benchmarks/fluid_residual.py --elements 40 --interleaved
        # the same, 1 and 2 threads in turn in one process (the ratio on a loaded machine)
    NUMBA_NUM_THREADS=2 python benchmarks/fluid_residual.py --accept
        # issue 17's row: --elements 40 --interleaved --repeat 30, against the goal of 1.7

Times are the best of ``--repeat`` calls, wall and (residual) process CPU time; the CPU time
of 2 threads adds both threads. A pass is one residual evaluation (``IGAFluid.residual_into``)
plus the integrator's node-wise 4×4 solve and update; the table reports both the residual
alone and a full generalized-α step (3 passes) divided by 3. The scene is the chamber blast
(a 500 MPa disc in a slip box), run for 20 steps first so that SUPG and DC work on real
gradients. Each option is timed on every thread count of ``--threads`` (numba threads of the
residual kernel). Prints a markdown table.
"""

from __future__ import annotations

import os

# one BLAS thread before numpy loads (threaded OpenBLAS on small vectors: docs/benchmarks/fluid.md)
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse
import platform
import time

import numba
import numpy as np

from blastfsi.core.integrator import GeneralizedAlpha
from blastfsi.core.simulation import build_background
from blastfsi.core.system import UncoupledSystem
from blastfsi.plugins.iga_fluid.config import (
    Boundaries,
    GasState,
    IGAFluidConfig,
    Region,
    Stabilization,
)

LEVELS = GeneralizedAlpha().levels   # the step levels of the scene defaults (ρ∞ = 0.5, 3 passes)


def scene(n: int, degree: int, tau: str, dc: str) -> IGAFluidConfig:
    return IGAFluidConfig(
        lower=(0.0, 0.0), upper=(0.2, 0.2), elements=(n, n), degree=degree,
        ambient=GasState(p=101325.0, T=288.15),
        regions=(Region(shape="disc", center=(0.05, 0.1), radius=0.01, p=5e8, T=3000.0),),
        boundaries=Boundaries("slip", "slip", "slip", "slip"),
        stabilization=Stabilization(tau=tau, dc=dc))


def measure(n: int, degree: int, tau: str, dc: str, repeat: int) -> dict:
    f = build_background("iga_fluid", scene(n, degree, tau, dc), LEVELS)
    system = UncoupledSystem(LEVELS, background=f)
    integ = GeneralizedAlpha(rho_inf=0.5, passes=3)
    t = 0.0
    for _ in range(20):                                  # warm-up (compilation) + real gradients
        dt = f.stable_dt().dt
        integ.step(system, t, dt)
        t += dt
    dt = f.stable_dt().dt
    best_r = best_cpu = np.inf
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        f.residual_into(t, dt)
        best_r = min(best_r, time.perf_counter() - t0)
        best_cpu = min(best_cpu, time.process_time() - c0)
    best_s = np.inf
    for _ in range(max(repeat // 3, 3)):
        t0 = time.perf_counter()
        integ.step(system, t, dt)
        best_s = min(best_s, time.perf_counter() - t0)
        t += dt
    return {"n_ctrl": f.n_ctrl, "residual_s": best_r, "residual_cpu_s": best_cpu,
            "pass_s": best_s / 3.0}


@numba.njit(parallel=True, cache=True)
def _ceiling_loop(x, out):
    """Independent arithmetic per entry, no shared writes: what 2 threads can give here."""
    for i in numba.prange(x.shape[0]):
        v = x[i]
        for _ in range(200):
            v = v * 0.999 + 1e-3 / (1.0 + v * v)
        out[i] = v


def interleaved(n: int, repeat: int) -> dict:
    """The default residual on 1 and 2 threads in turn, ``repeat`` rounds in one process: best
    wall and CPU time of each, and whether the two thread counts give the same bits."""
    f = build_background("iga_fluid", scene(n, 2, "direct", "yzb"), LEVELS)
    system = UncoupledSystem(LEVELS, background=f)
    integ = GeneralizedAlpha(rho_inf=0.5, passes=3)
    t = 0.0
    for threads in (2, 1):                               # compile, then real gradients
        numba.set_num_threads(threads)
        for _ in range(10):
            dt = f.stable_dt().dt
            integ.step(system, t, dt)
            t += dt
    dt = f.stable_dt().dt
    best = {1: [np.inf, np.inf], 2: [np.inf, np.inf]}
    outputs = {}
    for _ in range(repeat):
        for threads in (1, 2):
            numba.set_num_threads(threads)
            t0, c0 = time.perf_counter(), time.process_time()
            f.residual_into(t, dt)
            wall, cpu = time.perf_counter() - t0, time.process_time() - c0
            best[threads] = [min(best[threads][0], wall), min(best[threads][1], cpu)]
            outputs[threads] = (f.block.residual.copy(), f._mass.copy(), f.nu_q.copy())
    same = all(np.array_equal(a, b) for a, b in zip(outputs[1], outputs[2]))
    x, y = np.linspace(0.0, 1.0, 14_400), np.empty(14_400)   # one entry per quadrature point
    ceiling = {1: np.inf, 2: np.inf}
    for _ in range(repeat):
        for threads in (1, 2):
            numba.set_num_threads(threads)
            t0 = time.perf_counter()
            _ceiling_loop(x, y)
            ceiling[threads] = min(ceiling[threads], time.perf_counter() - t0)
    return {"n_ctrl": f.n_ctrl, "best": best, "bitwise": same,
            "ceiling": ceiling[1] / ceiling[2]}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--elements", type=int, default=80)
    ap.add_argument("--repeat", type=int, default=20)
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--default-only", action="store_true",
                    help="only the default options (p = 2, direct τ, YZβ), and the speed-up")
    ap.add_argument("--interleaved", action="store_true",
                    help="the default residual on 1 and 2 threads in turn in one process "
                         "(needs NUMBA_NUM_THREADS >= 2): the ratio under load")
    ap.add_argument("--accept", action="store_true",
                    help="issue 17's acceptance row: --elements 40 --interleaved --repeat 30")
    args = ap.parse_args()
    if args.accept:
        args.elements, args.interleaved, args.repeat = 40, True, 30
    n = args.elements
    if args.interleaved:
        load0 = os.getloadavg()[0]
        r = interleaved(n, args.repeat)
        (w1, c1), (w2, c2) = r["best"][1], r["best"][2]
        print(f"{n}×{n}, {r['n_ctrl']} control points, best of {args.repeat} interleaved "
              f"rounds: 1 thread {1e3 * w1:.2f} ms wall ({1e3 * c1:.2f} ms CPU), 2 threads "
              f"{1e3 * w2:.2f} ms wall ({1e3 * c2:.2f} ms CPU); 2 threads / 1 thread "
              f"{w1 / w2:.2f}; CPU / wall {c1 / w1:.2f} and {c2 / w2:.2f}; the same bits: "
              f"{r['bitwise']}; load average {load0:.1f} → {os.getloadavg()[0]:.1f}")
        print(f"the machine's own 2 threads / 1 on an independent arithmetic loop (the "
              f"ceiling, same rounds): {r['ceiling']:.2f}")
        if args.accept:
            print(f"goal 2 threads / 1 thread >= 1.7 on the medium chamber's 40×40: "
                  f"{'met' if w1 / w2 >= 1.7 else 'not met'} ({w1 / w2:.2f})")
        return
    print(f"machine: {platform.processor() or platform.machine()}, Python "
          f"{platform.python_version()}, numba {numba.__version__}, load average "
          f"{os.getloadavg()[0]:.1f} at start")
    print()
    print("| grid | p | τ | DC | threads | control points | residual [ms] | residual CPU [ms] "
          "| pass [ms] | updates/s per pass (residual only) | updates/s per pass (full pass) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    cases = [(2, "direct", "yzb"), (2, "scalar", "yzb"), (2, "none", "none"),
             (1, "direct", "yzb"), (3, "direct", "yzb")]
    walls = {}
    for degree, tau, dc in cases[:1] if args.default_only else cases:
        for threads in args.threads:
            numba.set_num_threads(threads)
            r = measure(n, degree, tau, dc, args.repeat)
            walls[threads] = r["residual_s"], r["residual_cpu_s"]
            print(f"| {n}×{n} | {degree} | {tau} | {dc} | {threads} | {r['n_ctrl']} | "
                  f"{1e3 * r['residual_s']:.1f} | {1e3 * r['residual_cpu_s']:.1f} | "
                  f"{1e3 * r['pass_s']:.1f} | "
                  f"{r['n_ctrl'] / r['residual_s']:.3g} | {r['n_ctrl'] / r['pass_s']:.3g} |",
                  flush=True)
    if args.default_only and 1 in walls and 2 in walls:
        # CPU / wall near the thread count: the threads had their cores; far below: starved
        print(f"\n2 threads / 1 thread (residual wall): {walls[1][0] / walls[2][0]:.2f}; "
              f"CPU / wall {walls[1][1] / walls[1][0]:.2f} (1 thread), "
              f"{walls[2][1] / walls[2][0]:.2f} (2 threads); load average "
              f"{os.getloadavg()[0]:.1f} at the end")


if __name__ == "__main__":
    main()
