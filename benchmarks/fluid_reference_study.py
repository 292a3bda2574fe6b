"""Verification of the reference solutions themselves (plugins/iga_fluid/exact.py).

Prints markdown tables for docs/verification/fluid.md:

1. the planar mode of the radial finite-volume solver (geometry = 0) against the exact Riemann
   solution of Sod at t = 0.2 (L¹ density error of cell averages, observed order);
2. self-convergence of the cylindrical reference for Toro's explosion at t = 0.25 (fine run
   restricted to the coarse cells by volume averaging);
3. the exact Riemann star states of Toro's five tests;
4. the reflected-shock pressure by two routes.

Run: ``python benchmarks/fluid_reference_study.py`` (about 15 s on 2 cores).
"""

from __future__ import annotations

import math
import time

import numpy as np

from blastfsi.plugins.iga_fluid.exact import (
    GasState,
    RiemannSolution,
    reflected_shock,
    riemann_star,
    solve_radial,
    step_initial_state,
    toro_cylindrical_explosion,
)

SOD = GasState(1.0, 0.0, 1.0), GasState(0.125, 0.0, 0.1)


def planar_table(ns=(100, 200, 400, 800, 1600)) -> str:
    exact = RiemannSolution.solve(*SOD, 1.4)
    rows, prev = [], None
    for n in ns:
        t0 = time.perf_counter()
        run = solve_radial(n, 1.0, 0.2, step_initial_state(0.5, *SOD), geometry=0)
        wall = time.perf_counter() - t0
        ref, _, _ = exact.cell_averages(run.edges, 0.2, 0.5)
        err = float(np.mean(np.abs(run.rho - ref)))
        rate = "" if prev is None else f"{math.log2(prev / err):.2f}"
        rows.append(f"| {n} | {err:.3e} | {rate} | {run.steps} | {wall:.2f} |")
        prev = err
    head = "| cells | L¹(ρ) vs exact | order | steps | wall [s] |\n|---|---|---|---|---|"
    return head + "\n" + "\n".join(rows)


def radial_table(ns=(375, 750, 1500, 3000, 6000)) -> str:
    rows, prev_run, prev_diff = [], None, None
    for n in ns:
        t0 = time.perf_counter()
        run = toro_cylindrical_explosion(n)
        wall = time.perf_counter() - t0
        if prev_run is None:
            rows.append(f"| {n} | | | {run.steps} | {wall:.2f} |")
        else:
            v = run.volumes()
            restricted = (run.rho * v).reshape(-1, 2).sum(1) / v.reshape(-1, 2).sum(1)
            diff = float(np.mean(np.abs(restricted - prev_run.rho)))
            rate = "" if prev_diff is None else f"{math.log2(prev_diff / diff):.2f}"
            rows.append(f"| {n} | {diff:.3e} | {rate} | {run.steps} | {wall:.2f} |")
            prev_diff = diff
        prev_run = run
    shock = prev_run.r[np.argmax(np.abs(np.diff(prev_run.p))) + 1]
    head = ("| cells on [0, 1.5] | mean abs(ρ_N − ρ_N/2) | order | steps | wall [s] |\n"
            "|---|---|---|---|---|")
    return head + "\n" + "\n".join(rows) + f"\n\nShock radius at t = 0.25 (6000 cells): {shock:.4f}"


def toro_table() -> str:
    tests = [((1.0, 0.0, 1.0), (0.125, 0.0, 0.1)), ((1.0, -2.0, 0.4), (1.0, 2.0, 0.4)),
             ((1.0, 0.0, 1000.0), (1.0, 0.0, 0.01)), ((1.0, 0.0, 0.01), (1.0, 0.0, 100.0)),
             ((5.99924, 19.5975, 460.894), (5.99242, -6.19633, 46.0950))]
    table_42 = [(0.30313, 0.92745), (0.00189, 0.0), (460.894, 19.5975), (46.0950, -6.19633),
                (1691.64, 8.68975)]
    rows = []
    for i, ((lt, rt), (p_ref, u_ref)) in enumerate(zip(tests, table_42)):
        s = riemann_star(GasState(*lt), GasState(*rt), 1.4)
        rows.append(f"| {i + 1} | {s.p:.6g} | {p_ref} | {s.u:.6g} | {u_ref} | "
                    f"{s.rho_left:.6g} | {s.rho_right:.6g} | {s.iterations} |")
    head = ("| Toro test | p* (ours) | p* (Table 4.2) | u* (ours) | u* (Table 4.2) | ρ*L | ρ*R | "
            "Newton its |\n|---|---|---|---|---|---|---|---|")
    return head + "\n" + "\n".join(rows)


def reflection_table(machs=(1.2, 1.5, 2.0, 3.0, 5.0, 10.0)) -> str:
    rows = []
    for m in machs:
        refl = reflected_shock(m)
        s2 = refl.incident.state2
        star = riemann_star(s2, GasState(s2.rho, -s2.u, s2.p), 1.4)
        rows.append(f"| {m} | {s2.p:.6g} | {refl.p5_over_p2:.10g} | {star.p / s2.p:.10g} | "
                    f"{refl.mach:.6g} | {refl.speed:.6g} |")
    head = ("| M_s | p2/p1 | p5/p2 (reflected-Mach relation) | p5/p2 (Riemann, mirror state) | "
            "M_R | reflected shock speed (c1 = sqrt(1.4)) |\n|---|---|---|---|---|---|")
    return head + "\n" + "\n".join(rows)


if __name__ == "__main__":
    print("### Exact Riemann solver: Toro's tests\n")
    print(toro_table())
    print("\n### Planar mode of the reference finite-volume solver vs exact (Sod, t = 0.2)\n")
    print(planar_table())
    print("\n### Cylindrical reference for Toro's explosion: self-convergence (t = 0.25)\n")
    print(radial_table())
    print("\n### Normal shock reflection from a rigid wall (γ = 1.4, gas 1: ρ = 1, p = 1)\n")
    print(reflection_table())
