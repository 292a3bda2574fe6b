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

Run: ``python benchmarks/free_piston.py [--levels 3] [--ahead 1e-4] [--couplings strong,penalty]
[--set coupling.KEY=VALUE ...] [--out FILE]``; without ``--out`` the table is only printed.
"""

from __future__ import annotations

import argparse
import ast
import platform
import time

import numpy as np
from scipy.integrate import solve_ivp

from blastfsi.core.scene import Scene
from blastfsi.core.simulation import Simulation

GAMMA, R, T0 = 1.4, 287.05, 288.15
P0 = 5e5
RHO_S, E_S = 50.0, 5e7
X0, THICK, LENGTH = 0.10, 0.01, 0.3
END = 3e-4


def reference(times, ahead: float):
    """U(t), X(t) of the closed-form free piston at ``times`` (p_a = ahead × p0)."""
    c = np.sqrt(GAMMA * R * T0)
    k = 2 * GAMMA / (GAMMA - 1)
    mass = RHO_S * THICK

    def rhs(t, y):
        u = y[0]
        return [(P0 * (1 - (GAMMA - 1) * u / (2 * c)) ** k
                 - ahead * P0 * (1 + (GAMMA - 1) * u / (2 * c)) ** k) / mass, u]

    sol = solve_ivp(rhs, (0, times[-1]), [0.0, 0.0], t_eval=times, rtol=1e-10, atol=1e-12)
    return sol.y[0], sol.y[1]


def scene(coupling: str, level: int, ahead: float, region_end: str, options: dict) -> Scene:
    h = 0.005 / 2**level
    height = 4 * h * 2  # a strip of a few elements: 1D-like, with slip walls on all sides
    hs = h / 2
    dt = 0.4 * hs / np.sqrt(E_S / RHO_S)
    end = X0 if region_end == "face" else X0 + THICK / 2
    return Scene.from_dict({
        "name": f"piston_{coupling}_{level}",
        "background": {"type": "iga_fluid", "lower": [0.0, 0.0], "upper": [LENGTH, height],
                       "elements": [int(round(LENGTH / h)), int(round(height / h))],
                       "ambient": {"p": ahead * P0, "T": T0},
                       "regions": [{"shape": "rectangle", "lower": [0.0, 0.0],
                                    "upper": [end, height], "p": P0, "T": T0}],
                       "boundaries": {"left": "slip", "right": "slip", "bottom": "slip",
                                      "top": "slip"}},
        "bodies": [{"name": "slab",
                    "solid": {"type": "pd", "geometry": {
                        "shape": "rectangle", "lower": [X0, 0.0],
                        "upper": [X0 + THICK, height], "spacing": hs}},
                    "material": {"type": "elastic", "density": RHO_S, "youngs_modulus": E_S,
                                 "poisson_ratio": 0.3}}],
        "coupling": {"type": coupling, **options},
        "time": {"end": END, "dt": dt},
        "output": {"fields": False}})


def mass_beyond(fluid, x_from: float, h: float, height: float) -> float:
    """∫ρ over [x_from, LENGTH] × [0, height] [kg/m]: composite 4-point Gauss, cells of size h."""
    g, w = np.polynomial.legendre.leggauss(4)
    n_x = max(1, int(np.ceil((LENGTH - x_from) / h)))
    n_y = int(round(height / h))
    xe = np.linspace(x_from, LENGTH, n_x + 1)
    ye = np.linspace(0.0, height, n_y + 1)
    xs = (0.5 * (xe[:-1, None] + xe[1:, None]) + 0.5 * np.diff(xe)[:, None] * g).ravel()
    wx = (0.5 * np.diff(xe)[:, None] * w).ravel()
    ys = (0.5 * (ye[:-1, None] + ye[1:, None]) + 0.5 * np.diff(ye)[:, None] * g).ravel()
    wy = (0.5 * np.diff(ye)[:, None] * w).ravel()
    pts = np.stack(np.meshgrid(xs, ys, indexing="ij"), axis=-1).reshape(-1, 2)
    pts[:, 0] = np.minimum(pts[:, 0], LENGTH * (1 - 1e-12))
    pts[:, 1] = np.minimum(pts[:, 1], height * (1 - 1e-12))
    rho = fluid.probe("rho", pts)
    return float(rho @ np.outer(wx, wy).ravel())


def run(coupling: str, level: int, ahead: float, region_end: str, options: dict):
    sc = scene(coupling, level, ahead, region_end, options)
    h = 0.005 / 2**level
    height = 8 * h  # as in scene()
    sim = Simulation(sc, write=False)
    slab = sim.solids["slab"]
    x_com0 = float(slab.masses @ slab.positions()[:, 0] / slab.masses.sum())
    ahead0 = mass_beyond(sim.background, X0 + THICK, h, height)
    start = time.perf_counter()
    sim.run()
    wall = time.perf_counter() - start
    u = float(slab.masses @ slab.block.q[1][:, 0] / slab.masses.sum())
    x = float(slab.masses @ slab.positions()[:, 0] / slab.masses.sum()) - x_com0
    leak = mass_beyond(sim.background, X0 + THICK + x, h, height) - ahead0
    chamber = P0 / (R * T0) * X0 * height
    return u, x, leak / chamber, wall, sim.step_index


def _rate(prev, now):
    return "" if prev is None else f"{np.log2(abs(prev) / abs(now)):.2f}"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--levels", type=int, default=3)
    ap.add_argument("--first-level", type=int, default=0)
    ap.add_argument("--couplings", default="strong,penalty")
    ap.add_argument("--ahead", type=float, default=0.2, help="p_a / p0 (0.2: 1 bar)")
    ap.add_argument("--region-end", choices=("mid", "face"), default="mid")
    ap.add_argument("--set", action="append", default=[], metavar="coupling.KEY=VALUE")
    ap.add_argument("--out", default=None)
    args = ap.parse_args()
    options = {}
    for item in args.set:
        key, value = item.removeprefix("coupling.").split("=", 1)
        try:
            options[key] = ast.literal_eval(value)
        except (ValueError, SyntaxError):
            options[key] = value
    u_ref, x_ref = (v[-1] for v in reference(np.array([0.0, END]), args.ahead))
    rows = []
    for coupling in args.couplings.split(","):
        prev = (None, None, None)
        for level in range(args.first_level, args.first_level + args.levels):
            u, x, leak, wall, steps = run(coupling, level, args.ahead, args.region_end, options)
            eu, ex = u / u_ref - 1, x / x_ref - 1
            rows.append(f"| {coupling} | {0.005 / 2**level * 1e3:.3g} | {steps} | {u:.3f} | "
                        f"{eu:+.2%} | {_rate(prev[0], eu)} | {x * 1e3:.4f} | {ex:+.2%} | "
                        f"{_rate(prev[1], ex)} | {leak:.2e} | {_rate(prev[2], leak)} | "
                        f"{wall:.1f} |")
            prev = (eu, ex, leak)
            print(rows[-1], flush=True)
    opts = " ".join(f"--set coupling.{k}={v}" for k, v in options.items())
    text = f"""Command: `python benchmarks/free_piston.py --levels {args.levels} --ahead {args.ahead:g} \
--region-end {args.region_end} --couplings {args.couplings} {opts}`; machine: {platform.machine()},
Python {platform.python_version()}, shared (wall times noisy). p_a = {args.ahead:g} p0; reference at
t = {END * 1e3:g} ms: U = {u_ref:.3f} m/s, X = {x_ref * 1e3:.4f} mm. Leak: gas mass gained ahead
of the front face over the run, relative to the chamber's mass.

| coupling | fluid h [mm] | steps | U [m/s] | U error | rate | X [mm] | X error | rate | leak | rate | wall [s] |
|---|---|---|---|---|---|---|---|---|---|---|---|
""" + "\n".join(rows) + "\n"
    if args.out:
        with open(args.out, "w") as fh:
            fh.write(text)
    print(text)


if __name__ == "__main__":
    main()
