"""Numbers for docs/verification/fluid.md §2 (solver unit verification).

    python benchmarks/fluid_unit_verification.py        # about 2 minutes on 2 cores

Prints markdown tables: basis vs scipy, L² projection rates, free-stream drift over 1000 steps,
the DC-cap study on a 5000:1 planar blast, and the closed-box mass drift against the time step.
"""

from __future__ import annotations

import math

import numpy as np
from fluid_problems import advance_steps
from scipy.interpolate import BSpline

from blastfsi.core.errors import InstabilityError
from blastfsi.core.integrator import GeneralizedAlpha
from blastfsi.core.simulation import build_background
from blastfsi.core.system import UncoupledSystem
from blastfsi.plugins.iga_fluid import kernels as K
from blastfsi.plugins.iga_fluid.config import (
    Boundaries,
    GasState,
    IGAFluidConfig,
    Region,
    Stabilization,
)
from blastfsi.plugins.iga_fluid.spline import SplineSpace, l2_error, l2_project, open_uniform_knots

LEVELS = GeneralizedAlpha().levels   # the step levels of the scene defaults (ρ∞ = 0.5, 3 passes)

SLIP = Boundaries("slip", "slip", "slip", "slip")
FAR = Boundaries("farfield", "farfield", "farfield", "farfield")


def basis_table():
    print("| p | knots | max abs(N − N_scipy) | max abs(N' − N'_scipy) / max abs(N') |")
    print("|---|---|---|---|")
    for p in (1, 2, 3, 4):
        for kind in ("uniform", "random"):
            rng = np.random.default_rng(10 + p)
            if kind == "uniform":
                knots = open_uniform_knots(0.0, 2.0, 7, p)
            else:
                inner = np.sort(rng.uniform(-0.3, 1.7, 8))
                knots = np.concatenate([np.full(p + 1, -0.3), inner, np.full(p + 1, 1.7)])
            nb = len(knots) - p - 1
            x = rng.uniform(knots[0], knots[-1] - 1e-12, 400)
            ref = BSpline(knots, np.eye(nb), p)
            v_ref, d_ref = ref(x), ref.derivative()(x)
            vals = np.zeros_like(v_ref)
            ders = np.zeros_like(v_ref)
            nv, dv, work = np.empty(p + 1), np.empty(p + 1), np.empty((p + 1, p + 3))
            for i, xi in enumerate(x):
                s = K.find_span(knots, p, nb, xi)
                K.basis_d1_into(knots, p, s, xi, nv, dv, work)
                vals[i, s - p:s + 1] = nv
                ders[i, s - p:s + 1] = dv
            print(f"| {p} | {kind} | {np.abs(vals - v_ref).max():.1e} | "
                  f"{np.abs(ders - d_ref).max() / np.abs(d_ref).max():.1e} |")


def l2_table():
    def f(x):
        return np.sin(2.0 * x[:, 0] + 0.5) * np.cos(1.5 * x[:, 1])

    print("| p | L² error 4×4 | 8×8 | 16×16 | 32×32 | observed rates | optimal |")
    print("|---|---|---|---|---|---|---|")
    for p in (1, 2, 3, 4):
        errs = []
        for n in (4, 8, 16, 32):
            sp = SplineSpace((0.0, 0.0), (1.0, 1.0), (n, n), p)
            errs.append(l2_error(sp, l2_project(sp, f), f))
        rates = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
        print(f"| {p} | " + " | ".join(f"{e:.3e}" for e in errs) + " | "
              + ", ".join(f"{r:.2f}" for r in rates) + f" | {p + 1} |")


