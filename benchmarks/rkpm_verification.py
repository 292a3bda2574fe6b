"""Measure the RKPM solid's verification numbers and print markdown tables.

Run: ``python benchmarks/rkpm_verification.py [--quick]`` (about 2 minutes; ``--quick`` skips the
finest cantilever). The numbers go into docs/verification/rkpm.md.
"""

from __future__ import annotations

import sys
import time

import numpy as np
import scipy.linalg
import scipy.sparse
import scipy.sparse.linalg
from rkpm_references import q4_frequencies, rkpm_spectrum

from blastfsi.core.config import from_mapping
from blastfsi.core.integrator import GeneralizedAlpha
from blastfsi.core.system import UncoupledSystem
from blastfsi.plugins.materials.config import ElasticConfig
from blastfsi.plugins.materials.model import HypoelasticMaterial
from blastfsi.plugins.rkpm_solid.config import RKPMSolidConfig
from blastfsi.plugins.rkpm_solid.model import RKPMSolid
from blastfsi.plugins.rkpm_solid.statics import solve_linear_static

LEVELS = GeneralizedAlpha().levels   # the step levels of the scene defaults (ρ∞ = 0.5, 3 passes)

STEEL = HypoelasticMaterial(ElasticConfig(7800.0, 200e9, 0.3))


def solid(lower, upper, h, material=STEEL, levels=LEVELS, **opts):
    table = {"geometry": {"shape": "rectangle", "lower": list(lower), "upper": list(upper),
                          "spacing": h}, **opts}
    return RKPMSolid(from_mapping(RKPMSolidConfig, table), material, None, levels)


def patch_error(integration, basis):
    s = solid((0, 0), (1.0, 0.6), 0.1, integration=integration, basis=basis, jitter=0.35, seed=3)
    X = s.reference_positions
    G = np.array([[1e-3, 2e-3], [-1.5e-3, 5e-4]])
    g = np.array([1e-4, -2e-4]) + X @ G.T
    eps = 0.5 * (G + G.T)
    sig = STEEL.lam * np.trace(eps) * np.eye(2) + 2 * STEEL.mu * eps
    f = s.boundary_force(lambda p, n: n @ sig.T).ravel()
    K = s.linear_stiffness()
    fixed = np.array([0, 1, 2 * (s.n - 1) + 1])
    free = np.setdiff1d(np.arange(2 * s.n), fixed)
    d = np.zeros(2 * s.n)
    d[fixed] = g.ravel()[fixed]
    d[free] = scipy.sparse.linalg.spsolve(K[free][:, free].tocsc(),
                                          f[free] - K[free][:, fixed] @ d[fixed])
    return np.max(np.abs(d - g.ravel())) / np.max(np.abs(g))


def bar_run(h, integration, rho_inf=0.5, steps=2000, L=0.2):
    integ = GeneralizedAlpha(rho_inf, 3)
    s = solid((0, 0), (L, 2 * h), h, integration=integration, levels=integ.levels,
              prescribed_velocity=[{"lower": [-1, -1], "upper": [1, 1],
                                    "velocity": [0.0, 0.0], "components": [1]}],
              initial_velocity=lambda X: np.column_stack([np.cos(np.pi * X[:, 0] / L),
                                                          0 * X[:, 0]]))
    system = UncoupledSystem(integ.levels, solids=[s])
    dt = s.stable_dt().dt
    end = int(np.argmin(s.reference_positions[:, 0]))
    e0 = s.kinetic_energy()
    u, en = [], []
    t = 0.0
    t0 = time.perf_counter()
    for _ in range(steps):
        integ.step(system, t, dt)
        t += dt
        u.append(s.block.q[0][end, 0])
        en.append(s.kinetic_energy() + s.strain_energy())
    wall = time.perf_counter() - t0
    u, en = np.array(u), np.array(en)
    ts = dt * np.arange(1, steps + 1)
    z = np.nonzero(np.sign(u[1:]) != np.sign(u[:-1]))[0]
    tz = ts[z] - u[z] * dt / (u[z + 1] - u[z])
    c = (np.pi / np.mean(np.diff(tz))) * L / np.pi
    return c / STEEL.wave_speed() - 1, np.max(np.abs(en / e0 - 1)), s.n, wall


# ---- cantilever (Timoshenko & Goodier, plane strain via E', ν'), L = 48, D = 12, P = 1000
E_C, NU_C, P_C, L_C, D_C = 3e7, 0.3, 1000.0, 48.0, 12.0
I_C = D_C**3 / 12


def cant_exact(p):
    ep, nup = E_C / (1 - NU_C**2), NU_C / (1 - NU_C)
    x, y = p[:, 0], p[:, 1]
    ux = -P_C * y / (6 * ep * I_C) * ((6 * L_C - 3 * x) * x + (2 + nup) * (y**2 - D_C**2 / 4))
    uy = P_C / (6 * ep * I_C) * (3 * nup * y**2 * (L_C - x) + (4 + 5 * nup) * D_C**2 * x / 4
                                 + (3 * L_C - x) * x**2)
    return np.column_stack([ux, uy])


def cant_strain(p):
    ep, nup = E_C / (1 - NU_C**2), NU_C / (1 - NU_C)
    x, y = p[:, 0], p[:, 1]
    exx = -P_C * (L_C - x) * y / (ep * I_C)
    eyy = nup * P_C * (L_C - x) * y / (ep * I_C)
    gxy = P_C * (1 + nup) / (ep * I_C) * (D_C**2 / 4 - y**2)
    return np.column_stack([exx, eyy, gxy])


