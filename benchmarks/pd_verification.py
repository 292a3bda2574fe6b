"""Verification numbers of the PD solid for docs/verification/pd_solid.md.

    python benchmarks/pd_verification.py            # all studies (a few minutes on 2 cores)
    python benchmarks/pd_verification.py --only amp # just the amplification-factor table

Studies: (amp) spectral radius of the 3-pass explicit generalized-α on ÿ = −ω²y, with the stress
evaluated from the final iterate or from the last pass; (wave) P-wave speed error under
refinement; (energy) energy drift of a free vibration; (dt) stable_dt · ω_max from power
iteration.
"""

from __future__ import annotations

import argparse
import time
import types

import numba
import numpy as np

from blastfsi.core.config import from_mapping
from blastfsi.core.integrator import AlphaParameters, GeneralizedAlpha
from blastfsi.core.system import UncoupledSystem
from blastfsi.plugins.materials.config import ElasticConfig
from blastfsi.plugins.materials.model import HypoelasticMaterial
from blastfsi.plugins.pd_solid.config import PDSolidConfig
from blastfsi.plugins.pd_solid.model import PDSolid

STEEL = ElasticConfig(density=7800.0, youngs_modulus=200e9, poisson_ratio=0.3)


def amplification(wdt, rho=0.5, passes=3, commit_final=True):
    """Spectral radius of one step on ÿ = −ω²y with a history stress s (s = ω² y when exact).

    Mirrors the solid: each pass evaluates the trial stress from the increment (d_α − d_n)/α_f,
    the force from the α-level stress; the committed stress is re-evaluated at d_{n+1}
    (``commit_final``) or kept from the last pass.
    """
    p = AlphaParameters.from_rho_inf(rho)
    am, af, g, b = p.alpha_m, p.alpha_f, p.gamma, p.beta
    w2 = wdt * wdt

    def step(state):
        d0, v0, a0, s0 = state
        a = (g - 1) / g * a0
        v = v0
        d = d0 + v0 + 0.5 * ((1 - 2 * b) * a0 + 2 * b * a)
        st = s0
        for _ in range(passes):
            da = d0 + af * (d - d0)
            st = s0 + w2 * (da - d0) / af
            f = -(s0 + af * (st - s0))
            r = a0 + am * (a - a0) - f
            delta = -r / am
            a += delta
            v += g * delta
            d += b * delta
        if commit_final:
            st = s0 + w2 * (d - d0)
        return np.array([d, v, a, st])

    A = np.column_stack([step(e) for e in np.eye(4)])
    return float(np.abs(np.linalg.eigvals(A)).max())


def solid(lower, upper, h, rho_inf=0.5, **kw):
    cfg = from_mapping(PDSolidConfig, {"geometry": {"shape": "rectangle", "lower": list(lower),
                                                    "upper": list(upper), "spacing": h}, **kw})
    return PDSolid(cfg, HypoelasticMaterial(STEEL), None, types.SimpleNamespace(rho_inf=rho_inf))


def run(s, steps, dt, rho_inf=0.5, cb=None):
    system = UncoupledSystem(solids=[s])
    integ = GeneralizedAlpha(rho_inf=rho_inf, passes=3)
    t = 0.0
    for k in range(steps):
        integ.step(system, t, dt)
        t += dt
        s.check(k, t, dt)
        if cb:
            cb(k, t)


def kinetic(s):
    return 0.5 * float(np.sum(s.masses[:, None] * s.block.q[1] ** 2))


def wave_error(h, width=0.008, length=0.16, rows=8, **kw):
    x0 = length / 2
    s = solid((0, 0), (length, rows * h), h, **kw,
              initial_velocity=lambda X: np.column_stack(
                  [np.exp(-((X[:, 0] - x0) / width) ** 2), np.zeros(len(X))]),
              prescribed_velocity=[{"lower": [-1, -1], "upper": [1, 1], "velocity": [0, 0],
                                    "components": [1]}])
    c, dt = s.wave_speed(), s.stable_dt().dt
    n1 = int(round(1.5 * width / c / dt))
    n2 = n1 + int(round(0.035 / c / dt))
    X = s.reference_positions[:, 0]
    right = X > x0
    rec = {}

    def cb(k, t):
        if k + 1 in (n1, n2):
            e = s.masses * s.block.q[1][:, 0] ** 2
            rec[k + 1] = (t, np.sum(e[right] * X[right]) / np.sum(e[right]))

    run(s, n2, dt, cb=cb)
    (ta, xa), (tb, xb) = rec[n1], rec[n2]
    return (xb - xa) / (tb - ta) / c - 1.0


