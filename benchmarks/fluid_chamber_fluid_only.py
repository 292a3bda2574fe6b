"""Fluid-only chamber detonation (SCENES.md §1 without the bar) at a fixed time step.

    python benchmarks/fluid_chamber_fluid_only.py N DT T_END
    e.g.  python benchmarks/fluid_chamber_fluid_only.py 40 5e-7 1.5e-3   (about 6 min)

Prints every 200 steps: stable-dt estimate, the two paper probes and the mass/energy drift.
"""
import sys
import time

sys.path.insert(0, __import__('os').path.dirname(__file__))
from fluid_residual import scene

from blastfsi.core.integrator import GeneralizedAlpha
from blastfsi.core.simulation import build_background
from blastfsi.core.system import UncoupledSystem

LEVELS = GeneralizedAlpha().levels   # the step levels of the scene defaults (ρ∞ = 0.5, 3 passes)

n = int(sys.argv[1])
dt = float(sys.argv[2])
tend = float(sys.argv[3])
f = build_background("iga_fluid", scene(n, 2, "direct", "yzb"), LEVELS)
s = UncoupledSystem(LEVELS, background=f)
integ = GeneralizedAlpha()
t = 0
k = 0
t0 = time.time()
m0 = f.integrals()
while t < tend * (1 - 1e-12):
    h = min(dt, tend - t)
    integ.step(s, t, h)
    t += h
    k += 1
    f.check(k, t, h)
    if k % 200 == 0:
        m = f.integrals()
        print(f"t={t:.3g} stable dt={f.stable_dt().dt:.3g} "
              f"p_charge={f.probe('p', [[0.05, 0.1]])[0]:.3g} "
              f"p_wall={f.probe('p', [[0.2, 0.1]])[0]:.3g} "
              f"mass drift {m['mass'] / m0['mass'] - 1:.2e} "
              f"energy {m['energy'] / m0['energy'] - 1:.2e}", flush=True)
print("done", k, "steps wall", time.time()-t0)
