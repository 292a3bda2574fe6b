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

``--scenes`` instead runs the README demo (examples/chamber_detonation.toml) in the low-ambient
class of issue #15 (session 8): per case the steps run (to ``--steps``, or ``--long`` for the 1 Pa
and 1000 Pa demo), the least ρ, p, T at the control points over every accepted step, and the
budget's imbalances at the end (mass, momentum x, y, energy; with ``energy_exchange = "none"``
the energy's is the drag's work, made from nothing: the bar's ``bar_fsi_work`` beside it)::

    python benchmarks/fluid_limiter_sources.py --scenes [--steps 200] [--long 800] [--only 1 Pa]
"""

from __future__ import annotations

import argparse
import collections
import platform
import re
from pathlib import Path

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


#: (case, variants, overrides) of ``--scenes``: the ambient's p [Pa] (T 288.15 K) and the rest
AMBIENT = "background.ambient={{p={p},T=288.15}}"
#: the damaged penalty needs the bar's damage: ductile_block.toml's model
DAMAGED = ("coupling.type='damaged_penalty'",
           "bodies.bar.damage={type='ductile', eps_th=0.18, eps_cr=0.2}")
SCENES = [
    ("101325 Pa (the demo)", (), ()),
    ("1 Pa", (), (AMBIENT.format(p=1.0),)),
    ("100 Pa", (), (AMBIENT.format(p=100.0),)),
    ("1000 Pa", (), (AMBIENT.format(p=1000.0),)),
    ("1 Pa, β = 1e-4", (), (AMBIENT.format(p=1.0), "coupling.beta=1e-4")),
    ("1000 Pa, β = 1e-4", (), (AMBIENT.format(p=1000.0), "coupling.beta=1e-4")),
    ("1 Pa, damaged penalty", (), (AMBIENT.format(p=1.0), *DAMAGED)),
    ("1000 Pa, damaged penalty", (), (AMBIENT.format(p=1000.0), *DAMAGED)),
    ("1 Pa, bar at x 0.16-0.19", (), (AMBIENT.format(p=1.0), "bodies.bar.solid.geometry="
                                      "{shape='rectangle', lower=[0.16, 0.085], upper=[0.19, "
                                      "0.115], spacing=0.002}")),
    ("1000 Pa, bar at x 0.16-0.19", (), (AMBIENT.format(p=1000.0), "bodies.bar.solid.geometry="
                                         "{shape='rectangle', lower=[0.16, 0.085], upper=[0.19,"
                                         " 0.115], spacing=0.002}")),
    ("1 Pa, RKPM bar", (), (AMBIENT.format(p=1.0), "bodies.bar.solid.type='rkpm'")),
    ("1000 Pa, RKPM bar", (), (AMBIENT.format(p=1000.0), "bodies.bar.solid.type='rkpm'")),
    ("1 Pa, medium", ("medium",), (AMBIENT.format(p=1.0),)),
    ("1000 Pa, medium", ("medium",), (AMBIENT.format(p=1000.0),)),
    ("5e9 Pa / 30 000 K charge", (), ("background.regions=[{shape='disc', center=[0.05, 0.10],"
                                      " radius=0.01, p=5.0e9, T=30000.0}]",)),
    ("5e9 Pa / 30 000 K charge, Δt = 50 ns", (), ("background.regions=[{shape='disc', "
                                                   "center=[0.05, 0.10], radius=0.01, p=5.0e9, "
                                                   "T=30000.0}]", "time.dt=5e-8")),
]
#: the cases ``--long`` runs further (the 1 Pa and 1000 Pa demo)
LONG = ("1 Pa", "1000 Pa")


def scene_row(variants, overrides, steps: int) -> dict:
    """One ``--scenes`` case: steps run, least ρ, p, T over the accepted steps, the budget's
    imbalances and the bar's drag work at the end, or the stop's message."""
    from blastfsi.core.scene import Scene

    path = Path(__file__).resolve().parents[1] / "examples" / "chamber_detonation.toml"
    scene = Scene.from_toml(path, overrides=(*overrides, f"time.max_steps={steps}"),
                            variants=variants)
    sim = Simulation(scene, write=False)
    fluid, gas = sim.background, sim.background.gas
    least, stop = np.full(3, np.inf), ""
    try:
        while not sim.done():
            sim.advance()
            y = fluid.block.q[0]
            least = np.minimum(least, [np.min(y[:, 0] / (gas.R * y[:, 3])), y[:, 0].min(),
                                       y[:, 3].min()])
    except InstabilityError as err:
        stop = str(err).splitlines()[0]
    row = sim.series_row()
    return {"steps": sim.step_index, "t": sim.t, "least": least, "stop": stop,
            "imbalance": [row[f"budget_{q}_imbalance"]
                          for q in ("mass", "momentum_x", "momentum_y", "energy")],
            "work": row["bar_fsi_work"]}


def scenes(steps: int, long: int, only: list[str]) -> None:
    """The ``--scenes`` table (the module docstring)."""
    print("| case | steps | t [µs] | least ρ [kg/m³], p [Pa], T [K] | budget imbalance: mass "
          "[kg/m], momentum x, y [N s/m], energy [J/m] | bar_fsi_work [J/m] |\n|"
          + "---|" * 6, flush=True)
    for case, variants, overrides in SCENES:
        if only and case not in only:
            continue
        r = scene_row(variants, overrides, long if case in LONG else steps)
        stopped = f" (stopped: {r['stop']})" if r["stop"] else ""
        print(f"| {case} | {r['steps']}{stopped} | {r['t'] * 1e6:.4g} | "
              f"{', '.join(f'{v:.3g}' for v in r['least'])} | "
              f"{', '.join(f'{v:.3g}' for v in r['imbalance'])} | {r['work']:.4g} |", flush=True)
    print(f"\n(`python benchmarks/fluid_limiter_sources.py --scenes --steps {steps} --long "
          f"{long}`, {platform.processor() or platform.machine()}, one numba thread)")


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
    ap.add_argument("--steps", type=int, default=None, help="100; --scenes: 200")
    ap.add_argument("--passes", type=int, default=3)
    ap.add_argument("--trace-wall", type=int, default=None, metavar="LEVEL")
    ap.add_argument("--last", type=int, default=4, help="--trace-wall: steps shown")
    ap.add_argument("--point", type=int, default=None, help="--trace-wall: the control point")
    ap.add_argument("--scenes", action="store_true", help="the low-ambient demo class")
    ap.add_argument("--long", type=int, default=800, help="--scenes: steps of the 1 and 1000 Pa")
    ap.add_argument("--only", action="append", default=[], help="--scenes: this case only")
    args = ap.parse_args()
    if args.scenes:
        scenes(args.steps or 200, args.long, args.only)
        return
    args.steps = args.steps or 100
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