def energy_drift(update, steps=2000, rho_inf=0.5, dt_factor=1.0):
    L, W, h = 0.02, 0.006, 1e-3
    s = solid((0, 0), (L, W), h, rho_inf=rho_inf, update=update,
              initial_velocity=lambda X: np.column_stack(
                  [np.cos(np.pi * X[:, 0] / L), np.zeros(len(X))]))
    e0 = kinetic(s)
    dev = []
    run(s, steps, dt_factor * s.stable_dt().dt, rho_inf,
        cb=lambda k, t: dev.append((kinetic(s) + s.strain_energy()) / e0 - 1))
    return float(np.max(np.abs(dev))), float(dev[-1])


def omega_max(s, iters=150):
    rng = np.random.default_rng(0)
    w = rng.normal(size=s.block.shape)
    w /= np.linalg.norm(w)
    out = np.zeros_like(w)
    eps = 1e-6 * s.spacing
    lam = 0.0
    for _ in range(iters):
        s.block.qa[0][...] = eps * w
        s.internal_force_into(0.0, 1e-8, out)
        fp = out.copy()
        s.block.qa[0][...] = -eps * w
        s.internal_force_into(0.0, 1e-8, out)
        aw = -(fp - out) / (2 * eps) / s.masses[:, None]
        lam = float(np.vdot(w, aw))
        w = aw / np.linalg.norm(aw)
    s.block.qa[0][...] = 0.0
    return np.sqrt(lam)


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--only", choices=["amp", "wave", "energy", "dt"])
    args = ap.parse_args(argv)
    numba.set_num_threads(1)
    todo = [args.only] if args.only else ["amp", "dt", "energy", "wave"]
    if "amp" in todo:
        print("| ω·Δt | final-iterate commit | last-pass commit |\n|---|---|---|")
        for wdt in (0.3, 0.5, 0.7, 0.9, 1.0, 1.1, 1.15, 1.2, 1.5):
            print(f"| {wdt} | {amplification(wdt):.5f} | "
                  f"{amplification(wdt, commit_final=False):.5f} |")
    if "dt" in todo:
        print("\n| variant | ω_max [1/s] | stable_dt [s] | stable_dt·ω_max |\n|---|---|---|---|")
        for name, kw in [("SL, rectangular, order 2", {}),
                         ("TL", {"update": "total_lagrangian"}),
                         ("SL, circular", {"support": "circular"}),
                         ("SL, order 1", {"rk_order": 1}),
                         ("SL, δ = 3.5h", {"horizon_factor": 3.5}),
                         ("bond-based PMB", {"model": "bond_based"})]:
            s = solid((0, 0), (0.012, 0.008), 1e-3, **kw)
            w = omega_max(s)
            print(f"| {name} | {w:.4g} | {s.stable_dt().dt:.4g} | {s.stable_dt().dt * w:.3f} |")
    if "energy" in todo:
        print("\n| update | ρ∞ | Δt / stable_dt | max |ΔE|/E₀ over 2000 steps | final |\n"
              "|---|---|---|---|---|")
        for update in ("semi_lagrangian", "total_lagrangian"):
            for rho, fac in ((0.5, 1.0), (0.5, 0.5), (1.0, 1.0)):
                t = time.time()
                try:
                    mx, fin = energy_drift(update, rho_inf=rho, dt_factor=fac)
                    print(f"| {update} | {rho} | {fac} | {mx:.2e} | {fin:+.2e} |")
                except Exception as err:  # report an unstable combination as such
                    print(f"| {update} | {rho} | {fac} | unstable: {type(err).__name__} | – |")
    if "wave" in todo:
        print("\n| h [mm] | pulse width / h | c_measured / c_p − 1 |\n|---|---|---|")
        for h in (2e-3, 1e-3, 0.5e-3):
            print(f"| {h * 1e3:g} | {0.008 / h:g} | {wave_error(h):+.4f} |")
        print("\n| variant (h = 1 mm) | c_measured / c_p − 1 |\n|---|---|")
        for name, kw in [("TL", {"update": "total_lagrangian"}),
                         ("circular support", {"support": "circular"}),
                         ("rk_order 1", {"rk_order": 1})]:
            print(f"| {name} | {wave_error(1e-3, **kw):+.4f} |")


if __name__ == "__main__":
    main()
