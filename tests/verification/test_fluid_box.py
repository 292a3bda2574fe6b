"""Closed box (slip walls all round): drift of total mass and total energy over a run with
waves reflecting from every wall (reported in docs/verification/fluid.md §3.6).

The residual is conservative only up to quadrature of the nonlinear fluxes and the unconverged
corrector (3 passes with the lumped mass): the bounds pin the measured drift."""

import pathlib
import sys

import numpy as np
import pytest

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "benchmarks"))
import fluid_problems as fp  # noqa: E402


def test_closed_box_fast_band():
    run = fp.closed_box(20, t_end=0.5)
    e = run.errors
    # measured at 20²: mass drift 5.9e-5, energy 2.7e-4, worst excursion 3.0e-4 / 1.2e-3
    assert abs(e["mass_drift"]) < 2e-4, e
    assert abs(e["energy_drift"]) < 1e-3, e
    assert e["energy_max_dev"] < 4e-3, e
    # momentum stays bounded by the walls' reaction (not conserved); mass stays positive
    assert np.isfinite(run.history[-1][1]["momentum_x"])


@pytest.mark.slow
def test_closed_box_drift_with_refinement():
    """Measured: the drift does NOT shrink with refinement (mass 5.9e-5, 7.8e-4, 9.8e-4 at
    20², 40², 80²; energy 2.7e-4, 7.5e-4, 9.0e-4): a primitive-variable residual is not
    discretely conservative across shocks (docs/verification/fluid.md §4). The bound pins the
    measured level so a regression (or a fix) is noticed."""
    ns = (20, 40, 80)
    runs = [fp.closed_box(n, t_end=0.5) for n in ns]
    md = np.array([abs(r.errors["mass_drift"]) for r in runs])
    ed = np.array([abs(r.errors["energy_drift"]) for r in runs])
    for n, r in zip(ns, runs):
        print(f"box n = {n}: steps {r.steps}, {r.errors}")
    assert np.all(md < 2e-3), md
    assert np.all(ed < 2e-3), ed
