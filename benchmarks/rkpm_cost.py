"""Cost of the RKPM solid: build time and time per explicit step (3 passes) by body size.

Run: ``python benchmarks/rkpm_cost.py``; the table goes into docs/verification/rkpm.md.
"""

from __future__ import annotations

import time

from blastfsi.core.config import from_mapping
from blastfsi.core.integrator import GeneralizedAlpha
from blastfsi.core.system import UncoupledSystem
from blastfsi.plugins.materials.config import J2Config
from blastfsi.plugins.materials.model import J2Material
from blastfsi.plugins.rkpm_solid.config import RKPMSolidConfig
from blastfsi.plugins.rkpm_solid.model import RKPMSolid

LEVELS = GeneralizedAlpha().levels   # the step levels of the scene defaults (ρ∞ = 0.5, 3 passes)

MAT = J2Material(J2Config(7800.0, 200e9, 0.3, yield_stress=300e6, hardening_modulus=2e9))


def main():
    print("| nodes | unknowns | integration | build [s] | step [ms] | ms per 1000 nodes |")
    print("|---|---|---|---|---|---|")
    for nx, ny in ((50, 10), (100, 20), (200, 40)):
        for unk in ("nodal", "coefficients"):
            for integ in ("scni", "scni_subcells"):
                t0 = time.perf_counter()
                cfg = from_mapping(RKPMSolidConfig, {
                    "geometry": {"shape": "rectangle", "lower": [0, 0],
                                 "upper": [nx * 1e-3, ny * 1e-3], "spacing": 1e-3},
                    "unknowns": unk, "integration": integ, "initial_velocity": [1.0, 0.0]})
                s = RKPMSolid(cfg, MAT, None, LEVELS)
                build = time.perf_counter() - t0
                system = UncoupledSystem(LEVELS, solids=[s])
                gi = GeneralizedAlpha(0.5, 3)
                dt = s.stable_dt().dt
                gi.step(system, 0.0, dt)
                steps = 10
                t0 = time.perf_counter()
                for k in range(steps):
                    gi.step(system, (k + 1) * dt, dt)
                step = (time.perf_counter() - t0) / steps
                print(f"| {s.n} | {unk} | {integ} | {build:.2f} | {step * 1e3:.1f} | "
                      f"{step * 1e6 / s.n:.2f} |")


if __name__ == "__main__":
    main()
