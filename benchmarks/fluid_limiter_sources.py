"""The bound-preserving limiter with a penalty coupling's sources (docs/verification/fluid.md §5).

The energy-exchange set-up (tests/coupling/test_energy_exchange.py: a steel plate at 40 m/s
through still air, implicit drag, 100 steps of 50 ns, 3 passes), limiter off and on, for the
conservative and the kinetic exchange: the gas's energy change, the drag's work on the plate, the
budget's imbalance, the range of T over the run and the steps in which the limiter acted::

    python benchmarks/fluid_limiter_sources.py [--steps 100] [--passes 3]

``--trace-wall LEVEL`` instead runs the tight wall under penalty (benchmarks/free_piston.py
``--case wall --region-end face``, SUPG and capturing off in the plate) until it stops or
``--steps``, and prints, pass by pass over the last ``--last`` steps, the conservative state
(ρ, ρu1, ρu2, ρE) and p at the control point ``--point`` (else the one it stopped at, else
the one of least p), with the pass's change split into the fluid's part, ΔẎ = −A⁻¹ R_fluid (its
own residual: inertia, fluxes, stabilisation), and the coupling's (the drag and its
condensation: the rest), A the lumped left side with the drag; and the limiter's change at the
pass's start and at the accepted step (docs/verification/free_piston.md, "Tight wall under
penalty, session 7")::

    python benchmarks/fluid_limiter_sources.py --trace-wall 1 --steps 54 [--last 4] [--point 566]
"""

from __future__ import annotations

import argparse
import collections
import platform
import re

import attrs
import numpy as np

from blastfsi.core.errors import InstabilityError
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


def _conservative(fluid, y: np.ndarray) -> np.ndarray:
    """(ρ, ρu1, ρu2, ρE) of primitive states y (..., 4) = (p, u1, u2, T) of the ideal gas."""
    gas = fluid.gas
    rho = y[..., 0] / (gas.R * y[..., 3])
    kinetic = 0.5 * (y[..., 1] ** 2 + y[..., 2] ** 2)
    return np.stack([rho, rho * y[..., 1], rho * y[..., 2],
                     rho * (gas.cv * y[..., 3] + kinetic)], axis=-1)


def trace_wall(level: int, steps: int, last: int, point: int | None = None) -> None:
    """The tight wall's pass-by-pass record (the module docstring)."""
    import free_piston as fp  # benchmarks/, the script's own folder

    options = {"supg_in_bodies": "none", "capturing_in_bodies": "none"}
    sim = Simulation(fp.scene(fp.CASES["wall"], "penalty", level, 0.1, "face", options),
                     write=False)
    fluid, system, gamma = sim.background, sim.system, sim.integrator.levels.gamma
    rows, now = collections.deque(maxlen=4 * last), {}
    residual_into, solve, accept = (fluid.residual_into, system.solve_increments,
                                    fluid.accept_step)

    def residual(t, dt):                     # the limiter runs first, on the pass's start
        now["before_limit"] = fluid.block.q[0].copy()
        out = residual_into(t, dt)
        now["start"], now["r_fluid"] = fluid.block.q[0].copy(), fluid.block.residual.copy()
        return out

    def solved(tangents, dt, levels, deltas):
        done = solve(tangents, dt, levels, deltas)
        lhs = system._work["lhs"]          # the lumped left side with the drag, (n, 4, 4)
        fluid_part = np.linalg.solve(lhs, -now["r_fluid"][..., None])[..., 0]
        fluid_part[fluid.block.fixed] = 0.0
        y0 = now["start"]
        rows.append((sim.step_index + 1, now["before_limit"], y0,
                     y0 + gamma * dt * fluid_part,
                     y0 + gamma * dt * deltas[fluid.block.name]))
        return done

    def accepted(t_new, dt):
        before = fluid.block.q[0].copy()
        accept(t_new, dt)
        rows.append((sim.step_index + 1, before, fluid.block.q[0].copy()))

    fluid.residual_into, system.solve_increments, fluid.accept_step = residual, solved, accepted
    stopped_at = None
    try:
        while not sim.done() and sim.step_index < steps:
            sim.advance()
    except InstabilityError as err:
        print(f"stopped: {str(err).splitlines()[0]}")
        found = re.search(r"control point (\d+)", str(err))
        stopped_at = int(found.group(1)) if found else None
    if point is None:
        point = stopped_at if stopped_at is not None else int(np.argmin(fluid.block.q[0][:, 0]))
    x = fluid.control_points[point]
    print(f"level {level}, {sim.step_index} steps, t = {sim.t:.6g} s; control point {point} "
          f"near ({x[0]:.6g}, {x[1]:.6g}) m, a source point: {bool(fluid._lim['sourced'][point])}"
          "\n\n| step | pass | p at the start | U at the start (ρ, ρu1, ρu2, ρE) | limiter's ΔU "
          "at the start | fluid's ΔU | coupling's ΔU | p at the end |\n|" + "---|" * 8)
    fmt = " ".join
    passes = collections.Counter()
    for row in rows:
        step, *ys = row
        u = [_conservative(fluid, y[point]) for y in ys]
        if len(ys) == 2:       # the accepted step's limiting
            print(f"| {step} | accepted | {ys[0][point, 0]:.5g} | {fmt(f'{v:.4g}' for v in u[0])} "
                  f"| {fmt(f'{v:.3g}' for v in u[1] - u[0])} | | | {ys[1][point, 0]:.5g} |")
            continue
        passes[step] += 1
        print(f"| {step} | {passes[step]} | {ys[1][point, 0]:.5g} | "
              f"{fmt(f'{v:.4g}' for v in u[1])} | {fmt(f'{v:.3g}' for v in u[1] - u[0])} | "
              f"{fmt(f'{v:.3g}' for v in u[2] - u[1])} | {fmt(f'{v:.3g}' for v in u[3] - u[2])} "
              f"| {ys[3][point, 0]:.5g} |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=100)
    ap.add_argument("--passes", type=int, default=3)
    ap.add_argument("--trace-wall", type=int, default=None, metavar="LEVEL")
    ap.add_argument("--last", type=int, default=4, help="--trace-wall: steps shown")
    ap.add_argument("--point", type=int, default=None, help="--trace-wall: the control point")
    args = ap.parse_args()
    if args.trace_wall is not None:
        trace_wall(args.trace_wall, args.steps, args.last, args.point)
        return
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
