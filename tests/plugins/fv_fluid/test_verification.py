"""The FV fluid on the IGA fluid's verification problems (benchmarks/fluid_problems.py, run with
solver = "fv"), against references independent of both solvers. Fast bands here; the full
studies are marked slow and their numbers are in docs/verification/fv_fluid.md."""

import math
import pathlib
import sys

import numpy as np
import pytest

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[3] / "benchmarks"))
import fluid_problems as fp  # noqa: E402

FV = {"solver": "fv", "passes": 1}


def test_sod_fast_band():
    runs = [fp.sod(nx, **FV) for nx in (50, 100)]
    e = [r.errors for r in runs]
    # measured 9.76e-3 and 4.98e-3 (docs/verification/fv_fluid.md); the IGA fluid's 6.6e-3 at
    # 100 elements (fluid.md §3.1) is the bar to beat
    assert e[1]["l1_rho"] < 6e-3, e
    rate = math.log2(e[0]["l1_rho"] / e[1]["l1_rho"])
    assert 0.8 < rate < 1.2, rate      # a shock and a contact: the L¹ rate ≈ 1
    for r in runs:                     # acceptance: the shock within one cell
        assert abs(r.errors["shock_offset_elements"]) <= 1.0, r.errors
        assert r.errors["min_p"] > 0.0


def test_vortex_fast_band():
    runs = [fp.vortex(n, **FV) for n in (20, 40)]
    errs = [r.errors["l2_rho"] for r in runs]
    rate = math.log2(errs[0] / errs[1])
    assert rate >= 1.8, (errs, rate)   # acceptance of issue #18 (measured 2.03)


@pytest.mark.slow
def test_sod_four_resolutions():
    nxs = (50, 100, 200, 400)
    runs = [fp.sod(nx, **FV) for nx in nxs]
    errs = np.array([r.errors["l1_rho"] for r in runs])
    rates = np.log2(errs[:-1] / errs[1:])
    print("Sod L1(rho):", dict(zip(nxs, errs)), "rates", rates)
    assert np.all((rates > 0.8) & (rates < 1.2)), rates     # order ≈ 1
    for r in runs:
        assert abs(r.errors["shock_offset_elements"]) <= 1.0, r.errors


@pytest.mark.slow
def test_vortex_order():
    ns = (20, 40, 80, 160)
    errs = np.array([fp.vortex(n, **FV).errors["l2_rho"] for n in ns])
    rates = np.log2(errs[:-1] / errs[1:])
    print("vortex L2(rho):", dict(zip(ns, errs)), "rates", rates)
    assert np.all(rates >= 1.8), rates


@pytest.mark.slow
def test_explosion_against_the_radial_reference():
    runs = [fp.explosion(n, **FV) for n in (25, 50, 100)]
    errs = np.array([r.errors["l1_rho"] for r in runs])
    rates = np.log2(errs[:-1] / errs[1:])
    print("explosion:", [r.errors for r in runs])
    assert np.all(rates > 0.7), rates
    # the IGA fluid measured 3.705e-3 at 100 (fluid.md §3.3); the axis–diagonal symmetry
    # error stays a fraction of the error and falls with refinement
    assert errs[-1] < 3.7e-3
    sym = [r.errors["symmetry_l1"] for r in runs]
    assert sym[-1] < sym[0] and all(s < 0.5 * e for s, e in zip(sym, errs))


@pytest.mark.slow
@pytest.mark.parametrize("mach", [2.0, 3.0, 5.0])
def test_shock_reflection_within_one_percent(mach):
    e = fp.reflection(mach, 200, **FV).errors
    assert e["p5_rel_error"] < 0.01, e     # acceptance of issue #18
    assert abs(e["reflected_x"] - e["reflected_x_exact"]) < 0.02, e


@pytest.mark.slow
@pytest.mark.parametrize("p_ratio", [1e3, 1e4, 1e5, 1e6])
@pytest.mark.parametrize("t_ratio", [10.0, 1e3, 1e6])
def test_blast_matrix_stays_positive(p_ratio, t_ratio):
    for n in (25, 50):
        e = fp.blast(p_ratio, n, temperature_ratio=t_ratio, **FV).errors
        assert e["min_p"] > 0 and e["min_T"] > 0, (n, e)
