"""Per-step momentum budget of a blast in a closed box, fluid alone or with a free plate.

The scene of ``tests/coupling/test_momentum_budget.py`` (a 20-bar, 1000 K charge in an 80 × 40 mm
box with slip walls, 32 × 16 quadratic elements; the plate 6 × 10 mm of steel-like PD, h = 1 mm),
run for ``--steps`` steps of ``--dt``. Prints one markdown row per run: the largest per-step
x-momentum imbalance (change of the total less the boundary impulse) relative to the gross
momentum Σ|ρu| dV + Σ m|v| over the first 10 steps and over the rest, the corrector remainder
and quadrature defect it splits into, the largest left-wall force and the wall time.

Run: ``python benchmarks/momentum_budget.py --passes 3 4 6 10 [--coupling penalty] [--dt 2e-8]
[--steps 600] [--quadrature 4]`` (docs/verification/coupling.md §5); ``--overhead`` times the
fluid's budget bookkeeping against one residual evaluation on 128 × 128 elements instead;
``--piston`` runs the strong coupling's free piston (``benchmarks/free_piston.py``) with the
fluid's conservative and quasi-linear inertia, and the budget per step after the first 10 %.
"""

from __future__ import annotations

import argparse
import time

import attrs
import numpy as np

from blastfsi.core.integrator import GeneralizedAlpha
from blastfsi.core.simulation import Simulation, build_background
from blastfsi.tools.scenes import blast_plate_scene

LEVELS = GeneralizedAlpha().levels   # the step levels of the scene defaults (ρ∞ = 0.5, 3 passes)


def scene(passes: int, dt: float, steps: int, coupling: str | None, quadrature: int | None):
    return blast_plate_scene(coupling and {"type": coupling}, dt=dt, steps=steps, passes=passes,
                             fluid_extra={"quadrature": quadrature} if quadrature else None)


def run(passes, dt, steps, coupling=None, quadrature=None) -> dict:
    sim = Simulation(scene(passes, dt, steps, coupling, quadrature), write=False)
    rows = []
    start = time.perf_counter()
    while not sim.done():
        sim.advance()
        rows.append(sim.system.integrals())
    wall = time.perf_counter() - start
    scale = np.array([r["budget_momentum_scale"] for r in rows])
    imb = np.abs([r["budget_momentum_x_step_imbalance"] for r in rows]) / scale
    corr = np.abs([r["budget_momentum_x_step_corrector"] for r in rows]) / scale
    defect = np.abs([r["budget_momentum_x_step_corrector"] - r["budget_momentum_x_step_imbalance"]
                     for r in rows]) / scale
    return {"imb_start": imb[:10].max(), "imb_rest": imb[10:].max(),
            "corr_rest": corr[10:].max(), "defect_rest": defect[10:].max(),
            "left_force": max(r["fluid_left_force_x"] for r in rows), "wall": wall}


def overhead(repeats: int = 20) -> None:
    from blastfsi.plugins.iga_fluid.config import Boundaries, GasState, IGAFluidConfig, Region

    fluid = build_background("iga_fluid", IGAFluidConfig(
        lower=(0, 0), upper=(1, 1), elements=(128, 128), ambient=GasState(p=1e5, T=300.0),
        regions=(Region(shape="disc", center=(0.5, 0.5), radius=0.2, p=1e6, T=1000.0),),
        boundaries=Boundaries(left="slip", right="slip", bottom="slip", top="slip")), LEVELS)
    fluid.block.qa[0][...] = fluid.block.q[0]
    fluid.residual_into(0.0, 1e-7)
    start = time.perf_counter()
    for _ in range(repeats):
        fluid.residual_into(0.0, 1e-7)
    full = (time.perf_counter() - start) / repeats
    sides, res = fluid._sides, fluid.block.residual
    start = time.perf_counter()
    for _ in range(repeats):
        sides.begin(fluid.block.qa[0], fluid.block.q[0], 1e-7)
        sides.finish(res.sum(axis=0), np.zeros(4))
        sides.add_reaction(res)
    book = (time.perf_counter() - start) / repeats
    print(f"residual_into {full * 1e3:.1f} ms, budget bookkeeping {book * 1e3:.2f} ms "
          f"({book / full:.1%})")


def piston() -> None:
    import free_piston

    print("| level | inertia | passes | end speed [m/s] | max error [m/s] | "
          "budget per step after 10 % |\n|---|---|---|---|---|---|")
    for level, inertia, passes in ((0, "conservative", 3), (0, "quasi_linear", 3),
                                   (0, "conservative", 6), (1, "conservative", 3),
                                   (1, "quasi_linear", 3)):
        s = free_piston.scene("strong", level)
        bg = attrs.evolve(s.background, config=attrs.evolve(s.background.config,
                                                            inertia=inertia))
        s = attrs.evolve(s, background=bg, time=attrs.evolve(s.time, passes=passes))
        sim = Simulation(s, write=False)
        times, speeds, imb = [0.0], [0.0], []
        while not sim.done():
            sim.advance()
            slab, row = sim.solids["slab"], sim.system.integrals()
            times.append(sim.t)
            speeds.append(float(slab.masses @ slab.block.q[1][:, 0] / slab.masses.sum()))
            imb.append(abs(row["budget_momentum_x_step_imbalance"]) / row["budget_momentum_scale"])
        error = np.abs(np.array(speeds) - free_piston.reference(np.array(times))).max()
        print(f"| {level} | {inertia} | {passes} | {speeds[-1]:.4f} | {error:.4f} | "
              f"{max(imb[len(imb) // 10:]):.2e} |", flush=True)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--passes", type=int, nargs="+", default=[3])
    ap.add_argument("--dt", type=float, default=2e-8)
    ap.add_argument("--steps", type=int, default=600)
    ap.add_argument("--coupling", default=None)
    ap.add_argument("--quadrature", type=int, default=None)
    ap.add_argument("--overhead", action="store_true")
    ap.add_argument("--piston", action="store_true")
    args = ap.parse_args()
    if args.overhead:
        return overhead()
    if args.piston:
        return piston()
    print("| coupling | passes | Δt [s] | steps | quadrature | step imbalance, steps 1–10 | "
          "after | corrector after | defect after | max left-wall force [N/m] | wall [s] |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for passes in args.passes:
        r = run(passes, args.dt, args.steps, args.coupling, args.quadrature)
        print(f"| {args.coupling or 'fluid alone'} | {passes} | {args.dt:g} | {args.steps} | "
              f"{args.quadrature or 'p+1'} | {r['imb_start']:.2e} | {r['imb_rest']:.2e} | "
              f"{r['corr_rest']:.2e} | {r['defect_rest']:.2e} | {r['left_force']:.0f} | "
              f"{r['wall']:.0f} |", flush=True)


if __name__ == "__main__":
    main()
