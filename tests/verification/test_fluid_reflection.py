"""Shock reflection from a slip wall: the pressure behind the reflected shock against the
normal-reflection relation (acceptance point: within 3 %). Set-up: benchmarks/fluid_problems.py
(strip [0, 1], incident shock from x = 0.5 towards the wall at x = 1; sampled when the reflected
shock is 0.25 from the wall; plateau = median over x ∈ [0.85, 0.98])."""

import pathlib
import sys

import pytest

from blastfsi.plugins.iga_fluid.config import Stabilization

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "benchmarks"))
import fluid_problems as fp  # noqa: E402


def test_reflection_fast_band():
    run = fp.reflection(2.0, 100)  # M_s = 2: p5/p1 = 15 exactly (p2/p1 = 4.5, p5/p2 = 10/3)
    e = run.errors
    assert e["p5_exact"] == pytest.approx(15.0, rel=1e-12)
    assert e["p5_rel_error"] < 0.03, e  # acceptance (issue #3)
    assert e["p5_rel_error"] < 5e-3, e  # regression guard: measured 8.5e-4 (fluid.md §3.5)
    # reflected shock within two elements (h = 0.01) of its exact position 0.75
    assert abs(e["reflected_x"] - e["reflected_x_exact"]) < 0.02, e


@pytest.mark.slow
@pytest.mark.parametrize("mach", [1.5, 2.0, 3.0, 5.0])
@pytest.mark.parametrize("nx", [100, 200])
def test_reflection_study(mach, nx):
    # M_s = 5 (p2/p1 = 29) stopped at step 8 with k_cap on (negative p ahead of the incident
    # shock, docs/verification/fluid.md §4 F1); k_cap off (now the solver's default) explicitly
    kw = dict(stabilization=Stabilization(k_cap=False)) if mach >= 5 else {}
    e = fp.reflection(mach, nx, **kw).errors
    print(f"M = {mach}, nx = {nx}, {kw}:", e)
    assert e["p5_rel_error"] < 0.03, e
    assert abs(e["reflected_x"] - e["reflected_x_exact"]) < 2.0 / nx, e
