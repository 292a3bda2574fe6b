"""Accuracy of the closed-form direct τ against a 40-digit eigendecomposition.

    python benchmarks/fluid_tau_accuracy.py [--states 200]

M_Y^(−1/2) z for the Euler SUPG matrix M_Y = g₁B₁² + g₂B₂² + (4/Δt²) I (B_i = A0⁻¹A_i) on air
states from 1e4 to 1e7 Pa, 200 to 3000 K, |u| up to 800 m/s (every fifth at rest: coinciding
eigenvalues), element sizes 1 mm to 0.1 m with aspect ratio up to 3 and time steps 0.1 to 2
times the CFL-0.5 step. Error per component relative to (|M^(−1/2)| |z|)_r; printed for the
kernel (:func:`tau_kernels.euler_tau_apply_into`) and the numpy twin (Schur square root).
"""

from __future__ import annotations

import argparse

import mpmath as mp
import numpy as np

from blastfsi.plugins.iga_fluid import reference as R
from blastfsi.plugins.iga_fluid import tau_kernels as T
from blastfsi.plugins.iga_fluid.gas import IdealGas


def exact_inv_sqrt(m: np.ndarray, digits: int = 40) -> np.ndarray:
    """M^(−1/2) = V Λ^(−1/2) V⁻¹ in ``digits``-digit arithmetic."""
    with mp.workdps(digits):
        lam, vec = mp.eig(mp.matrix(m.tolist()))
        x = vec * mp.diag([1 / mp.sqrt(v) for v in lam]) * mp.inverse(vec)
        return np.array([[float(mp.re(x[i, j])) for j in range(4)] for i in range(4)])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--states", type=int, default=200)
    args = ap.parse_args()
    gas = IdealGas()
    rng = np.random.default_rng(0)
    worst = {"kernel": 0.0, "Schur twin": 0.0}
    out, twin = np.empty(4), np.empty(4)
    for i in range(args.states):
        y = np.array([rng.uniform(1e4, 1e7), rng.uniform(-800, 800), rng.uniform(-800, 800),
                      rng.uniform(200, 3000)])
        if i % 5 == 0:
            y[1:3] = 0.0
        th = np.empty((1, 7))
        gas.thermo_into(y[:1], y[3:], th)
        th = th[0]
        h = rng.uniform(1e-3, 1e-1)
        g0 = 4.0 / h ** 2
        g1 = g0 if i % 3 == 0 else 4.0 / (h * rng.uniform(1 / 3, 3)) ** 2
        dt = 0.5 * h / (np.hypot(y[1], y[2]) + th[6]) * rng.uniform(0.1, 2.0)
        z = rng.normal(size=4) * [1e3, 1.0, 1.0, 1e-1]
        a0, a1, a2 = (m[0] for m in R.euler_matrices(y[None], th[None]))
        b1, b2 = np.linalg.solve(a0, a1), np.linalg.solve(a0, a2)
        m = g0 * b1 @ b1 + g1 * b2 @ b2 + 4.0 / dt ** 2 * np.eye(4)
        x = exact_inv_sqrt(m)
        exact, scale = x @ z, np.abs(x) @ np.abs(z)
        T.euler_tau_apply_into(y, th, g0, g1, 4.0 / dt ** 2, z, out)
        R.euler_tau_apply_into(y, th, g0, g1, 4.0 / dt ** 2, z, twin)
        worst["kernel"] = max(worst["kernel"], float(np.max(np.abs(out - exact) / scale)))
        worst["Schur twin"] = max(worst["Schur twin"], float(np.max(np.abs(twin - exact) / scale)))
    for name, err in worst.items():
        print(f"{name}: largest componentwise error {err:.2e} over {args.states} states")


if __name__ == "__main__":
    main()
