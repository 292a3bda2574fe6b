"""Blast robustness: a disc at 1e3, 1e4, 1e5 × the ambient pressure (temperature 10 × ambient)
on the quarter [0, 1]², three resolutions, run until the shock has travelled 0.5; every run
must reach the end with positive p and T at every control point (acceptance point of issue
#3). Which stabilization settings this needs is recorded in docs/verification/fluid.md §3.4.

With the solver's defaults (k_cap on) the runs stop in the first steps; the contract for that
edge is a clear InstabilityError (step, time, place, stable Δt, what to change)."""

import pathlib
import sys

import pytest

from blastfsi.core.errors import InstabilityError
from blastfsi.plugins.iga_fluid.config import Stabilization

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "benchmarks"))
import fluid_problems as fp  # noqa: E402

#: settings that carried every ratio up to 1e5 at every resolution with either inertia (§3.4)
ROBUST = dict(stabilization=Stabilization(k_cap=False), cfl=0.25)


def test_blast_1e3_fast_band():
    run = fp.blast(1e3, 20, **ROBUST)
    assert run.t == pytest.approx(run.errors["t_end"], rel=1e-12)
    assert run.errors["min_p"] > 0.0 and run.errors["min_T"] > 0.0, run.errors


def test_blast_with_defaults_runs_or_stops_with_a_clear_error():
    try:
        run = fp.blast(1e4, 20)
    except InstabilityError as err:
        text = str(err)
        assert err.step >= 1 and err.time > 0.0
        assert "non-positive" in text and "control point" in text
        assert err.stable_dt is not None and err.dt is not None
        assert "yzb_scale" in text or "time step" in text  # says what to change
    else:
        assert run.errors["min_p"] > 0.0 and run.errors["min_T"] > 0.0


@pytest.mark.slow
@pytest.mark.parametrize("settings", ["robust", "defaults"])
@pytest.mark.parametrize("ratio", [1e3, 1e4, 1e5])
@pytest.mark.parametrize("n", [20, 40, 80])
def test_blast_robustness(settings, ratio, n):
    """``robust``: k_cap off, CFL 0.25 (needed with the quasi-linear inertia); ``defaults``:
    the solver's defaults, which carry every cell since its conservative inertia (8222b3f)."""
    run = fp.blast(ratio, n, **(ROBUST if settings == "robust" else {}))
    print(f"blast {settings} ratio {ratio:g}, n = {n}: steps {run.steps}, {run.errors}")
    assert run.t == pytest.approx(run.errors["t_end"], rel=1e-12)
    assert run.errors["min_p"] > 0.0 and run.errors["min_T"] > 0.0, run.errors
