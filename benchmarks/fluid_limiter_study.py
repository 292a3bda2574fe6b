"""Verification of the bound-preserving limiter (docs/verification/fluid.md §5): the 1D strips
against the exact Riemann solver, the blast matrix, and the no-regression problems with the
limiter off and on.

    python benchmarks/fluid_limiter_study.py strips [--resolutions 50 100] [--only "1e5 at"]
    python benchmarks/fluid_limiter_study.py blast [--resolutions 20 40 80]
    python benchmarks/fluid_limiter_study.py regression
    python benchmarks/fluid_limiter_study.py sedov [--resolutions 20 40 80] [--safety 1]

Prints markdown tables (p = 2, CFL 0.5, 3 passes, κ = 0.1, 1 numba thread).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import fluid_problems as fp  # noqa: E402

from blastfsi.core.errors import InstabilityError  # noqa: E402
from blastfsi.core.integrator import NonFiniteIncrement  # noqa: E402
from blastfsi.plugins.iga_fluid.config import (  # noqa: E402
    Boundaries,
    GasState,
    IGAFluidConfig,
    Region,
    Stabilization,
)
from blastfsi.plugins.iga_fluid.exact import GasState as ExactState  # noqa: E402
from blastfsi.plugins.iga_fluid.exact import RiemannSolution  # noqa: E402
from blastfsi.plugins.iga_fluid.sedov import SedovSolution  # noqa: E402

#: (name, left (ρ, u, p), right, t_end): the issue's three strips
STRIPS = (
    ("pressure ratio 1e5 at equal ρ", (1.0, 0.0, 1.0), (1.0, 0.0, 1e-5), 0.15),
    ("temperature ratio 1e5, contact at rest", (1e-5, 0.0, 1.0), (1.0, 0.0, 1.0), 0.15),
    ("near-vacuum double rarefaction", (1.0, -2.0, 0.4), (1.0, 2.0, 0.4), 0.15),
)


def strip_config(nx: int, left, right, limiter: bool = True) -> IGAFluidConfig:
    """A Riemann problem at x = 0.5 on [0, 1] × [0, 2/nx] (nx × 2 elements), slip top and
    bottom, outflow ends; states (ρ, u, p) with T = p/ρ (R = 1)."""
    w = 2.0 / nx
    return IGAFluidConfig(
        lower=(0.0, 0.0), upper=(1.0, w), elements=(nx, 2), degree=2, gas=fp.GAS,
        ambient=GasState(p=right[2], T=right[2] / right[0], u=(right[1], 0.0)),
        regions=(Region(shape="rectangle", lower=(-1.0, -1.0), upper=(0.5, 2 * w), p=left[2],
                        T=left[2] / left[0], u=(left[1], 0.0)),),
        boundaries=Boundaries(left="outflow", right="outflow", bottom="slip", top="slip"),
        stabilization=Stabilization(limiter=limiter))


def strip(nx: int, left, right, t_end: float) -> dict:
    """Run one strip; L¹ of ρ and p over 4000 centre-line points, the smallest ρ, p, T at the
    control points and on that dense line."""
    try:
        out = fp.run(strip_config(nx, left, right), t_end)
    except (InstabilityError, NonFiniteIncrement) as err:
        return {"failed": str(err).split("\n")[0][:80]}
    x = (np.arange(4000) + 0.5) / 4000
    y, th = out.fluid.state_at(np.column_stack([x, np.full_like(x, 1.0 / nx)]))
    exact = RiemannSolution.solve(ExactState(*left), ExactState(*right), fp.GAMMA)
    rho_ex, _, p_ex = exact(x, t_end, 0.5)
    yc = out.fluid.block.q[0]
    rho_c = yc[:, 0] / yc[:, 3]                     # ρ = p/T (R = 1)
    return {"l1_rho": float(np.mean(np.abs(th[:, 0] - rho_ex))),
            "l1_p": float(np.mean(np.abs(y[:, 0] - p_ex))),
            "min_ctrl": (float(rho_c.min()), float(yc[:, 0].min()), float(yc[:, 3].min())),
            "min_dense": (float(th[:, 0].min()), float(y[:, 0].min()), float(y[:, 3].min())),
            "steps": out.steps, "cpu": out.cpu_s, "limited": out.fluid.limited_points}


def strips(resolutions, only: str = "") -> None:
    print("| problem | elements | L¹(ρ) | L¹(p) | min ρ, p, T control points | min ρ, p, T dense "
          "line | steps | most points changed in a pass | CPU [s] |")
    print("|---|---|---|---|---|---|---|---|---|")
    for name, left, right, t_end in STRIPS:
        if only not in name:
            continue
        for nx in resolutions:
            r = strip(nx, left, right, t_end)
            if "failed" in r:
                print(f"| {name} | {nx} | fails: {r['failed']} | | | | | | |", flush=True)
                continue
            mins = [", ".join(f"{v:.3g}" for v in r[k]) for k in ("min_ctrl", "min_dense")]
            print(f"| {name} | {nx} | {r['l1_rho']:.4g} | {r['l1_p']:.4g} | {mins[0]} | "
                  f"{mins[1]} | {r['steps']} | {r['limited']} | {r['cpu']:.1f} |", flush=True)


def blast(resolutions, ratios=(1e3, 1e4, 1e5, 1e6)) -> None:
    """fluid_problems.blast with pressure and temperature ratio both = ratio (equal density)."""
    print("| p = T ratio | " + " | ".join(f"{n}²" for n in resolutions) + " |")
    print("|---|" + "---|" * len(resolutions))
    for ratio in ratios:
        cells = []
        for n in resolutions:
            try:
                out = fp.blast(ratio, n, temperature_ratio=ratio,
                               stabilization=Stabilization(limiter=True))
                e = out.errors
                cells.append(f"ok to t = {e['t_end']:.3g}: min p {e['min_p']:.3g}, min T "
                             f"{e['min_T']:.3g}, {out.steps} steps, {out.cpu_s:.0f} s")
            except (InstabilityError, NonFiniteIncrement) as err:
                cells.append(f"fails: {str(err).splitlines()[0][:60]}")
            print(f"  ({ratio:.0e}, {n}²) {cells[-1]}", file=sys.stderr, flush=True)
        print(f"| {ratio:.0e} | " + " | ".join(cells) + " |", flush=True)


def _pair(name, fn, metric):
    """Run ``fn(stabilization)`` off and on; one table row."""
    res = {}
    for lim in (False, True):
        out = fn(Stabilization(limiter=lim))
        res[lim] = (out, metric(out))
    (off, m_off), (on, m_on) = res[False], res[True]
    same = np.array_equal(off.fluid.block.q[0], on.fluid.block.q[0])
    print(f"| {name} | {m_off} | {m_on} | {same} | {on.fluid.limited_points} |", flush=True)
    return m_off, m_on


def regression() -> None:
    print("| problem | limiter off | limiter on | final state bitwise equal | most points "
          "changed in a pass |")
    print("|---|---|---|---|---|")
    for nx in (50, 100):
        _pair(f"Sod {nx} el.", lambda s, nx=nx: fp.sod(nx, stabilization=s),
              lambda o: f"L¹ρ {o.errors['l1_rho']:.4g}, shock "
                        f"{o.errors['shock_offset_elements']:+.2f} el.")
    for n in (10, 20, 40):
        _pair(f"vortex {n}² (consistent start)",
              lambda s, n=n: fp.vortex(n, consistent=True, stabilization=s),
              lambda o: f"L²ρ {o.errors['l2_rho']:.4g}")
    _pair("reflection M_s = 2, 100 el.", lambda s: fp.reflection(2.0, 100, stabilization=s),
          lambda o: f"p5 error {o.errors['p5_rel_error']:.3g}")
    _pair("Toro explosion 25²", lambda s: fp.explosion(25, reference_cells=1500, stabilization=s),
          lambda o: f"L¹ρ {o.errors['l1_rho']:.4g}")
    _pair("closed box 16², t = 0.2", lambda s: fp.closed_box(16, 0.2, stabilization=s),
          lambda o: f"mass {o.errors['mass_drift']:.3g}, energy {o.errors['energy_drift']:.3g}")


SEDOV_STOPS = (0.25, 0.5, 0.75)


def sedov_run(n: int, safety: float = 1.0) -> dict:
    """fluid_problems.sedov_config at n² to t = 1 with the limiter: the shock radius on the axis
    (the peak of ρ over 1200 points) less the similarity solution's at t = 0.25, 0.5, 0.75, 1
    [elements], the peak ρ at t = 1, the largest relative change of the total energy over the
    steps in the quadrature measure ∫U(Y_h) (``integrals()``, what the step conserves) and in
    the lumped one Σ m_i U(Y_i) (the low-order update's), and the final control points.
    ``safety`` scales the CFL step (1 − 1e-12: a round-off-level variant of the same run)."""
    exact = SedovSolution.solve(2, fp.GAMMA)
    r = np.linspace(0.0, 1.15, 1200)
    radii, lumped = {}, []

    def record(fluid, t):
        rho = fluid.probe("rho", np.column_stack([r, np.full_like(r, 1e-9)]))
        radii[t] = ((r[rho.argmax()] - exact.shock_radius(t)) * n / 1.2, float(rho.max()))

    def lumped_energy(fluid):
        u = np.empty((fluid.n_ctrl, 4))
        fluid._conservative_into(fluid.block.q[0], u)
        lumped.append(float(fluid._lim["mass"] @ u[:, 3]))

    cfg = fp.sedov_config(n, limiter=True)
    out = fp.run(cfg, 1.0, record_integrals=True, stops=SEDOV_STOPS, on_stop=record,
                 on_step=lumped_energy, safety=safety)
    record(out.fluid, 1.0)
    e = np.array([h[1]["energy"] for h in out.history])
    el = np.array(lumped)
    y = out.fluid.block.q[0]
    return {"steps": out.steps, "min_p": float(y[:, 0].min()), "min_T": float(y[:, 3].min()),
            "radius_offsets": [radii[t][0] for t in (*SEDOV_STOPS, 1.0)],
            "peak_rho": radii[1.0][1], "energy_max": float(np.abs(e / e[0] - 1).max()),
            "energy_end": float(e[-1] / e[0] - 1),
            "lumped_max": float(np.abs(el / e[0] - 1).max()), "cpu": out.cpu_s,
            "limited": out.fluid.limited_points}


def sedov(resolutions, safety: float = 1.0) -> None:
    print("| elements | steps | min p, min T at t = 1 | R − R_exact at t = 0.25, 0.5, 0.75, 1 "
          "[elements] | peak ρ at t = 1 | energy ∫U(Y_h): largest change, at t = 1 | energy "
          "Σ m U(Y_i): largest change | most points changed in a pass | CPU [s] |")
    print("|---|---|---|---|---|---|---|---|---|")
    for n in resolutions:
        r = sedov_run(n, safety)
        offs = ", ".join(f"{v:+.2f}" for v in r["radius_offsets"])
        print(f"| {n}² | {r['steps']} | {r['min_p']:.2g}, {r['min_T']:.2g} | {offs} | "
              f"{r['peak_rho']:.3g} | {100 * r['energy_max']:.2f} %, "
              f"{100 * r['energy_end']:+.2f} % | {100 * r['lumped_max']:.2f} % | {r['limited']} | "
              f"{r['cpu']:.0f} |", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("part", choices=("strips", "blast", "regression", "sedov"))
    ap.add_argument("--resolutions", type=int, nargs="+")
    ap.add_argument("--safety", type=float, default=1.0,
                    help="sedov: CFL step scale (1 - 1e-12: a round-off-level variant)")
    ap.add_argument("--only", default="", help="strips: those whose name contains this")
    args = ap.parse_args()
    t0 = time.perf_counter()
    if args.part == "strips":
        strips(args.resolutions or (50, 100), args.only)
    elif args.part == "sedov":
        sedov(args.resolutions or (20, 40, 80), args.safety)
    elif args.part == "blast":
        blast(args.resolutions or (20, 40, 80))
    else:
        regression()
    print(f"\n(`python benchmarks/fluid_limiter_study.py {args.part}`, "
          f"{time.perf_counter() - t0:.0f} s wall, shared machine)")


if __name__ == "__main__":
    main()
