"""Integrator verification tables: order of accuracy, amplification at large ω·dt, passes needed.

Writes docs/verification/integrator.md. Run: ``python benchmarks/integrator_stability.py``.
"""

from __future__ import annotations

import platform
from pathlib import Path

import numpy as np

from blastfsi.core.integrator import GeneralizedAlpha
from blastfsi.core.odes import FirstOrderODE, SecondOrderODE, amplification_matrix, spectral_radius

ROT = np.array([[0.0, -1.0], [1.0, 0.0]])
OUT = Path(__file__).resolve().parents[1] / "docs" / "verification" / "integrator.md"


def order_table():
    dts = np.array([0.1, 0.05, 0.025, 0.0125])
    rows = []
    cases = {
        "decay ẏ=−y (first order)": (lambda f: FirstOrderODE([[-1.0]], [1.0], f),
                                     lambda q: abs(q[0][0, 0] - np.exp(-1.0))),
        "oscillator ẏ=iy (first-order form)": (
            lambda f: FirstOrderODE(ROT, [1.0, 0.0], f),
            lambda q: np.linalg.norm(q[0][0] - [np.cos(1.0), np.sin(1.0)])),
        "oscillator ẍ=−x (second-order block)": (
            lambda f: SecondOrderODE(1.0, 0.0, 1.0, 1.0, 0.0, f),
            lambda q: abs(q[0][0, 0] - np.cos(1.0))),
    }
    for name, (make, err) in cases.items():
        for full, passes, label in [(False, 3, "mass-only LHS, 3 passes"),
                                    (True, 1, "full tangent, 1 pass")]:
            errors = []
            for dt in dts:
                s = make(full)
                integ = GeneralizedAlpha(0.5, passes)
                t = 0.0
                for _ in range(int(round(1.0 / dt))):
                    integ.step(s, t, dt)
                    t += dt
                errors.append(err(s.block.q))
            rate = np.polyfit(np.log(dts), np.log(errors), 1)[0]
            rows.append(f"| {name} | {label} | {errors[0]:.3e} | {errors[-1]:.3e} | {rate:.3f} |")
    return rows


def amplification_table():
    rows = []
    for rho in (0.0, 0.5, 1.0):
        first = [spectral_radius(amplification_matrix(
            lambda a=a, y0=y0: FirstOrderODE(a, y0, True), GeneralizedAlpha(rho, 1), 1e14))
            for a, y0 in (([[-1.0]], [1.0]), (ROT, [1.0, 0.0]))]
        second = spectral_radius(amplification_matrix(
            lambda: SecondOrderODE(1.0, 0.0, 1.0, 1.0, 0.0, True), GeneralizedAlpha(rho, 1), 1e7))
        rows.append(f"| {rho} | {first[0]:.7f} | {first[1]:.7f} | {second:.7f} |")
    return rows


def passes_table():
    wdts = (0.01, 0.1, 0.3, 0.5, 1.0, 1.5, 2.0)
    rows = []
    for passes in (1, 2, 3, 4, 5):
        radii = [spectral_radius(amplification_matrix(
            lambda: FirstOrderODE(ROT, [1.0, 0.0]), GeneralizedAlpha(0.5, passes), w))
            for w in wdts]
        rows.append(f"| {passes} | " + " | ".join(f"{r:.6f}" for r in radii) + " |")
    return wdts, rows


def stable_limit(make, passes, rho_inf=0.5, hi=4.0):
    """Largest ω·dt (bisection to 1e-3) with spectral radius ≤ 1 + 1e-12 on [0, ω·dt]."""
    grid = np.linspace(1e-3, hi, 400)
    radii = [spectral_radius(amplification_matrix(make, GeneralizedAlpha(rho_inf, passes), w))
             for w in grid]
    bad = [w for w, r in zip(grid, radii) if r > 1 + 1e-12]
    return bad[0] if bad else hi


def second_order_table():
    rows = []
    for rho in (0.0, 0.5, 0.75, 1.0):
        cells = [stable_limit(lambda: SecondOrderODE(1.0, 0.0, 1.0, 1.0, 0.0), n, rho)
                 for n in (2, 3, 4)]
        rows.append(f"| {rho} | " + " | ".join(f"{c:.2f}" for c in cells) + " |")
    return rows


def main():
    wdts, prow = passes_table()
    srows = second_order_table()
    text = f"""# Integrator verification (generalized-α predictor–multicorrector)

Command: `python benchmarks/integrator_stability.py` (machine: {platform.machine()},
Python {platform.python_version()}). Tests: `tests/core/test_integrator.py`.

## Order of accuracy (ρ∞ = 0.5, end time 1, dt = 0.1 … 0.0125)

| problem | left-hand side | error dt=0.1 | error dt=0.0125 | observed order |
|---|---|---|---|---|
""" + "\n".join(order_table()) + """

## Spectral radius of the one-step map at large ω·dt (full tangent, 1 pass)

First-order problems at |λ|Δt = 1e14 (the limit is approached like (|λ|Δt)^(−1/2) where the
limit eigenvalue is defective). The second-order block shares the first-order parameters (as the
paper's codes do, so a strongly coupled solid and the fluid use one α set); its high-frequency
limit is then not ρ∞ but the value in the last column. A scene that needs ρ∞ for its solid alone
can be given Chung–Hulbert parameters in a later integrator plugin.

| ρ∞ | decay ẏ=−λy | oscillation ẏ=iωy | second-order ẍ=−ω²x (ω·dt = 1e7) |
|---|---|---|---|
""" + "\n".join(amplification_table()) + """

## Passes needed for an undamped mode (mass-only LHS, ρ∞ = 0.5): spectral radius

| passes | """ + " | ".join(f"ω·dt={w}" for w in wdts) + """ |
|---|""" + "---|" * len(wdts) + "\n" + "\n".join(prow) + """

One and two passes amplify the undamped mode at every ω·dt tested (radius > 1); three passes are
the least that is stable, up to ω·dt ≈ 1.7 (formulation-notes §b.3 gives |λΔt| < 1.70). More passes
are not uniformly better: the corrector iteration converges to the implicit scheme with the
contraction factor ≈ (α_f γ/α_m) ω·dt = 0.53 ω·dt, and the partially converged iterates of 5 passes
grow slightly (1.0002 at ω·dt = 0.5). Three passes (the default) or four are the stable
choices. METHOD.md gives 1.0066 at 0.1 with one pass, 1.0149 at 0.5 with two, 0.989 at 0.5 and
0.867 at 1.0 with three; `test_explicit_spectral_radius_matches_method_table` checks these to 6e-4.
"""
    text += """
## Stable ω·dt of an undamped second-order block (ẍ = −ω²x, mass-only LHS)

The first ω·dt on a grid of 400 points in (0, 4] at which the spectral radius exceeds 1 (to
1e-12). A solid's explicit step must keep ω_max·dt below this, with ω_max its highest natural
frequency (the solids estimate ω_max; a c·h/c_p rule must be checked against it).

| ρ∞ | 2 passes | 3 passes | 4 passes |
|---|---|---|---|
""" + "\n".join(srows) + "\n"
    OUT.write_text(text)
    print(text)


if __name__ == "__main__":
    main()
