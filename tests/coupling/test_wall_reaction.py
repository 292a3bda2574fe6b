"""The force the fluid's slip walls carry (``IGAFluid.boundary_rates``), against exact values.

The wall force is the reaction of the strongly constrained normal-velocity rows less the flux
the quasi-linear form lets through the side (plugins/iga_fluid/budget.py).
"""

import pathlib
import sys

import numpy as np
import pytest

from blastfsi.plugins.iga_fluid.config import Boundaries, GasState, IGAFluidConfig
from blastfsi.plugins.iga_fluid.model import IGAFluid

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "benchmarks"))
import fluid_problems as fp  # noqa: E402

from blastfsi.core.integrator import GeneralizedAlpha
from blastfsi.core.simulation import build_background

LEVELS = GeneralizedAlpha().levels   # the step levels of the scene defaults (ρ∞ = 0.5, 3 passes)

SLIP = Boundaries(left="slip", right="slip", bottom="slip", top="slip")


def evaluate_at_rest(fluid: IGAFluid) -> None:
    """One residual evaluation with the α-level state equal to the state (Ẏ = 0)."""
    fluid.block.qa[0][...] = fluid.block.q[0]
    fluid.block.qa[1][...] = 0.0
    fluid.residual_into(0.0, 1e-7)


@pytest.mark.parametrize("degree", [1, 2, 3])
def test_gas_at_rest_loads_each_wall_with_p_times_its_length(degree):
    p, lx, ly = 2.5e5, 0.3, 0.2  # any pressure and box: the force is p L per side exactly
    cfg = IGAFluidConfig(lower=(0.0, 0.0), upper=(lx, ly), elements=(6, 4), degree=degree,
                         ambient=GasState(p=p, T=300.0), boundaries=SLIP)
    fluid = build_background("iga_fluid", cfg, LEVELS)
    evaluate_at_rest(fluid)
    rates = fluid.boundary_rates()
    # force on the fluid (a wall's load is its negative): inward normal times p L; no mass or
    # energy through a wall
    expected = {"left": (0, p * ly, 0, 0), "right": (0, -p * ly, 0, 0),
                "bottom": (0, 0, p * lx, 0), "top": (0, 0, -p * lx, 0)}
    for side, value in expected.items():
        # round-off of sums over the side's quadrature points and constrained rows
        np.testing.assert_allclose(rates.sides[side], value, rtol=0, atol=1e-12 * p * lx,
                                   err_msg=side)
    np.testing.assert_allclose(rates.defect, 0.0, atol=1e-12 * p * lx)


def test_reflected_shock_loads_the_wall_with_the_normal_reflection_pressure():
    # The set-up of tests/verification/test_fluid_reflection.py (M_s = 2, nx = 100: the
    # plateau pressure there is within 8.5e-4 of p5); here the wall's own force per unit
    # length, which the plateau does not measure.
    run = fp.reflection(2.0, 100)
    width = run.fluid.config.upper[1] - run.fluid.config.lower[1]
    wall_pressure = -run.fluid.boundary_rates().sides["right"][1] / width
    p5 = run.errors["p5_exact"]  # 15 exactly for M_s = 2 (p2/p1 = 4.5, p5/p2 = 10/3)
    assert abs(wall_pressure / p5 - 1.0) < 0.03  # the acceptance point of the reflection
    # measured 1.1e-4 (docs/verification/coupling.md §5); bound 1e-3
    assert abs(wall_pressure / p5 - 1.0) < 1e-3, wall_pressure / p5
