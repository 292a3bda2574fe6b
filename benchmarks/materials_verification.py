"""Measure the materials plugin's verification numbers and print them as markdown tables.

Run: ``python benchmarks/materials_verification.py`` (a few seconds). The numbers go into
docs/verification/materials.md.
"""

from __future__ import annotations

import time

import numpy as np
import scipy.linalg
import scipy.optimize

from blastfsi.plugins.materials.config import ElasticConfig, J2Config
from blastfsi.plugins.materials.model import HypoelasticMaterial, J2Material

STEEL = dict(density=7800.0, youngs_modulus=200e9, poisson_ratio=0.3)


def run(m, L, dt, steps, hist):
    new = {k: v.copy() for k, v in hist.items()}
    out = np.zeros((L.shape[0], 3, 3))
    for _ in range(steps):
        m.update_stress_into(L, dt, hist, new, out)
        hist, new = new, hist
    return hist, out


def uniaxial(m, sy, n_steps, deps):
    hist = m.initial_history(1)
    new = {k: v.copy() for k, v in hist.items()}
    out = np.zeros((1, 3, 3))
    L = np.array([[[deps / 1e-7, 0.0], [0.0, 0.0]]])
    g, kb = m.mu, m.bulk_modulus
    err = 0.0
    for k in range(n_steps):
        m.update_stress_into(L, 1e-7, hist, new, out)
        hist, new = new, hist
        e = (k + 1) * deps
        if 2 * g * e <= sy(0.0):
            q = 2 * g * e
        else:
            ep = scipy.optimize.brentq(lambda x, e=e: sy(x) - (2 * g * e - 3 * g * x), 0, e,
                                       xtol=1e-16, rtol=1e-15)
            q = sy(ep)
        a11 = kb * e + 2 * q / 3
        err = max(err, abs(out[0, 0, 0] - a11) / abs(a11))
    return err


def main():
    print("## J2 under plane-strain uniaxial strain (ε up to 1e-2, Δε per step as listed)\n")
    print("| hardening | Δε per step | max relative error of σ11 |")
    print("|---|---|---|")
    lin = J2Material(J2Config(**STEEL, yield_stress=300e6, hardening_modulus=2e9))
    sat = J2Material(J2Config(**STEEL, yield_stress=300e6, hardening_modulus=1e9,
                              saturation_stress=500e6, saturation_rate=20.0))
    for name, m, sy in (("linear H = 2 GPa", lin, lambda e: 300e6 + 2e9 * e),
                        ("saturation 300→500 MPa, δ = 20, H = 1 GPa", sat,
                         lambda e: 300e6 + 200e6 * (1 - np.exp(-20 * e)) + 1e9 * e)):
        for deps in (1e-4, 1e-3):
            print(f"| {name} | {deps:g} | {uniaxial(m, sy, int(round(1e-2 / deps)), deps):.2e} |")

    print("\n## Objectivity: 90° rigid rotation about e3 in 1000 increments\n")
    el = HypoelasticMaterial(ElasticConfig(**STEEL))
    s0 = np.array([[120e6, 35e6, 0.0], [35e6, -60e6, 0.0], [0.0, 0.0, 25e6]])
    r90 = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    print("| material | rel. error of σ vs R σ0 Rᵀ | spurious stress / E (unstressed) |"
          " max abs(RᵀR − I) |")
    print("|---|---|---|---|")
    for name, m in (("elastic", el), ("j2 linear", lin)):
        hist = m.initial_history(2)
        hist["stress"][0] = s0
        rate = 0.5 * np.pi / 1e-3
        L = np.repeat(np.array([[[0.0, -rate], [rate, 0.0]]]), 2, axis=0)
        hist, out = run(m, L, 1e-6, 1000, hist)
        e1 = np.max(np.abs(out[0] - r90 @ s0 @ r90.T)) / np.max(np.abs(s0))
        e2 = np.max(np.abs(out[1])) / m.youngs_modulus
        r = hist["rotation"]
        e3 = np.max(np.abs(r.transpose(0, 2, 1) @ r - np.eye(3)))
        print(f"| {name} | {e1:.2e} | {e2:.2e} | {e3:.2e} |")
    theta = 0.5 * np.pi / 1000
    k = np.array([[0, -1.0, 0], [1.0, 0, 0], [0, 0, 0]])
    q_bad = np.eye(3) + np.sin(theta) * k - (1 - np.cos(theta)) * k @ k
    r_bad = np.linalg.matrix_power(q_bad, 1000)
    s_bad = r_bad @ s0 @ r_bad.T
    print(f"| (flipped Rodrigues sign, same 1000 increments) | "
          f"{np.max(np.abs(s_bad - r90 @ s0 @ r90.T)) / np.max(np.abs(s0)):.2e} | — | "
          f"{np.max(np.abs(r_bad.T @ r_bad - np.eye(3))):.2e} |")

    print("\n## (V, R) against the polar decomposition of F = exp(L), constant L\n")
    print("| steps | max error of R and V | observed order |")
    print("|---|---|---|")
    L = np.array([[0.3, -1.0], [0.6, -0.1]])
    rx, vx = scipy.linalg.polar(scipy.linalg.expm(np.pad(L, ((0, 1), (0, 1)))), side="left")
    prev = None
    for n in (250, 500, 1000, 2000):
        hist, _ = run(el, L[None], 1.0 / n, n, el.initial_history(1))
        err = max(np.max(np.abs(hist["rotation"][0] - rx)), np.max(np.abs(hist["stretch"][0] - vx)))
        order = "—" if prev is None else f"{np.log2(prev / err):.3f}"
        print(f"| {n} | {err:.3e} | {order} |")
        prev = err

    print("\n## Kernel throughput (one call over n points, after compilation)\n")
    print("| material | n | time per call | points per second |")
    print("|---|---|---|---|")
    rng = np.random.default_rng(0)
    for name, m in (("elastic", el), ("j2 linear", lin)):
        n = 200_000
        hist = m.initial_history(n)
        new = m.initial_history(n)
        out = np.zeros((n, 3, 3))
        Lr = rng.normal(size=(n, 2, 2)) * 1e3
        m.update_stress_into(Lr, 1e-6, hist, new, out)
        t0 = time.perf_counter()
        reps = 5
        for _ in range(reps):
            m.update_stress_into(Lr, 1e-6, hist, new, out)
        t = (time.perf_counter() - t0) / reps
        print(f"| {name} | {n} | {t * 1e3:.1f} ms | {n / t:.2e} |")


if __name__ == "__main__":
    main()
