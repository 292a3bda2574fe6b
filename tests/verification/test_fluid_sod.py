"""Sod's shock tube on a thin strip with slip walls: the IGA fluid against the exact Riemann
solution (acceptance point of issue #3). Problem set-up: benchmarks/fluid_problems.py."""

import math
import pathlib
import sys

import numpy as np
import pytest

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "benchmarks"))
import fluid_problems as fp  # noqa: E402


def test_sod_fast_band():
    """50 and 100 elements (p = 2, CFL 0.5, 3 passes, default SUPG + YZβ)."""
    runs = [fp.sod(nx) for nx in (50, 100)]
    e = [r.errors for r in runs]
    # measured 1.29e-2 and 6.74e-3 (docs/verification/fluid.md §3.1); PyClaw Roe+MC gives
    # 3.0e-3 at 100 cells (docs/benchmarks/fluid_vs_pyclaw.md); 8e-3 leaves 20 % for changes
    assert e[1]["l1_rho"] < 8e-3, e
    rate = math.log2(e[0]["l1_rho"] / e[1]["l1_rho"])
    assert 0.6 < rate < 1.5, rate  # a shock and a contact: between 2/3 and 1 for L¹
    for r in runs:  # shock within two elements of the exact position 0.5 + 0.2·1.7522
        assert abs(r.errors["shock_offset_elements"]) <= 2.0, r.errors
        assert r.errors["min_p"] > 0.0


@pytest.mark.slow
def test_sod_four_resolutions():
    nxs = (50, 100, 200, 400)
    runs = [fp.sod(nx) for nx in nxs]
    errs = np.array([r.errors["l1_rho"] for r in runs])
    rates = np.log2(errs[:-1] / errs[1:])
    print("Sod L1(rho):", dict(zip(nxs, errs)), "rates", rates)
    for nx, r in zip(nxs, runs):
        print(f"Sod nx = {nx}: n_ctrl {r.n_ctrl}, steps {r.steps}, wall {r.wall_s:.2f} s, "
              f"shock x {r.errors['shock_x']:.4f} (exact {r.errors['shock_x_exact']:.4f}, "
              f"{r.errors['shock_offset_elements']:+.2f} elements), min p {r.errors['min_p']:.4g}")
    assert np.all(rates > 0.6), rates
    assert errs[-1] < 2.5e-3, errs  # measured 1.95e-3 (docs/verification/fluid.md §3.1)
    for r in runs:
        assert abs(r.errors["shock_offset_elements"]) <= 2.0, r.errors
