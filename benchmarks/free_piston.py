"""Free piston: a slab in a gas channel, pushed by high-pressure gas, against the closed form.

A slab (x ∈ [0.10, 0.11] m, full channel height, ρ_s = 50 kg/m³ so M = 0.5 kg/m²) separates gas at
p0 = 5 bar (left) from gas at p_a = 1 bar (right), both at rest at T0 = 288.15 K. Until waves
return from the channel ends the slab moves as a free piston between two simple waves, whose
face pressures follow from the Riemann invariants (exact for the rarefaction; for the
compression side exact until its shock forms, after which the error is third order in the weak
shock's strength):

    M du/dt = p0 (1 − (γ−1)u/(2c0))^(2γ/(γ−1)) − p_a (1 + (γ−1)u/(2c_a))^(2γ/(γ−1)).

scipy's solve_ivp integrates that reference to 1e-10. Each coupling runs at three resolutions
(fluid h = 5, 2.5, 1.25 mm; solid h_s = h/2); the table gives the slab's centre-of-mass velocity
error (max over t ≤ T) and the observed rate. Writes docs/verification/free_piston.md.

Run: ``python benchmarks/free_piston.py [--levels 3] [--background fv_fluid]``; the finite-volume
background (one cell per IGA element) writes its table into docs/verification/fv_fluid.md.
"""

from __future__ import annotations

import argparse
import platform
import time
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

from blastfsi.core.scene import Scene
from blastfsi.core.simulation import Simulation

GAMMA, R, T0 = 1.4, 287.05, 288.15
P0, PA = 5e5, 1e5
RHO_S, E_S = 50.0, 5e7
X0, THICK, LENGTH = 0.10, 0.01, 0.3
END = 3e-4
OUT = Path(__file__).resolve().parents[1] / "docs" / "verification" / "free_piston.md"


def reference(times):
    c = np.sqrt(GAMMA * R * T0)
    k = 2 * GAMMA / (GAMMA - 1)
    mass = RHO_S * THICK

    def rhs(t, y):
        u = y[0]
        return [(P0 * (1 - (GAMMA - 1) * u / (2 * c)) ** k
                 - PA * (1 + (GAMMA - 1) * u / (2 * c)) ** k) / mass]

    sol = solve_ivp(rhs, (0, times[-1]), [0.0], t_eval=times, rtol=1e-10, atol=1e-12)
    return sol.y[0]


def scene(coupling: str, level: int, background: str = "iga_fluid") -> Scene:
    h = 0.005 / 2**level
    height = 4 * h * 2  # a strip of a few elements: 1D-like, with slip walls on all sides
    hs = h / 2
    dt = 0.4 * hs / np.sqrt(E_S / RHO_S)
    grid = "elements" if background == "iga_fluid" else "cells"
    return Scene.from_dict({
        "name": f"piston_{coupling}_{level}",
        "background": {"type": background, "lower": [0.0, 0.0], "upper": [LENGTH, height],
                       grid: [int(round(LENGTH / h)), int(round(height / h))],
                       "ambient": {"p": PA, "T": T0},
                       "regions": [{"shape": "rectangle", "lower": [0.0, 0.0],
                                    "upper": [X0 + THICK / 2, height], "p": P0, "T": T0}],
                       "boundaries": {"left": "slip", "right": "slip", "bottom": "slip",
                                      "top": "slip"}},
        "bodies": [{"name": "slab",
                    "solid": {"type": "pd", "geometry": {
                        "shape": "rectangle", "lower": [X0, 0.0],
                        "upper": [X0 + THICK, height], "spacing": hs}},
                    "material": {"type": "elastic", "density": RHO_S, "youngs_modulus": E_S,
                                 "poisson_ratio": 0.3}}],
        "coupling": {"type": coupling},
        "time": {"end": END, "dt": dt},
        "output": {"fields": False}})


def run(coupling: str, level: int, background: str = "iga_fluid"):
    sim = Simulation(scene(coupling, level, background), write=False)
    times, speeds = [0.0], [0.0]
    start = time.perf_counter()
    while not sim.done():
        sim.advance()
        slab = sim.solids["slab"]
        times.append(sim.t)
        speeds.append(float(slab.masses @ slab.block.q[1][:, 0] / slab.masses.sum()))
    wall = time.perf_counter() - start
    times, speeds = np.array(times), np.array(speeds)
    error = np.abs(speeds - reference(times)).max()
    return error, wall, sim.step_index, speeds[-1]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--levels", type=int, default=3)
    ap.add_argument("--couplings", default="strong,penalty,damaged_penalty")
    ap.add_argument("--background", default="iga_fluid", choices=("iga_fluid", "fv_fluid"))
    args = ap.parse_args()
    u_end = reference(np.array([0.0, END]))[-1]
    rows = []
    for coupling in args.couplings.split(","):
        if coupling == "damaged_penalty":
            continue  # no damage model on the slab: identical to the penalty
        errors = []
        for level in range(args.levels):
            err, wall, steps, u = run(coupling, level, args.background)
            errors.append(err)
            rate = "" if level == 0 else f"{np.log2(errors[-2] / err):.2f}"
            rows.append(f"| {coupling} | {0.005 / 2**level * 1e3:.3g} | {steps} | {u:.3f} | "
                        f"{err:.3e} | {err / u_end:.2%} | {rate} | {wall:.1f} |")
            print(rows[-1], flush=True)
    table = ("| coupling | fluid h [mm] | steps | end speed [m/s] | max error [m/s] | rel. | rate "
             "| wall [s] |\n|---|---|---|---|---|---|---|---|\n" + "\n".join(rows) + "\n")
    command = (f"python benchmarks/free_piston.py --levels {args.levels}"
               + ("" if args.background == "iga_fluid" else f" --background {args.background} "
                  f"--couplings {args.couplings}"))
    if args.background != "iga_fluid":
        from fv_fluid_verification import FV_DOC, write_block

        write_block(FV_DOC, "free_piston", f"Command: `{command}`; machine: {platform.machine()}, "
                    f"Python {platform.python_version()}.\n\n" + table)
        print(table)
        return
    text = f"""# Free piston: slab velocity against the closed form

Command: `{command}`; machine: {platform.machine()},
Python {platform.python_version()}. Set-up and reference: the module docstring of
`benchmarks/free_piston.py` (p0 = 5 bar behind, 1 bar ahead, M = 0.5 kg/m², end {END * 1e3:g} ms).
The reference slab speed at the end is {u_end:.3f} m/s. The error is the largest difference of the
slab's centre-of-mass velocity from the reference over the run.

""" + table
    OUT.write_text(text)
    print(text)


if __name__ == "__main__":
    main()
