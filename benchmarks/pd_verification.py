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

import numba
import numpy as np

from blastfsi.core.config import from_mapping
from blastfsi.core.integrator import GeneralizedAlpha, generalized_alpha_levels
from blastfsi.core.system import UncoupledSystem
from blastfsi.core.testing import omega_max
from blastfsi.plugins.materials.config import ElasticConfig
from blastfsi.plugins.materials.model import HypoelasticMaterial
from blastfsi.plugins.pd_solid.config import PDSolidConfig
from blastfsi.plugins.pd_solid.model import PDSolid

LEVELS = GeneralizedAlpha().levels   # the step levels of the scene defaults (ρ∞ = 0.5, 3 passes)

STEEL = ElasticConfig(density=7800.0, youngs_modulus=200e9, poisson_ratio=0.3)


def amplification(wdt, rho=0.5, passes=3, commit_final=True):
    """Spectral radius of one step on ÿ = −ω²y with a history stress s (s = ω² y when exact).

    Mirrors the solid: each pass evaluates the trial stress from the increment (d_α − d_n)/α_f,
    the force from the α-level stress; the committed stress is re-evaluated at d_{n+1}
    (``commit_final``) or kept from the last pass.
    """
    p = generalized_alpha_levels(rho, passes)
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
    return PDSolid(cfg, HypoelasticMaterial(STEEL), None, GeneralizedAlpha(rho_inf).levels)


def run(s, steps, dt, rho_inf=0.5, cb=None):
    integ = GeneralizedAlpha(rho_inf=rho_inf, passes=3)
    system = UncoupledSystem(s.levels, solids=[s])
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


def exactness(samples=20):
    """Worst errors over random jittered clouds: quadratic gradients (interior), linear gradients
    (everywhere), force sum and moment for random states and stresses."""
    from blastfsi.plugins.geometry import cloud as geometry
    from blastfsi.plugins.pd_solid import kernels as K
    from blastfsi.plugins.pd_solid.families import build_families

    h = 0.01
    q_err = l_err = f_err = m_err = 0.0
    for seed in range(samples):
        rng = np.random.default_rng(seed)
        c = geometry.rectangle((0, 0), (0.14, 0.12), h)
        X = c.positions + rng.uniform(-0.3, 0.3, c.positions.shape) * h
        fam = build_families(X, 2.5 * h, "rectangular")
        nd = fam.n_directed
        om0, om = np.empty(nd), np.empty(nd)
        K.kernel_weights_into(X, fam.offsets, fam.neighbors, fam.pair_of, np.zeros(fam.n_pairs),
                              fam.delta, True, om0, om)
        phi, rank = np.empty((nd, 2)), np.empty(len(X), np.int64)
        K.rk_gradient_weights_into(X, c.volumes, fam.offsets, fam.neighbors, om, fam.delta, 2,
                                   np.full((len(X), 2), 1e-6 * fam.delta ** 2), phi, rank)
        a = rng.uniform(-10, 10, 6)
        x, y = X[:, 0] / h, X[:, 1] / h
        p = a[0] + a[1] * x + a[2] * y + a[3] * x * x + a[4] * x * y + a[5] * y * y
        dp = np.column_stack([a[1] + 2 * a[3] * x + a[4] * y, a[2] + a[4] * x + 2 * a[5] * y]) / h
        g = np.empty((len(X), 2, 2))
        K.nodal_gradient_into(np.column_stack([p, x]), c.volumes, fam.offsets, fam.neighbors,
                              phi, g)
        inner = np.all((X > fam.delta + 0.3 * h) & (X < np.array([0.14, 0.12]) - fam.delta
                                                    - 0.3 * h), axis=1)
        q_err = max(q_err, np.abs(g[inner, 0] - dp[inner]).max() / np.abs(dp).max())
        l_err = max(l_err, np.abs(g[:, 1] - [1 / h, 0]).max() * h)
        cloud = geometry.PointCloud(X, c.volumes, h)
        cfg = from_mapping(PDSolidConfig, {"geometry": {"shape": "rectangle", "lower": [0, 0],
                                                        "upper": [0.14, 0.12], "spacing": h}})
        s = PDSolid(cfg, HypoelasticMaterial(STEEL), None, LEVELS, cloud=cloud)
        sig = rng.normal(scale=1e9, size=(s.fam.n_pairs, 3, 3))
        s.forces._hist_old["stress"][...] = sig + np.transpose(sig, (0, 2, 1))
        s.forces._cauchy_old[...] = s.forces._hist_old["stress"]
        d = 0.02 * h * rng.normal(size=s.block.shape)
        s.block.qa[0][...] = d
        f = np.zeros_like(d)
        s.internal_force_into(0.0, 1e-7, f)
        xx = X + d
        tot = np.abs(f).sum()
        f_err = max(f_err, np.abs(f.sum(0)).max() / tot)
        m_err = max(m_err, abs(np.sum(xx[:, 0] * f[:, 1] - xx[:, 1] * f[:, 0])) /
                    (tot * np.abs(xx).max()))
    return q_err, l_err, f_err, m_err


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--only", choices=["amp", "wave", "energy", "dt", "exact"])
    args = ap.parse_args(argv)
    numba.set_num_threads(1)
    todo = [args.only] if args.only else ["exact", "amp", "dt", "energy", "wave"]
    if "exact" in todo:
        q, lin, fs, mo = exactness()
        print("| quantity (20 jittered clouds, jitter ≤ 0.3h) | worst |\n|---|---|")
        print(f"| quadratic gradient, interior, relative | {q:.1e} |")
        print(f"| linear gradient, all points, relative | {lin:.1e} |")
        print(f"| |Σ f| / Σ|f| (random d, random bond stress) | {fs:.1e} |")
        print(f"| |Σ x × f| / (Σ|f| max|x|) | {mo:.1e} |")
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