def free_stream_table():
    print("| case | boundaries | DC | max relative drift after 1000 steps (p, u1, u2, T) |")
    print("|---|---|---|---|")
    c = math.sqrt(1.4 * 287.05 * 300.0)
    cases = [("flow (120, −40) m/s", Boundaries(), "outflow", "yzb"),
             ("flow (120, −40) m/s", Boundaries(), "outflow", "none"),
             ("flow (120, −40) m/s", FAR, "farfield", "yzb"),
             ("flow (120, −40) m/s", FAR, "farfield", "none"),
             ("rest", SLIP, "slip box", "yzb")]
    for name, bnd, bname, dc in cases:
        u = (0.0, 0.0) if name == "rest" else (120.0, -40.0)
        cfg = IGAFluidConfig(upper=(0.6, 0.5), elements=(6, 5), degree=2,
                             ambient=GasState(p=1e5, T=300.0, u=u), boundaries=bnd,
                             stabilization=Stabilization(dc=dc))
        f = build_background("iga_fluid", cfg, LEVELS)
        y0 = f.block.q[0].copy()
        try:
            advance_steps(f, GeneralizedAlpha(), 1000)
            drift = np.abs(f.block.q[0] - y0).max(axis=0) / np.array([1e5, c, c, 300.0])
            text = ", ".join(f"{d:.1e}" for d in drift)
        except InstabilityError as err:
            text = f"unstable at step {err.step}"
        print(f"| {name} | {bname} | {dc} | {text} |")


def cap_table():
    print("| DC cap | CFL 0.1 | CFL 0.25 | CFL 0.5 |")
    print("|---|---|---|---|")
    for label, stab in [("none (default)", Stabilization()),
                        ("k_cap (notes §a.5)", Stabilization(k_cap=True, cap="k_cap")),
                        ("explicit ν ≤ 1/(Δt Σ 1/h²)", Stabilization(k_cap=True, cap="explicit"))]:
        row = []
        for cfl in (0.1, 0.25, 0.5):
            f = build_background("iga_fluid", IGAFluidConfig(
                lower=(0, 0), upper=(0.2, 0.01), elements=(40, 2), cfl=cfl, boundaries=SLIP,
                ambient=GasState(p=101325.0, T=288.15), stabilization=stab,
                regions=(Region(shape="rectangle", lower=(-1, -1), upper=(0.1, 1),
                                p=101325.0 * 5000, T=3000.0),)), LEVELS)
            try:
                advance_steps(f, GeneralizedAlpha(), 200)
                row.append("200 steps, p_min/p₀ = %.3g" % (f.block.q[0][:, 0].min() / 101325))
            except InstabilityError as err:
                row.append(f"negative p at step {err.step}")
        print(f"| {label} | " + " | ".join(row) + " |")


def mass_table():
    print("| inertia | passes | CFL | mass drift at t = 0.1 ms | energy drift |")
    print("|---|---|---|---|---|")
    for inertia, passes, cfl in [("quasi_linear", 3, 0.5), ("quasi_linear", 3, 0.25),
                                 ("quasi_linear", 3, 0.1), ("quasi_linear", 8, 0.5),
                                 ("conservative", 3, 0.5), ("conservative", 3, 0.25),
                                 ("conservative", 3, 0.1), ("conservative", 8, 0.5)]:
        cfg = IGAFluidConfig(upper=(0.2, 0.2), elements=(8, 8), boundaries=SLIP, cfl=cfl,
                             inertia=inertia, regions=(Region(shape="disc", center=(0.1, 0.1),
                                                              radius=0.03, p=1e7, T=2000.0),))
        f = build_background("iga_fluid", cfg, LEVELS)
        m0 = f.integrals()
        system = UncoupledSystem(LEVELS, background=f)
        integ = GeneralizedAlpha(passes=passes)
        t = 0.0
        while t < 1e-4 * (1 - 1e-12):
            dt = min(f.stable_dt().dt, 1e-4 - t)
            integ.step(system, t, dt)
            t += dt
        m1 = f.integrals()
        print(f"| {inertia} | {passes} | {cfl} | {m1['mass'] / m0['mass'] - 1:.2e} | "
              f"{m1['energy'] / m0['energy'] - 1:.2e} |")


if __name__ == "__main__":
    for title, fn in [("Basis against scipy.interpolate.BSpline", basis_table),
                      ("Consistent L² projection of sin(2x + 0.5) cos(1.5y) on [0, 1]²", l2_table),
                      ("Free stream, 6×5 elements, p = 2, CFL 0.5, 3 passes", free_stream_table),
                      ("5000:1 planar blast (p = 506.6 MPa, T = 3000 K | ambient), 40 elements",
                       cap_table),
                      ("Closed slip box, 100:1 disc blast, 8×8 elements", mass_table)]:
        print(f"\n### {title}\n")
        fn()
