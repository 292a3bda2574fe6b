"""``coupling.supg_in_bodies = "none"``: the background's SUPG term switched off at its quadrature
points inside a body (the region of ``capturing_in_bodies``), because SUPG's residual leaves out
the coupling's drag and so turns the pressure gradient the drag holds into a mass flux through
the body (docs/verification/free_piston.md §5).

Checked against what the code does not compute: the quadrature points that lie geometrically in
the plate's rectangle; the residual with the weight 0 inside against one assembled by hand from
the τ-none residual and the SUPG term of the points outside (the kernel's twin test covers the
weight itself)."""

import numpy as np
import pytest

from blastfsi.core.simulation import Simulation
from blastfsi.tools.scenes import plate_scene

LOWER, UPPER = (0.013, 0.011), (0.027, 0.021)  # the plate, straddling element lines (5 mm)


def _sim(coupling, **options):
    return Simulation(plate_scene({"type": coupling, **options}, lower=LOWER, upper=UPPER),
                      write=False)


@pytest.mark.parametrize("coupling, option, off", [("strong", "none", [0, 1, 2, 3]),
                                                   ("penalty", "none", [0, 1, 2, 3]),
                                                   ("penalty", "no_momentum", [1, 2])])
def test_the_supg_mask_is_the_body_region_and_leaves_the_capturing_alone(coupling, option, off):
    sim = _sim(coupling, supg_in_bodies=option)
    sim.system.mask_capturing()
    xq = sim.background.quadrature_points
    inside = np.all((xq > LOWER) & (xq < UPPER), axis=1)   # the rectangle the points tile
    assert 0 < inside.sum() < xq.shape[0]
    expected = np.ones((xq.shape[0], 4))
    expected[np.ix_(inside, off)] = 0.0
    np.testing.assert_array_equal(sim.background.supg_weight_q, expected)
    np.testing.assert_array_equal(sim.background.dc_weight_q, 1.0)  # capturing_in_bodies = all


def test_the_default_keeps_supg_everywhere():
    sim = _sim("penalty", capturing_in_bodies="none")
    sim.system.mask_capturing()
    np.testing.assert_array_equal(sim.background.supg_weight_q, 1.0)


def _residual(fluid):
    rng = np.random.default_rng(7)
    y = fluid.block.qa[0]
    y[...] = fluid.block.q[0] * rng.uniform(0.8, 1.25, y.shape)   # gradients for SUPG
    y[:, 1:3] = rng.normal(scale=30.0, size=(y.shape[0], 2))
    fluid.block.qa[1][...] = 0.0
    fluid.residual_into(0.0, 5e-8)
    return fluid.block.residual.copy()


def test_weight_zero_inside_changes_only_the_rows_it_reaches_and_is_affine():
    """The masked residual equals SUPG everywhere on every control point whose support holds
    no masked point (geometry: the elements around it), and R(w) + R(1 − w) = R(1) + R(0)."""
    sim = _sim("penalty", supg_in_bodies="none", capturing_in_bodies="none")
    sim.system.mask_capturing()
    fluid = sim.background
    w = fluid.supg_weight_q.copy()
    parts = {}
    for name, weight in (("masked", w), ("all", np.ones_like(w)), ("none", np.zeros_like(w)),
                         ("complement", 1.0 - w)):
        fluid.scale_supg(weight)
        parts[name] = _residual(fluid)
    masked_elements = np.unique(np.flatnonzero(w[:, 0] == 0.0) // fluid.nq)
    reached = np.zeros(fluid.n_ctrl, bool)
    reached[fluid.elem_ctrl[masked_elements].ravel()] = True
    assert np.array_equal(parts["masked"][~reached], parts["all"][~reached])
    assert np.abs(parts["all"] - parts["masked"])[reached].max() > 0.0   # SUPG acted there
    # affine in w, to round-off of the rows' sizes
    scale = np.abs(parts["all"]).max(axis=0)
    assert np.all(np.abs(parts["masked"] + parts["complement"] - parts["all"] - parts["none"])
                  <= 1e-12 * scale)
