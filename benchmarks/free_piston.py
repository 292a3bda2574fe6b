"""Free piston: a slab in a gas channel, pushed by high-pressure gas, against the closed form.

A slab (x ∈ [0.10, 0.11] m, full channel height, ρ_s = 50 kg/m³ so M = 0.5 kg/m²) separates gas at
p0 = 5 bar (left) from gas at p_a (right; 1 bar, or near-vacuum with ``--ahead 1e-4``: p_a =
1e-4 p0 at the same temperature, so 1e-4 of the chamber's density), all at rest at T0 = 288.15 K.
Until waves return from the channel ends the slab moves as a free piston between two simple
waves, whose face pressures follow from the Riemann invariants (exact for the rarefaction; for
the compression side exact until its shock forms, after which the error is third order in the
weak shock's strength):

    M dU/dt = p0 (1 − (γ−1)U/(2c0))^(2γ/(γ−1)) − p_a (1 + (γ−1)U/(2c_a))^(2γ/(γ−1)),  dX/dt = U.

scipy's solve_ivp integrates that reference to 1e-10. Each coupling runs at three resolutions
(fluid h = 5, 2.5, 1.25 mm; solid h_s = h/2). Reported: U and X (the slab's centre-of-mass
velocity and displacement) at the end against the reference, their observed rates, and the leak:
the gas mass ahead of the slab's front face (∫ρ over x > X_front(t), composite 4-point Gauss per
element) less its initial value, relative to the chamber's initial mass ρ0 X0 H. In the exact
solution no gas crosses the slab, so that difference is the gas that went through it.
``--region-end face`` ends the chamber gas at the slab's back face instead of its mid-plane (the
fictitious gas under the slab then starts in the state ahead).

``--case wall`` is the tight wall of issue #16: a heavy plate (x ∈ [0.195, 0.205] m, ρ_s = 7850
kg/m³, E = 2 GPa, M = 78.5 kg/m²) spanning a 0.4 m channel, 10 bar behind and 1 bar ahead
(``--ahead`` then defaults to 0.1), for 1 ms: it moves as the same free piston (the rarefaction
returns after 1.2 ms), only 4 mm, and the leak is the gas that crossed it, relative to the
high side's mass.

Run: ``python benchmarks/free_piston.py [--case piston|wall] [--levels 3] [--ahead 1e-4]
[--region-end mid|face] [--thick MM] [--couplings strong,penalty] [--background
iga_fluid|fv_fluid] [--set coupling.KEY=VALUE | --set background.KEY.SUBKEY=VALUE ...]
[--out FILE] [--series PREFIX [--every N]] [--dt-scale S | --auto-dt]``; without ``--out``
the table is only printed. ``--dt-scale`` multiplies the fixed step (0.4 h_s over the slab's bar
speed) by S, ``--auto-dt`` takes the automatic step instead: the fluid's own Courant limit
ahead of a leaking slab can fall below the fixed one.
``--series`` writes each run's time series (:class:`SeriesRecorder`, every N steps) to
``PREFIX_<coupling>_<level>.csv`` (up to the stop if it stops) with the closed form's U and X
at each row's time
(docs/verification/free_piston.md §4). The finite-volume background has one
cell per IGA element. ``--thick`` changes the slab's thickness at the same mass per area (so the
same closed form): the slab's thickness in elements at a given h. A level that stops (an
InstabilityError) is a row saying where and when; the gas left inside the slab's region and the
limiter's largest count of limited control points are printed after each level.
"""

from __future__ import annotations

import argparse
import dataclasses
import platform
import time
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from blastfsi.core.errors import InstabilityError
from blastfsi.core.scene import Scene, parse_override
from blastfsi.core.simulation import Simulation

GAMMA, R, T0 = 1.4, 287.05, 288.15


