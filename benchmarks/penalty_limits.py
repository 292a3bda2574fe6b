"""Where the penalty coupling's time step runs out, explicit and semi-implicit drag.

A steel-like plate (E = 200 GPa, ρ = 7850 kg/m³, h = 1 mm) launched at 5 m/s through still air
in a closed 40 mm box, for 3 µs at fixed Δt, over β and Δt. Each run is classified as stable
(the plate never exceeds its launch speed, nothing non-finite) or unstable (the run stops with
an InstabilityError), next to the dimensionless numbers that set the limits:
Δt C_pen/ρ_f (explicit: ≲ 1.9) and β (c_E Δt/h)² = Δt C_pen/ρ_s (semi-implicit: ≲ 2.5–3.5).
Writes docs/verification/penalty_limits.md. Run: ``python benchmarks/penalty_limits.py``.
"""

from __future__ import annotations

import platform
from pathlib import Path

import numpy as np

from blastfsi.core.errors import InstabilityError
from blastfsi.core.simulation import Simulation
from blastfsi.tools.scenes import plate_scene

ROOT = Path(__file__).resolve().parents[1]

OUT = ROOT / "docs" / "verification" / "penalty_limits.md"
RHO_F = 101325.0 / (287.05 * 288.15)
E, RHO_S, H = 200e9, 7850.0, 1e-3
CASES = [(False, 1.0, 2e-9), (False, 1.0, 5e-9), (False, 1.0, 1e-8), (False, 1.0, 5e-8),
         (True, 1.0, 5e-8), (True, 10.0, 5e-8), (True, 100.0, 2.8e-8), (True, 100.0, 3.5e-8),
         (True, 100.0, 4.2e-8), (True, 100.0, 5e-8), (True, 1000.0, 1e-8),
         (True, 1000.0, 1.2e-8), (True, 1000.0, 2e-8), (True, 1000.0, 5e-8),
         (True, 1e4, 5e-8), (True, 1e5, 5e-8)]


def classify(implicit, beta, dt):
    scene = plate_scene({"type": "penalty", "beta": beta, "implicit_drag": implicit},
                        velocity=(5.0, 0.0), dt=dt, end=3e-6)
    try:
        sim = Simulation(scene, write=False).run()
    except InstabilityError as err:
        return f"unstable at step {err.step}"
    v = np.abs(sim.solids["plate"].block.q[1]).max()
    return "stable" if v <= 5.0 * 1.01 else f"bounded? max |v| = {v:.3g}"


def main():
    rows = []
    for implicit, beta, dt in CASES:
        c_pen = beta * E * dt / H**2
        result = classify(implicit, beta, dt)
        rows.append(f"| {'semi-implicit' if implicit else 'explicit'} | {beta:g} | {dt:.3g} | "
                    f"{dt * c_pen / RHO_F:.3g} | {dt * c_pen / RHO_S:.3g} | {result} |")
        print(rows[-1], flush=True)
    text = f"""# Penalty coupling: where the time step runs out

Command: `python benchmarks/penalty_limits.py`; machine: {platform.machine()}, Python
{platform.python_version()}. Plate and box: `tools/scenes.py` (steel-like plate, h = 1 mm,
launched at 5 m/s in still air, 8×8 quadratic elements, 3 passes, ρ∞ = 0.5), 3 µs.

| drag | β | Δt [s] | Δt C_pen/ρ_f | Δt C_pen/ρ_s = β(c_E Δt/h)² | result |
|---|---|---|---|---|---|
""" + "\n".join(rows) + "\n"
    OUT.write_text(text)
    print(text)


if __name__ == "__main__":
    main()
