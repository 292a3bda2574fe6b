"""The penalty's ``initial_projection = "gas_only"``: the control points whose support straddles
a body's face start with the gas's state alone; ``"painted"`` (the default) is the plain
lumped projection, unchanged."""

import numpy as np
import pytest

from blastfsi.core.simulation import Simulation
from blastfsi.tools.scenes import plate_scene

# the chamber of a piston: 5 bar up to the plate's left face x = 0.015 m (a knot of the 16 × 16
# elements of 2.5 mm over the 40 mm box), the box's ambient air elsewhere (tools/scenes.py)
ELEMENTS = (16, 16)
CHAMBER = {"regions": [{"shape": "rectangle", "lower": [0.0, 0.0], "upper": [0.015, 0.04],
                        "p": 5e5, "T": 288.15}]}
P_CHAMBER = 5e5  # the region's pressure above
P_AMBIENT = 101325.0  # the box's ambient pressure (tools/scenes.py)


def penalty_sim(**options) -> Simulation:
    return Simulation(plate_scene({"type": "penalty", **options}, elements=ELEMENTS, dt=2e-7,
                                  end=2e-7, fluid_extra=CHAMBER), write=False)


def pressure_at(fluid, point) -> float:
    a = np.flatnonzero(np.all(np.isclose(fluid.control_points, point), axis=1))
    return float(fluid.block.q[0][a[0], 0])


@pytest.mark.parametrize("point", [(0.01375, 0.01875), (0.01625, 0.01875)])
def test_gas_only_gives_the_straddling_points_the_chamber_gas(point):
    # Greville points (0.01375, ·) and (0.01625, ·): supports [0.01, 0.0175] and [0.0125,
    # 0.02] in x, across the plate's left face 0.015; the gas part of each support lies wholly
    # in the chamber, so the gas-only average is the chamber's 5 bar, while the plain projection
    # mixes in the painted air under the plate with the quadratic B-spline's pieces (1/6, 2/3,
    # 1/6 of its integral): 5/6 and 1/6 of the chamber's (same T both sides, so p mixes)
    gas_only = penalty_sim(initial_projection="gas_only").background
    painted = penalty_sim().background
    np.testing.assert_allclose(pressure_at(gas_only, point), P_CHAMBER, rtol=1e-12)
    share = 5 / 6 if point[0] < 0.015 else 1 / 6
    np.testing.assert_allclose(pressure_at(painted, point),
                               share * P_CHAMBER + (1 - share) * P_AMBIENT, rtol=1e-12)


def test_gas_only_leaves_the_points_away_from_the_body_alone():
    # a point whose support reaches no body keeps the plain projection bit for bit (the plate
    # of tools/scenes.py covers [0.015, 0.025]²)
    gas_only = penalty_sim(initial_projection="gas_only").background
    painted = penalty_sim().background
    ctrl = gas_only.control_points
    lower, upper = np.array([0.015, 0.015]), np.array([0.025, 0.025])
    reach = 1.5 * 0.0025  # a quadratic B-spline's support: 1.5 elements either side
    clear = np.any((ctrl < lower - reach) | (ctrl > upper + reach), axis=1)
    assert clear.sum() > 100  # most of the box
    np.testing.assert_array_equal(gas_only.block.q[0][clear], painted.block.q[0][clear])
    # nor does one with no gas in its support: Greville point (0.02125, 0.02125), support
    # [0.0175, 0.025]² inside the plate
    inner = (0.02125, 0.02125)
    assert pressure_at(gas_only, inner) == pressure_at(painted, inner)