@dataclass(frozen=True)
class Case:
    p0: float          # behind [Pa]
    ahead: float       # default p_a / p0
    rho_s: float       # slab density [kg/m³]
    e_s: float         # slab Young's modulus [Pa]
    x0: float          # slab's back face [m]
    thick: float       # slab thickness [m]
    length: float      # channel [m]
    end: float         # end time [s]


CASES = {"piston": Case(5e5, 0.2, 50.0, 5e7, 0.10, 0.01, 0.3, 3e-4),
         "wall": Case(1e6, 0.1, 7850.0, 2e9, 0.195, 0.01, 0.4, 1e-3)}
HEADER = ("| coupling | fluid h [mm] | steps | U [m/s] | U error | rate | X [mm] | X error | rate "
          "| leak | rate | wall [s] |\n|" + "---|" * 12)


def reference(case: Case, times, ahead: float):
    """U(t), X(t) of the closed-form free piston at ``times`` (p_a = ahead × p0)."""
    c = np.sqrt(GAMMA * R * T0)
    k = 2 * GAMMA / (GAMMA - 1)
    mass = case.rho_s * case.thick

    def rhs(t, y):
        u = y[0]
        return [(case.p0 * (1 - (GAMMA - 1) * u / (2 * c)) ** k
                 - ahead * case.p0 * (1 + (GAMMA - 1) * u / (2 * c)) ** k) / mass, u]

    sol = solve_ivp(rhs, (0, times[-1]), [0.0, 0.0], t_eval=times, rtol=1e-10, atol=1e-12)
    return sol.y[0], sol.y[1]


def scene(case: Case, coupling: str, level: int, ahead: float, region_end: str,
          options: dict, fluid: dict | None = None, background: str = "iga_fluid",
          dt_scale: float | None = 1.0, solid_ratio: float = 0.5) -> Scene:
    h = 0.005 / 2**level
    height = 4 * h * 2  # a strip of a few elements: 1D-like, with slip walls on all sides
    hs = h * solid_ratio
    # None: the automatic step (the smallest stable limit, the fluid's Courant limit included)
    dt = "auto" if dt_scale is None else dt_scale * 0.4 * hs / np.sqrt(case.e_s / case.rho_s)
    x0, thick = case.x0, case.thick
    end = x0 if region_end == "face" else x0 + thick / 2
    return Scene.from_dict({
        "name": f"piston_{coupling}_{level}",
        "background": {"type": background, "lower": [0.0, 0.0], "upper": [case.length, height],
                       # one FV cell per IGA element
                       "elements" if background == "iga_fluid" else "cells":
                           [int(round(case.length / h)), int(round(height / h))],
                       "ambient": {"p": ahead * case.p0, "T": T0},
                       "regions": [{"shape": "rectangle", "lower": [0.0, 0.0],
                                    "upper": [end, height], "p": case.p0, "T": T0}],
                       "boundaries": {"left": "slip", "right": "slip", "bottom": "slip",
                                      "top": "slip"}, **(fluid or {})},
        "bodies": [{"name": "slab",
                    "solid": {"type": "pd", "geometry": {
                        "shape": "rectangle", "lower": [x0, 0.0],
                        "upper": [x0 + thick, height], "spacing": hs}},
                    "material": {"type": "elastic", "density": case.rho_s,
                                 "youngs_modulus": case.e_s, "poisson_ratio": 0.3}}],
        "coupling": {"type": coupling, **options},
        "time": {"end": case.end, "dt": dt},
        "output": {"fields": False}})


