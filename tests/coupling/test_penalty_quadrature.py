"""The penalty's cell quadrature (``coupling.quadrature = "cells"``): the rule itself, and the
consistency properties every coupling keeps (momentum exchanged, never positive power, nothing
felt in a uniform flow), over the random states of test_coupling_properties."""

import numpy as np
import pytest
from hypothesis import given, settings

from blastfsi.coupling.penalty import cell_rule

from .test_coupling_properties import evaluate, states

CELLS = {"type": "penalty", "quadrature": "cells"}


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_cell_rule_integrates_cubics_over_the_cell(dim):
    offsets, weights = cell_rule("cells", dim)
    assert offsets.shape == (3**dim, dim)
    # ∫ over [−½, ½] of x^a (the unit cell) is (½)^a / (a + 1) for even a, 0 for odd a
    exact = [1.0, 0.0, 1.0 / 12.0, 0.0]
    for powers in np.ndindex(*([4] * dim)):
        value = np.sum(weights * np.prod(offsets ** np.array(powers), axis=1))
        assert value == pytest.approx(np.prod([exact[a] for a in powers]), abs=1e-15)


def test_node_rule_is_the_papers_single_point():
    offsets, weights = cell_rule("nodes", 2)
    assert np.array_equal(offsets, np.zeros((1, 2))) and np.array_equal(weights, np.ones(1))


@settings(max_examples=12, deadline=None)
@given(states())
def test_cell_quadrature_exchanges_momentum_only_and_dissipates(state):
    sim, delta, vs, uniform = evaluate(CELLS, state)
    fluid, system = sim.background, sim.system
    force = system.fsi_force[0]
    mom = list(fluid.momentum_rows)
    v_fluid = fluid.block.qa[0][:, list(fluid.velocity_components)]
    cv = system._cv[0]                               # C V_P w_j per quadrature point
    v_solid = np.repeat(vs, 9, axis=0)               # each of a node's 9 points moves with it
    v_points = system.transfers[0].interpolate(v_fluid)
    scale = np.sum(cv[:, None] * (np.abs(v_solid) + np.abs(v_points)) ** 2)
    force_scale = np.sum(cv * (np.abs(v_solid) + np.abs(v_points)).sum(axis=1))
    # the fluid gets +Πᵀf, the solid −f: the sums cancel; the p and T rows get nothing
    np.testing.assert_allclose(delta[:, mom].sum(axis=0), force.sum(axis=0),
                               atol=1e-12 * force_scale)
    others = [k for k in range(delta.shape[1]) if k not in mom]
    assert np.all(delta[:, others] == 0.0)
    # power = −Σ_q C_q |v^f(x_q) − v^s_P|² ≤ 0 (independent formula over the quadrature points)
    power = np.sum(force * vs) - np.sum(delta[:, mom] * v_fluid)
    expected = -np.sum(cv[:, None] * (v_points - v_solid) ** 2)
    assert power <= 1e-12 * scale
    assert power == pytest.approx(expected, rel=1e-9, abs=1e-12 * scale)
    if uniform:
        assert np.abs(force).max() <= 1e-11 * cv.max() * 9 * np.abs(vs).max()
