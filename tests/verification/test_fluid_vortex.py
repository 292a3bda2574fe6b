"""Isentropic vortex (p = 2): observed convergence rate of the IGA fluid against the exact
translating vortex (acceptance point: rate ≥ 2.5). Problem set-up: benchmarks/fluid_problems.py.

Two starts are measured. "consistent": the consistent L² projection of the exact initial state
and a consistent initial rate Ẏ(0) (what a convergence study of the scheme needs). "solver
default": the solver's lumped (positivity-preserving) projection and Ẏ(0) = 0, which is only
O(h²) accurate at t = 0 — reported, see docs/verification/fluid.md "Open findings".
"""

import pathlib
import sys

import numpy as np
import pytest

from blastfsi.plugins.iga_fluid.config import Stabilization

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "benchmarks"))
import fluid_problems as fp  # noqa: E402

T_END = 1.0  # the vortex travels one core radius (stream (1, 0))


def _rates(ns, **kw):
    errs = np.array([fp.vortex(n, t_end=T_END, **kw).errors["l2_rho"] for n in ns])
    return errs, np.log2(errs[:-1] / errs[1:])


def test_vortex_fast_band():
    """10 → 20 elements on [−5, 5]² (h = 1 → 0.5), consistent start."""
    errs, rates = _rates((10, 20), consistent=True)
    # measured 2.66e-2, 6.66e-3: rate 2.00 on these coarse grids (the core radius is 1–2 h),
    # rising to 2.9 at 20 → 40 (slow study)
    assert rates[0] > 1.8, (errs, rates)
    assert errs[1] < 1e-2, errs


@pytest.mark.slow
def test_vortex_rate_at_least_2_5():
    ns = (10, 20, 40, 80)
    errs, rates = _rates(ns, consistent=True)
    print("vortex L2(rho), consistent start:", dict(zip(ns, errs)), "rates", rates)
    assert rates[-1] >= 2.5, (errs, rates)
    assert rates[-2] >= 2.5, (errs, rates)


@pytest.mark.slow
def test_vortex_rate_without_discontinuity_capturing():
    ns = (10, 20, 40)
    errs, rates = _rates(ns, consistent=True, stabilization=Stabilization(dc="none"))
    print("vortex L2(rho), consistent start, DC off:", dict(zip(ns, errs)), "rates", rates)
    assert rates[-1] >= 2.5, (errs, rates)  # measured 3.8 (SUPG alone, p = 2)


@pytest.mark.slow
def test_vortex_rate_with_the_solver_default_start():
    """Documents the limit of the lumped initial projection: rate ~2 (not an acceptance
    pass; the assertion pins the measured behaviour so a change is noticed)."""
    ns = (10, 20, 40)
    errs, rates = _rates(ns)
    print("vortex L2(rho), solver default start:", dict(zip(ns, errs)), "rates", rates)
    assert 1.5 < rates[-1] < 2.5, (errs, rates)


@pytest.mark.slow
def test_vortex_rate_with_consistent_projection_only():
    """Consistent projection, Ẏ(0) = 0: separates the two parts of the start-up error."""
    ns = (10, 20, 40)
    vx = fp.vortex_problem((1.0, 0.0))
    errs, rates = _rates(ns, initial_y=lambda pts: vx.primitive(pts, 0.0))
    print("vortex L2(rho), consistent projection, zero rate:", dict(zip(ns, errs)), "rates",
          rates)
    assert rates[-1] > 2.5, (errs, rates)  # measured 2.73


def test_consistent_start_with_conservative_inertia_is_refused():
    """The driver's consistent start cannot refresh the conservative inertia's history; it
    says so instead of measuring a wrong start (a 4 × 4-element run, no stepping)."""
    import attrs

    from blastfsi.core.errors import SceneError
    from blastfsi.plugins.iga_fluid.config import IGAFluidConfig

    if "inertia" not in {f.name for f in attrs.fields(IGAFluidConfig)}:
        pytest.skip("the solver has no inertia option")
    cfg = IGAFluidConfig(elements=(4, 4), gas=fp.GAS, inertia="conservative")
    with pytest.raises(SceneError, match="quasi_linear"):
        fp.run(cfg, 1.0, consistent_rate=True)