def mass_beyond(fluid, x_from: float, length: float, h: float, height: float) -> float:
    """∫ρ over [x_from, length] × [0, height] [kg/m]: composite 4-point Gauss, cells of size h."""
    g, w = np.polynomial.legendre.leggauss(4)
    n_x = max(1, int(np.ceil((length - x_from) / h)))
    n_y = int(round(height / h))
    xe = np.linspace(x_from, length, n_x + 1)
    ye = np.linspace(0.0, height, n_y + 1)
    xs = (0.5 * (xe[:-1, None] + xe[1:, None]) + 0.5 * np.diff(xe)[:, None] * g).ravel()
    wx = (0.5 * np.diff(xe)[:, None] * w).ravel()
    ys = (0.5 * (ye[:-1, None] + ye[1:, None]) + 0.5 * np.diff(ye)[:, None] * g).ravel()
    wy = (0.5 * np.diff(ye)[:, None] * w).ravel()
    pts = np.stack(np.meshgrid(xs, ys, indexing="ij"), axis=-1).reshape(-1, 2)
    pts[:, 0] = np.minimum(pts[:, 0], length * (1 - 1e-12))
    pts[:, 1] = np.minimum(pts[:, 1], height * (1 - 1e-12))
    rho = fluid.probe("rho", pts)
    return float(rho @ np.outer(wx, wy).ravel())


#: offsets of the series' pressure samples from the slab's faces, in fluid elements h
SAMPLE_OFFSETS = (-2.0, -1.0, 0.0, 1.0, 2.0)


#: the system's columns the series copies: the fluid's mass and the x-momentum budget
BUDGET_COLUMNS = ("fluid_mass", "fluid_momentum_x", "slab_momentum_x", "slab_fsi_impulse_x",
                  "budget_momentum_x_imbalance", "budget_mass_imbalance",
                  "budget_momentum_x_boundary", "fluid_energy", "budget_energy_imbalance")


class SeriesRecorder:
    """Every ``every`` steps: the slab's U, the drag on it by layer of points (back layer:
    within one fluid element of the back face, front layer: of the front face, the rest), the
    mid-line pressure at ``SAMPLE_OFFSETS`` elements behind the back face and ahead of the front
    face, the gas mass ahead of the front face and inside the slab's region, the mean p, u, ρu
    and T on the slab's mid-line, the system's ``BUDGET_COLUMNS``, and the most control points
    the limiter changed in one pass since the last row."""

    def __init__(self, case: Case, h: float, height: float, x_com0: float, every: int):
        self.case, self.h, self.height, self.x_com0, self.every = case, h, height, x_com0, every
        self.rows: list[dict] = []

    def __call__(self, sim) -> None:
        if sim.step_index % self.every and not sim.done():
            return
        case, h, height = self.case, self.h, self.height
        slab, fluid = sim.solids["slab"], sim.background
        m = slab.masses
        x = slab.positions()[:, 0]
        shift = float(m @ x / m.sum()) - self.x_com0
        back, front = case.x0 + shift, case.x0 + case.thick + shift
        force = sim.system.fsi_force[0][:, 0]
        layer_back, layer_front = x < back + h, x > front - h
        row = {"t": sim.t, "U": float(m @ slab.block.q[1][:, 0] / m.sum()), "X": shift,
               "F": float(force.sum()), "F_back": float(force[layer_back].sum()),
               "F_front": float(force[layer_front].sum()),
               "F_mid": float(force[~layer_back & ~layer_front].sum()),
               "ahead": mass_beyond(fluid, front, case.length, h, height),
               "inside": (mass_beyond(fluid, back, case.length, h, height)
                          - mass_beyond(fluid, front, case.length, h, height)),
               "limited": float(getattr(fluid, "limited_points", 0))}
        for o in SAMPLE_OFFSETS:
            row[f"p_back{o:+g}"] = float(fluid.probe("p", np.array([[back + o * h,
                                                                      height / 2]]))[0])
            row[f"p_front{o:+g}"] = float(fluid.probe("p", np.array([[front - o * h,
                                                                       height / 2]]))[0])
        line = np.column_stack([np.linspace(back, front, 17)[1:-1], np.full(15, height / 2)])
        rho, u = fluid.probe("rho", line), fluid.probe("u1", line)
        row["inside_momentum"] = float(np.mean(rho * u) * (front - back) * height)
        row["inside_u"] = float(np.mean(u))
        row["inside_p"] = float(np.mean(fluid.probe("p", line)))
        row["inside_T"] = float(np.mean(fluid.probe("T", line)))
        totals = sim.system.integrals()
        for key in BUDGET_COLUMNS:
            row[key] = totals.get(key, np.nan)
        self.rows.append(row)
        if hasattr(fluid, "limited_points"):
            fluid.limited_points = 0  # a diagnostic counter (a running maximum): per row

    def write(self, path: str, ahead: float) -> None:
        """The rows as a CSV with the closed form's U at each row's time."""
        times = np.array([r["t"] for r in self.rows])
        u_ref, x_ref = reference(self.case, np.concatenate([[0.0], times]), ahead)
        cols = list(self.rows[0]) + ["U_ref", "X_ref"]
        with open(path, "w") as fh:
            fh.write(",".join(cols) + "\n")
            for r, ur, xr in zip(self.rows, u_ref[1:], x_ref[1:]):
                fh.write(",".join(f"{v:.9e}" for v in [*r.values(), ur, xr]) + "\n")


