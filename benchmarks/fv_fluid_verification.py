"""The finite-volume fluid on the IGA fluid's verification problems: docs/verification/fv_fluid.md.

    python benchmarks/fv_fluid_verification.py [--quick]     # about 10 minutes on a quiet core

The problems are those of ``benchmarks/fluid_problems.py`` (the same set-ups, run with
``solver = "fv"``: one cell per IGA element); the references are independent of both solvers
(exact Riemann solution, exact vortex, the radial reference of ``iga_fluid.exact``,
Rankine–Hugoniot). Every run: ``GeneralizedAlpha(ρ∞ = 0.5, passes = 1)`` (one pass solves the
uncoupled explicit update exactly, see ``plugins/fv_fluid/model.py``), Δt = the CFL estimate
each step (``cfl`` 0.5 unless stated). Writes the markdown file and prints it.
"""

from __future__ import annotations

import argparse
import math
import platform
import time
from pathlib import Path

import fluid_problems as fp
import numpy as np

from blastfsi.core.errors import InstabilityError
from blastfsi.core.integrator import GeneralizedAlpha
from blastfsi.core.simulation import build_background
from blastfsi.plugins.fv_fluid.config import Boundaries, FVFluidConfig, GasState

FV_DOC = Path(__file__).resolve().parents[1] / "docs" / "verification" / "fv_fluid.md"
FV = {"solver": "fv", "passes": 1}


def rates(errors):
    return [""] + [f"{math.log2(a / b):.2f}" for a, b in zip(errors[:-1], errors[1:])]


def sod_table(levels):
    rows = ["| cells nx | steps | L¹(ρ) | order | shock x (exact 0.8504) | offset [cells] | "
            "min p | wall [s] |", "|---|---|---|---|---|---|---|---|"]
    runs = [fp.sod(n, **FV) for n in levels]
    errs = [r.errors["l1_rho"] for r in runs]
    for n, r, rate in zip(levels, runs, rates(errs)):
        e = r.errors
        rows.append(f"| {n} | {r.steps} | {e['l1_rho']:.3e} | {rate} | {e['shock_x']:.4f} | "
                    f"{e['shock_offset_elements']:+.2f} | {e['min_p']:.4g} | {r.wall_s:.2f} |")
    return rows


def vortex_table(levels):
    rows = ["| cells | steps | L²(ρ) | order | L²(p) | order | wall [s] |",
            "|---|---|---|---|---|---|---|"]
    runs = [fp.vortex(n, **FV) for n in levels]
    er = [r.errors["l2_rho"] for r in runs]
    ep = [r.errors["l2_p"] for r in runs]
    for n, r, a, b, ra, rb in zip(levels, runs, er, ep, rates(er), rates(ep)):
        rows.append(f"| {n}² | {r.steps} | {a:.3e} | {ra} | {b:.3e} | {rb} | {r.wall_s:.2f} |")
    return rows


def explosion_table(levels):
    rows = ["| cells | steps | L¹(ρ) | order | symmetry L¹ | axis vs reference L¹ | wall [s] |",
            "|---|---|---|---|---|---|---|"]
    runs = [fp.explosion(n, **FV) for n in levels]
    errs = [r.errors["l1_rho"] for r in runs]
    for n, r, rate in zip(levels, runs, rates(errs)):
        e = r.errors
        rows.append(f"| {n}² | {r.steps} | {e['l1_rho']:.3e} | {rate} | {e['symmetry_l1']:.2e} | "
                    f"{e['axis_vs_reference_l1']:.2e} | {r.wall_s:.2f} |")
    return rows


def reflection_table(machs, nx):
    rows = ["| Mach | cells | p5 exact | p5 numeric | rel. error | reflected shock x "
            "(exact 0.75) |", "|---|---|---|---|---|---|"]
    for m in machs:
        e = fp.reflection(m, nx, **FV).errors
        rows.append(f"| {m:g} | {nx} | {e['p5_exact']:.5g} | {e['p5_numeric']:.5g} | "
                    f"{e['p5_rel_error']:.2%} | {e['reflected_x']:.3f} |")
    return rows


