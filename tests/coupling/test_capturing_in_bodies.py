"""``coupling.capturing_in_bodies``: the background's discontinuity capturing switched off at its
quadrature points inside a body (within half a point spacing, max norm, of a body point), in
every row (``none``) or in the continuity row (``no_mass``).

Checked against what the code does not compute: the quadrature points that lie geometrically in
the plate's rectangle; the residual's linearity in the capturing viscosity ν (weight 0 gives the
residual without capturing, weight ½ the mean of the two); the kernel against its numpy twin
with random weights. Why the option exists: docs/verification/coupling.md §4.
"""

import numpy as np
import pytest

from blastfsi.core.errors import SceneError
from blastfsi.core.simulation import Simulation
from blastfsi.plugins.iga_fluid import kernels as K
from blastfsi.plugins.iga_fluid import reference as R
from blastfsi.tools.scenes import plate_scene

LOWER, UPPER = (0.013, 0.011), (0.027, 0.021)  # the plate, straddling element lines (5 mm)


def _sim(coupling, rows="none"):
    return Simulation(plate_scene({"type": coupling, "capturing_in_bodies": rows},
                                  lower=LOWER, upper=UPPER), write=False)


@pytest.mark.parametrize("coupling, rows, off", [("strong", "none", [0, 1, 2, 3]),
                                                 ("penalty", "none", [0, 1, 2, 3]),
                                                 ("penalty", "no_mass", [0])])
def test_the_mask_is_the_body_region(coupling, rows, off):
    sim = _sim(coupling, rows)
    sim.system.mask_capturing()
    xq = sim.background.quadrature_points
    inside = np.all((xq > LOWER) & (xq < UPPER), axis=1)   # the rectangle the points tile
    assert inside.sum() > 0
    expected = np.ones((xq.shape[0], 4))
    expected[np.ix_(inside, off)] = 0.0
    np.testing.assert_array_equal(sim.background.dc_weight_q, expected)


def _perturbed_residual(fluid, weight):
    rng = np.random.default_rng(7)
    y = fluid.block.qa[0]
    y[...] = fluid.block.q[0] * rng.uniform(0.8, 1.25, y.shape)   # gradients for the capturing
    y[:, 1:3] = rng.normal(scale=30.0, size=(y.shape[0], 2))
    fluid.block.qa[1][...] = 0.0
    fluid.scale_capturing(np.full(fluid.qp_weights.size, weight))
    fluid.residual_into(0.0, 5e-8)
    return fluid.block.residual.copy()


def test_the_residual_is_linear_in_the_weight_and_zero_weight_is_no_capturing():
    fluid = _sim("penalty").background
    full, half, none = (_perturbed_residual(fluid, w) for w in (1.0, 0.5, 0.0))
    assert np.abs(full - none).max() > 1e-6 * np.abs(full).max()   # the capturing acts here
    scale = np.abs(full).max(axis=0)
    np.testing.assert_allclose(half, 0.5 * (full + none), rtol=0, atol=1e-12 * scale.max())
    off = Simulation(plate_scene({"type": "penalty"}, lower=LOWER, upper=UPPER,
                                 fluid_extra={"stabilization": {"dc": "none"}}),
                     write=False).background
    np.testing.assert_allclose(none, _perturbed_residual(off, 1.0), rtol=0,
                               atol=1e-12 * scale.max())


def test_kernel_and_twin_agree_with_random_weights():
    fluid = _sim("penalty").background
    _perturbed_residual(fluid, 1.0)
    y, yd = fluid.block.qa
    nqp = fluid.qp_weights.size
    yq = np.empty((nqp, 4))
    K.interpolate_qp_into(y, fluid.elem_ctrl, fluid.elem_tab, fluid.tab_N, yq)
    th = np.empty((nqp, K.N_THERMO))
    fluid.gas.thermo_into(yq[:, 0].copy(), yq[:, 3].copy(), th)
    weights = np.random.default_rng(3).random((nqp, 4))
    out = []
    for mod in (K, R):
        r, m, nu = np.empty((fluid.n_ctrl, 4)), np.empty((fluid.n_ctrl, 4, 4)), np.empty(nqp)
        opt = K.residual_options(dt=5e-8, tau_kind=K.TAU_DIRECT, tau_iters=10, dc_kind=K.DC_YZB)
        mod.fluid_residual_into(y, yd, fluid.tables, th, fluid.yref, opt, np.zeros((1, 4)),
                                weights, np.ones((nqp, 4)), r, m, nu)
        out.append((r, nu))
    (r1, nu1), (r2, nu2) = out
    # as test_twins: the twin's τ is a different algorithm, accurate to 1e-9 of the residual
    assert np.all(np.abs(r1 - r2) <= 1e-9 * np.abs(r2).max(axis=0))
    np.testing.assert_allclose(nu1, nu2, rtol=1e-9, atol=1e-12 * nu2.max())


@pytest.mark.parametrize("option, term", [({"capturing_in_bodies": "no_mass"}, "capturing"),
                                          ({"supg_in_bodies": "none"}, "SUPG")])
def test_a_background_that_cannot_switch_capturing_off_is_refused(option, term):
    from blastfsi.core.integrator import GeneralizedAlpha
    from blastfsi.core.interfaces import BackgroundSolver
    from blastfsi.coupling.config import PenaltyConfig
    from blastfsi.coupling.penalty import PenaltySystem

    levels = GeneralizedAlpha().levels

    class Stub:                      # the least CoupledSystem reads before the check
        velocity_components = (1, 2)
        momentum_rows = (1, 2)
        dim = 2
        capturing_points = BackgroundSolver.capturing_points   # the default: none to scale

    Stub.levels = levels
    with pytest.raises(SceneError, match=f"cannot switch its {term} off"):
        PenaltySystem.__init__(PenaltySystem.__new__(PenaltySystem),
                               PenaltyConfig(**option), Stub(), [], levels)


@pytest.mark.parametrize("coupling", ["strong", "penalty"])
def test_the_margin_widens_the_mask_by_whole_element_sizes(coupling):
    """``capturing_margin = m``: the rectangle widened by m elements on every side (max norm)."""
    margin, h = 1.0, 0.04 / 8   # plate_scene: 8 × 8 elements over 40 mm, so h = 5 mm
    sim = Simulation(plate_scene({"type": coupling, "capturing_in_bodies": "none",
                                  "capturing_margin": margin}, lower=LOWER, upper=UPPER),
                     write=False)
    sim.system.mask_capturing()
    xq = sim.background.quadrature_points
    lo, hi = np.subtract(LOWER, margin * h), np.add(UPPER, margin * h)
    inside = np.all((xq > lo) & (xq < hi), axis=1)
    assert 0 < inside.sum() < xq.shape[0]
    np.testing.assert_array_equal(sim.background.dc_weight_q[:, 0], np.where(inside, 0.0, 1.0))