def run(case: Case, coupling: str, level: int, ahead: float, region_end: str, options: dict,
        background: str = "iga_fluid", fluid: dict | None = None, series: str | None = None,
        every: int = 10, dt_scale: float | None = 1.0):
    sc = scene(case, coupling, level, ahead, region_end, options, fluid, background, dt_scale)
    h = 0.005 / 2**level
    height = 8 * h  # as in scene()
    front = case.x0 + case.thick
    sim = Simulation(sc, write=False)
    slab = sim.solids["slab"]
    x_com0 = float(slab.masses @ slab.positions()[:, 0] / slab.masses.sum())
    ahead0 = mass_beyond(sim.background, front, case.length, h, height)
    recorder = None
    if series:
        recorder = SeriesRecorder(case, h, height, x_com0, every)
        sim.on_step = recorder
    start = time.perf_counter()
    try:
        sim.run()
    finally:  # a run that stops keeps its series up to the stop
        if recorder is not None and recorder.rows:
            recorder.write(f"{series}_{coupling}_{level}.csv", ahead)
    wall = time.perf_counter() - start  # with a recorder: its probes included
    u = float(slab.masses @ slab.block.q[1][:, 0] / slab.masses.sum())
    x = float(slab.masses @ slab.positions()[:, 0] / slab.masses.sum()) - x_com0
    leak = mass_beyond(sim.background, front + x, case.length, h, height) - ahead0
    chamber = case.p0 / (R * T0) * case.x0 * height
    inside = (mass_beyond(sim.background, case.x0 + x, case.length, h, height)
              - mass_beyond(sim.background, front + x, case.length, h, height))
    mid_line = np.column_stack([np.linspace(case.x0 + x, front + x, 9)[1:-1],
                                np.full(7, height / 2)])
    p_slab = sim.background.probe("p", mid_line) / case.p0
    print(f"# {coupling} level {level}: gas inside the slab's region at the end "
          f"{inside / chamber:.3e} of the chamber's mass; most control points limited in one "
          f"pass: {getattr(sim.background, 'limited_points', 0)}; p / p0 across the slab, back "
          f"to front: {np.array2string(p_slab, precision=3)}", flush=True)
    return u, x, leak / chamber, wall, sim.step_index