def free_stream_table(steps):
    rows = ["| sides | velocity [m/s] | steps | max abs(Y − Y₀) / scale |", "|---|---|---|---|"]
    cases = [("farfield ×4", Boundaries("farfield", "farfield", "farfield", "farfield"),
              (170.0, -95.0)),
             ("outflow ×4", Boundaries(), (170.0, -95.0)),
             ("slip left/right, outflow", Boundaries("slip", "slip", "outflow", "outflow"),
              (0.0, 120.0))]
    for name, bnd, u in cases:
        cfg = FVFluidConfig(lower=(0.0, 0.0), upper=(0.06, 0.05), cells=(12, 10), boundaries=bnd,
                            ambient=GasState(p=101325.0, T=288.15, u=u))
        integ = GeneralizedAlpha(rho_inf=0.5, passes=1)
        fluid = build_background("fv_fluid", cfg, integ.levels)
        y0 = fluid.block.q[0].copy()
        fp.advance_steps(fluid, integ, steps)   # one pass is exact for the explicit update
        scale = np.array([101325.0, 340.0, 340.0, 288.15])   # p, c, c, T of the stream
        dev = np.abs(fluid.block.q[0] - y0) / scale
        rows.append(f"| {name} | {u} | {steps} | {dev.max():.1e} |")
    return rows


def box_table(n):
    r = fp.closed_box(n, **FV)
    e = r.errors
    return ["| cells | steps | mass drift | energy drift | max mass deviation | max energy "
            "deviation |", "|---|---|---|---|---|---|",
            f"| {n}² | {r.steps} | {e['mass_drift']:.1e} | {e['energy_drift']:.1e} | "
            f"{e['mass_max_dev']:.1e} | {e['energy_max_dev']:.1e} |"]


def blast_table(p_ratios, t_ratios, levels, cfl):
    head = "| T ratio | cells | " + " | ".join(f"p ratio {r:.0e}" for r in p_ratios) + " |"
    rows = [head, "|" + "---|" * (2 + len(p_ratios))]
    for tr in t_ratios:
        for n in levels:
            cells = []
            for pr in p_ratios:
                try:
                    r = fp.blast(pr, n, temperature_ratio=tr, fv_options={"cfl": cfl}, **FV)
                    e = r.errors
                    ok = e["min_p"] > 0 and e["min_T"] > 0
                    cells.append(f"{'ok' if ok else 'NEGATIVE'} (min p {e['min_p']:.3g}, min T "
                                 f"{e['min_T']:.3g}, {r.steps} steps, fallback "
                                 f"{r.fluid.fallback_cells})")
                except InstabilityError as err:
                    cells.append(f"fails at step {err.step}: {err.what.split('(')[0].strip()}")
            rows.append(f"| {tr:g} | {n}² | " + " | ".join(cells) + " |")
    return rows


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="coarser levels (a smoke run)")
    args = ap.parse_args()
    q = args.quick
    start = time.perf_counter()
    sections = [
        ("Sod shock tube (thin strip, slip walls), t = 0.2",
         sod_table((50, 100) if q else (50, 100, 200, 400))),
        ("Isentropic vortex, t = 1, outflow sides",
         vortex_table((20, 40) if q else (20, 40, 80, 160))),
        ("Toro's cylindrical explosion (quarter), t = 0.25",
         explosion_table((25, 50) if q else (25, 50, 100))),
        ("Shock reflection from a slip wall", reflection_table((2.0, 3.0, 5.0), 100 if q else 200)),
        ("Free stream", free_stream_table(100 if q else 1000)),
        ("Closed box (slip walls all round), t = 0.5", box_table(20 if q else 40)),
        ("Blast matrix, CFL 0.5",
         blast_table((1e3, 1e6) if q else (1e3, 1e4, 1e5, 1e6), (10.0, 1e3, 1e6),
                     (25,) if q else (25, 50, 100), 0.5)),
        ("Blast matrix at CFL 0.9 (the edge)",
         blast_table((1e3, 1e6) if q else (1e3, 1e4, 1e5, 1e6), (10.0, 1e6), (25, 50), 0.9)),
    ]
    wall = time.perf_counter() - start
    text = [f"<!-- written by benchmarks/fv_fluid_verification.py{' --quick' if q else ''} on "
            f"{platform.machine()}, Python {platform.python_version()}, {wall:.0f} s -->"]
    for title, rows in sections:
        text += ["", f"#### {title}", ""] + rows
    body = "\n".join(text) + "\n"
    print(body)
    if not q:
        write_block(FV_DOC, "verification", body)


def write_block(path: Path, name: str, body: str) -> None:
    """Replace the text between ``<!-- NAME:begin -->`` and ``<!-- NAME:end -->`` in ``path``
    (appended at the end when the markers are missing)."""
    begin, end = f"<!-- {name}:begin -->", f"<!-- {name}:end -->"
    text = path.read_text() if path.exists() else ""
    block = f"{begin}\n{body}{end}"
    if begin in text and end in text:
        head, rest = text.split(begin, 1)
        text = head + block + rest.split(end, 1)[1]
    else:
        text += ("\n" if text else "") + block + "\n"
    path.write_text(text)


if __name__ == "__main__":
    main()
