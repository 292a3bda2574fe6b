"""Toro's cylindrical explosion: the IGA fluid against the radial reference solution, and its
symmetry error between the x-axis and the diagonal (acceptance point of issue #3).
Problem set-up: benchmarks/fluid_problems.py (quarter [0, 1]², slip walls on the axes)."""

import pathlib
import sys

import numpy as np
import pytest

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "benchmarks"))
import fluid_problems as fp  # noqa: E402


def test_explosion_fast_band():
    """25 × 25 elements on the quarter, p = 2, to t = 0.25; reference: 1500 radial cells
    (successive-difference 3.4e-4, docs/verification/fluid.md §1, far below the 2D error)."""
    run = fp.explosion(25, reference_cells=1500)
    e = run.errors
    # measured L¹ 1.37e-2 and symmetry 1.0e-3 (§3.3); PyClaw Roe+MC at 50² gives 4.8e-3 / 2.0e-3
    assert e["l1_rho"] < 2e-2, e
    assert e["symmetry_l1"] < 2e-3, e
    # the symmetry error is a small part of the error (the grid is not radial)
    assert e["symmetry_l1"] < 0.2 * e["l1_rho"], e


@pytest.mark.slow
def test_explosion_converges_to_the_radial_reference():
    ns = (25, 50, 100)
    runs = [fp.explosion(n) for n in ns]
    l1 = np.array([r.errors["l1_rho"] for r in runs])
    sym = np.array([r.errors["symmetry_l1"] for r in runs])
    rates = np.log2(l1[:-1] / l1[1:])
    print("explosion L1(rho):", dict(zip(ns, l1)), "rates", rates, "symmetry", sym)
    assert np.all(rates > 0.6), rates
    assert np.all(np.diff(sym) < 0), sym