def _rate(prev, now):
    return "" if prev is None else f"{np.log2(abs(prev) / abs(now)):.2f}"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--case", choices=sorted(CASES), default="piston")
    ap.add_argument("--levels", type=int, default=3)
    ap.add_argument("--first-level", type=int, default=0)
    ap.add_argument("--couplings", default="strong,penalty")
    ap.add_argument("--ahead", type=float, default=None, help="p_a / p0 (default: the case's)")
    ap.add_argument("--region-end", choices=("mid", "face"), default="mid")
    ap.add_argument("--thick", type=float, default=None,
                    help="slab thickness [mm] (default: the case's), at the case's mass per area")
    ap.add_argument("--set", action="append", default=[],
                    metavar="coupling.KEY=VALUE | background.KEY[.SUBKEY]=VALUE")
    ap.add_argument("--background", default="iga_fluid", choices=("iga_fluid", "fv_fluid"))
    ap.add_argument("--out", default=None)
    ap.add_argument("--series", default=None, metavar="PREFIX",
                    help="write a time series per run to PREFIX_<coupling>_<level>.csv")
    ap.add_argument("--every", type=int, default=10, help="steps between series rows")
    ap.add_argument("--dt-scale", type=float, default=1.0,
                    help="the fixed step times this (default 1: 0.4 h_s over the slab's c)")
    ap.add_argument("--auto-dt", action="store_true",
                    help="the automatic step instead of the fixed one (--dt-scale ignored)")
    args = ap.parse_args()
    case = CASES[args.case]
    if args.thick is not None:  # same M = ρ_s t, so the same closed form
        t = args.thick * 1e-3
        case = dataclasses.replace(case, thick=t, rho_s=case.rho_s * case.thick / t)
    args.ahead = case.ahead if args.ahead is None else args.ahead
    options, fluid = {}, {}
    for item in args.set:  # read as `blastfsi run --set` reads it (TOML values, True/False)
        parts, value = parse_override(item)
        table, *path = parts if len(parts) > 1 else ("coupling", *parts)
        target = fluid if table == "background" else options
        for part in path[:-1]:
            target = target.setdefault(part, {})
        target[path[-1]] = value
    u_ref, x_ref = (v[-1] for v in reference(case, np.array([0.0, case.end]), args.ahead))
    rows = []
    for coupling in args.couplings.split(","):
        prev = (None, None, None)
        for level in range(args.first_level, args.first_level + args.levels):
            try:
                u, x, leak, wall, steps = run(case, coupling, level, args.ahead,
                                              args.region_end, options, args.background, fluid,
                                              args.series, args.every,
                                              None if args.auto_dt else args.dt_scale)
            except InstabilityError as err:  # a row that says where and when it stopped
                rows.append(f"| {coupling} | {0.005 / 2**level * 1e3:.3g} | — | stopped: "
                            f"{str(err).splitlines()[0]} |" + " |" * 8)
                print(rows[-1], flush=True)
                break
            eu, ex = u / u_ref - 1, x / x_ref - 1
            rows.append(f"| {coupling} | {0.005 / 2**level * 1e3:.3g} | {steps} | {u:.3f} | "
                        f"{eu:+.2%} | {_rate(prev[0], eu)} | {x * 1e3:.4f} | {ex:+.2%} | "
                        f"{_rate(prev[1], ex)} | {leak:.2e} | {_rate(prev[2], leak)} | "
                        f"{wall:.1f} |")
            prev = (eu, ex, leak)
            print(rows[-1], flush=True)
    opts = " ".join(f"--set {item}" for item in args.set)
    text = (f"Command: `python benchmarks/free_piston.py --case {args.case} "
            f"--levels {args.levels} --ahead {args.ahead:g} --region-end {args.region_end} "
            f"--couplings {args.couplings} --background {args.background} "
            f"--thick {case.thick * 1e3:g} "
            f"{'--auto-dt' if args.auto_dt else f'--dt-scale {args.dt_scale:g}'} {opts}`; "
            f"machine: {platform.machine()}, Python "
            f"{platform.python_version()}, shared (wall times noisy). p_a = {args.ahead:g} p0; "
            f"reference at t = {case.end * 1e3:g} ms: U = {u_ref:.3f} m/s, X = "
            f"{x_ref * 1e3:.4f} mm. Leak: gas mass gained ahead of the front face over the run, "
            f"relative to the high side's initial mass.\n\n{HEADER}\n" + "\n".join(rows) + "\n")
    if args.out:
        with open(args.out, "w") as fh:
            fh.write(text)
    print(text)


if __name__ == "__main__":
    main()
