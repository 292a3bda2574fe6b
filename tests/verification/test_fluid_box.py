"""Closed box (slip walls all round): drift of total mass and total energy over a run with
waves reflecting from every wall (reported in docs/verification/fluid.md §3.6).

The residual is conservative only up to quadrature of the nonlinear fluxes and the unconverged
corrector (3 passes with the lumped mass): the bounds pin the measured drift."""

import pathlib
import sys
import typing

import numpy as np
import pytest

from blastfsi.plugins.iga_fluid.config import IGAFluidConfig

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "benchmarks"))
import fluid_problems as fp  # noqa: E402


def test_closed_box_fast_band():
    run = fp.closed_box(20, t_end=0.5)  # the solver's default inertia
    e = run.errors
    # measured at 20² (fluid.md §3.6): quasi-linear inertia mass 4.1e-5, energy 1.8e-4 (worst
    # excursion 1.2e-3); conservative inertia mass −4.7e-4, energy 3.3e-4
    assert abs(e["mass_drift"]) < 1e-3, e
    assert abs(e["energy_drift"]) < 1e-3, e
    assert e["energy_max_dev"] < 3e-3, e
    assert np.isfinite(run.history[-1][1]["momentum_x"])


def _inertias():
    hints = typing.get_type_hints(IGAFluidConfig)  # resolves the string annotations
    if "inertia" not in hints:
        return [None]
    return list(typing.get_args(hints["inertia"])) or [None]


@pytest.mark.slow
@pytest.mark.parametrize("inertia", _inertias())
def test_closed_box_drift_with_refinement(inertia):
    """Reported in fluid.md §3.6. With the quasi-linear inertia the drift does not shrink
    with refinement (mass 4.1e-5, 8.6e-4, 1.1e-3 at 20², 40², 80²): that residual is not
    discretely conservative across shocks (§4 F4). The bound pins the measured level."""
    ns = (20, 40, 80)
    kw = {} if inertia is None else {"inertia": inertia}
    runs = [fp.closed_box(n, t_end=0.5, **kw) for n in ns]
    md = np.array([abs(r.errors["mass_drift"]) for r in runs])
    ed = np.array([abs(r.errors["energy_drift"]) for r in runs])
    for n, r in zip(ns, runs):
        print(f"box inertia {inertia}, n = {n}: steps {r.steps}, {r.errors}")
    assert np.all(md < 2e-3), md
    assert np.all(ed < 2e-3), ed