def cantilever(n, integration, basis="linear", jitter=0.0):
    mat = HypoelasticMaterial(ElasticConfig(1.0, E_C, NU_C))
    t0 = time.perf_counter()
    s = solid((0, -D_C / 2), (L_C, D_C / 2), D_C / n, material=mat, integration=integration,
              basis=basis, jitter=jitter, seed=1)

    def traction(p, nrm):
        out = np.zeros_like(p)
        right = nrm[:, 0] > 0.5
        out[right, 1] = P_C / (2 * I_C) * (D_C**2 / 4 - p[right, 1] ** 2)
        return out

    ys = np.unique(np.round(s.node_cells.centroids()[:, 1], 12))
    clamp = np.column_stack([np.zeros_like(ys), ys])
    d = solve_linear_static(s, traction, clamp, cant_exact(clamp))
    wall = time.perf_counter() - t0
    u, ue = s.interpolate(d), cant_exact(s.reference_positions)
    l2 = np.sqrt(np.sum(s.volumes[:, None] * (u - ue) ** 2) / np.sum(s.volumes[:, None] * ue**2))
    rows = np.repeat(np.arange(s.n_cells), np.diff(s._g_off))
    bx = scipy.sparse.csr_matrix((s._grad[:, 0], (rows, s._g_nbr)), shape=(s.n_cells, s.n))
    by = scipy.sparse.csr_matrix((s._grad[:, 1], (rows, s._g_nbr)), shape=(s.n_cells, s.n))
    eh = np.column_stack([bx @ d[:, 0], by @ d[:, 1], by @ d[:, 0] + bx @ d[:, 1]])
    ee = cant_strain(s.cells.centroids())
    lam, mu = mat.lam, mat.mu
    C = np.array([[lam + 2 * mu, lam, 0], [lam, lam + 2 * mu, 0], [0, 0, mu]])
    en = lambda e: np.sum(s.area * np.einsum("ci,ij,cj->c", e, C, e))  # noqa: E731
    tip = (s.shape_matrix(np.array([[L_C, 0.0]])) @ d)[0, 1]
    tip_ex = cant_exact(np.array([[L_C, 0.0]]))[0, 1]
    return l2, np.sqrt(en(eh - ee) / en(ee)), abs(tip - tip_ex) / abs(tip_ex), s.n, wall


def main():
    quick = "--quick" in sys.argv
    print("### Patch test on jittered nodes (±0.35h), 10 × 6 nodes, relative max error\n")
    print("| integration | linear basis | quadratic basis |")
    print("|---|---|---|")
    for integ in ("scni", "scni_subcells"):
        print(f"| {integ} | {patch_error(integ, 'linear'):.1e} "
              f"| {patch_error(integ, 'quadratic'):.1e} |")

    print("\n### Free 1 m × 0.6 m plate, h = 0.1 m: zero modes and lowest elastic ω [krad/s]\n")
    ref = q4_frequencies(STEEL, 0.05, 3)
    print("Q4 reference (h = 0.05 m, 2×2 Gauss, lumped): "
          f"{', '.join(f'{w / 1e3:.2f}' for w in ref)}\n")
    print("| unknowns | integration | support | zero modes | ω₄..ω₆ | ω_max [krad/s] "
          "| 2/ω_max ÷ (h/c_p) |")
    print("|---|---|---|---|---|---|---|")
    for unk in ("nodal", "coefficients"):
        for integ in ("scni", "scni_subcells"):
            for sup in (2.0, 2.5):
                s = solid((0, 0), (1.0, 0.6), 0.1, unknowns=unk, integration=integ,
                          support_factor=sup)
                w = rkpm_spectrum(s)
                zero = int((np.abs(w) < 1e-6 * w[-1]).sum())
                print(f"| {unk} | {integ} | {sup}h | {zero} | "
                      f"{', '.join(f'{x / 1e3:.2f}' for x in w[3:6])} | {w[-1] / 1e3:.0f} | "
                      f"{2 / w[-1] / (0.1 / STEEL.wave_speed()):.2f} |")

    print("\n### Free–free bar in uniaxial strain (L = 0.2 m, 2 node rows), 2000 steps at the "
          "default step\n")
    print("| h [m] | integration | ρ∞ | c_h/c_p − 1 | max abs(E/E0 − 1) | nodes | wall [s] |")
    print("|---|---|---|---|---|---|---|")
    for h in (0.01, 0.005):
        for integ in ("scni", "scni_subcells"):
            for rho in (0.5, 1.0):
                dc, de, n, wall = bar_run(h, integ, rho)
                print(f"| {h} | {integ} | {rho} | {dc:+.2e} | {de:.2e} | {n} | {wall:.2f} |")

    print("\n### Cantilever (L = 48, D = 12, P = 1000, E = 3e7, ν = 0.3, plane strain)\n")
    print("| integration | basis | jitter | rows n | nodes | L2 error | rate | energy error | "
          "rate | tip error | wall [s] |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    ns = (4, 8, 16) if quick else (4, 8, 16, 32)
    for integ, basis, jit in (("scni", "linear", 0.0), ("scni_subcells", "linear", 0.0),
                              ("scni_subcells", "quadratic", 0.0),
                              ("scni_subcells", "linear", 0.3)):
        prev = None
        for n in ns:
            l2, en, tip, nn, wall = cantilever(n, integ, basis, jit)
            r1 = "—" if prev is None else f"{np.log2(prev[0] / l2):.2f}"
            r2 = "—" if prev is None else f"{np.log2(prev[1] / en):.2f}"
            print(f"| {integ} | {basis} | {jit} | {n} | {nn} | {l2:.3e} | {r1} | {en:.3e} | {r2} | "
                  f"{tip:.2e} | {wall:.1f} |")
            prev = (l2, en)


if __name__ == "__main__":
    main()
