"""The strong coupling's ``fictitious_state = "extend"``: in one lumped pass, the control points
whose basis function lies mostly in a body and that neighbour the outside take the gas state
(p, T) of the nearest control point outside the body; those deeper inside, values within the
range of those (harmonic, leaning to the outside state as the face nears)."""

import hypothesis.strategies as st
import numpy as np
import pytest
from hypothesis import example, given, settings

from blastfsi.core.errors import SceneError
from blastfsi.core.linalg import solve_lumped_into
from blastfsi.core.scene import Scene
from blastfsi.core.simulation import Simulation
from blastfsi.core.step_kernels import update_into
from blastfsi.coupling.fictitious_fill import FictitiousFill, lean
from blastfsi.tools.scenes import SLIP, STEEL, plate_scene

# a 10 × 6 mm plate in the 40 mm box on 16 × 16 elements (2.5 mm): whole elements under it
ELEMENTS = (16, 16)
SIZE = (0.01, 0.006)


def covered_fraction(fluid, lower, upper, n=400):
    """∫_plate N_A / ∫_box N_A of every control point, by the midpoint rule on an n × n grid of
    the box (independent of the body's points)."""
    lo, hi = fluid.bounds()
    axes = [lo[k] + (np.arange(n) + 0.5) * (hi[k] - lo[k]) / n for k in range(2)]
    pts = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 2)
    idx, val, _, _ = fluid.basis_at(pts)
    in_plate = np.all((pts >= lower) & (pts <= upper), axis=1).astype(float)
    total = np.bincount(idx.ravel(), weights=val.ravel(), minlength=fluid.n_ctrl)
    plate = np.bincount(idx.ravel(), weights=(val * in_plate[:, None]).ravel(),
                        minlength=fluid.n_ctrl)
    return plate / total


@settings(max_examples=5, deadline=None)
@given(x0=st.floats(0.005, 0.025), y0=st.floats(0.005, 0.029), seed=st.integers(0, 2**32 - 1))
# a plate at x0 = 9.375 elements of 2.5 mm (hypothesis found it) that covers a
# deeper point, whose neighbours lean it by ~0.65
@example(x0=0.0234375, y0=0.01571113856063956, seed=0)
def test_one_pass_lands_the_covered_points_on_their_nearest_outside_neighbour(x0, y0, seed):
    lower, upper = np.array([x0, y0]), np.array([x0, y0]) + SIZE
    sim = Simulation(plate_scene({"type": "strong", "fictitious_state": "extend"},
                                 elements=ELEMENTS, lower=tuple(lower), upper=tuple(upper)),
                     write=False)
    fluid, system, levels = sim.background, sim.system, sim.system.levels
    rng = np.random.default_rng(seed)
    y = fluid.block.q[0]
    y[:, 0] = 101325.0 * (1 + 0.1 * rng.random(len(y)))  # random p and T: 10 %
    y[:, 3] = 288.15 * (1 + 0.1 * rng.random(len(y)))
    fluid.block.qa[0][...] = y
    before = y.copy()
    for old, q in zip(system._old[0], sim.solids["plate"].block.q):
        old[...] = q  # the step-start state: the body at rest where it was made
    dt = 5e-8  # the scene's step
    tangent = system.evaluate(0.0, dt)[fluid.block.name]
    delta = np.empty_like(y)
    solve_lumped_into(fluid.block, tangent, dt, levels, delta)
    update_into(fluid.block.q, delta, dt, levels.gamma, levels.beta)
    frac = covered_fraction(fluid, lower, upper)
    ctrl = fluid.control_points
    # the rule's ½ threshold: the body's point quadrature of its area is exact to a point
    # spacing, the grid's to 1/400 of the box, so only points clear of it are checked
    maybe_out, surely_out = np.flatnonzero(frac < 0.6), np.flatnonzero(frac < 0.4)
    covered = np.flatnonzero(frac > 0.6)
    spacing = 0.04 / ELEMENTS[0]  # the interior Greville points' spacing [m]
    checked = 0
    for a in covered:
        if np.abs(ctrl[surely_out] - ctrl[a]).max(axis=1).min() > 1.01 * spacing:
            continue  # not next to a point outside for sure: deeper, checked below
        # next to the outside: the state of a point covered < 0.6 no farther (Euclidean) than
        # the nearest one covered < 0.4
        reach = np.linalg.norm(ctrl[surely_out] - ctrl[a], axis=1).min() * (1 + 1e-9)
        dist = np.linalg.norm(ctrl[maybe_out] - ctrl[a], axis=1)
        targets = maybe_out[dist <= reach]
        got = y[a, [0, 3]]
        assert any(np.allclose(got, before[b, [0, 3]], rtol=1e-12) for b in targets), a
        checked += 1
    assert checked  # the plate covers points next to the outside whatever its position
    # deeper points (no point outside within one spacing) whose neighbours (within one spacing,
    # max norm) are all next to the outside: log p and log T between the discrete-harmonic
    # value, the mean of the neighbours' logs, and the state of a candidate nearest outside
    # point, with one weight for both (fictitious_fill.lean), and that weight the lean of the
    # neighbours' largest share in the gas by this grid's fraction (the body-point quadrature's
    # differs by ~0.01, the lean's slope is 3: 0.1)
    for a in covered:
        gap = np.abs(ctrl - ctrl[a]).max(axis=1)
        if np.abs(ctrl[maybe_out] - ctrl[a]).max(axis=1).min() <= 1.01 * spacing:
            continue
        nbrs = np.flatnonzero((gap <= 1.01 * spacing) & (gap > 0))
        if any(np.abs(ctrl[maybe_out] - ctrl[b]).max(axis=1).min() > 1.01 * spacing
               for b in nbrs):
            continue  # a deeper neighbour: not met on this plate (a 2.4-element height)
        harmonic = np.log(y[nbrs][:, [0, 3]]).mean(axis=0)
        got = np.log(y[a, [0, 3]])
        reach = np.linalg.norm(ctrl[surely_out] - ctrl[a], axis=1).min() * (1 + 1e-9)
        dist = np.linalg.norm(ctrl[maybe_out] - ctrl[a], axis=1)
        expected = lean(np.array([1.0 - frac[nbrs].min()]), 2)[0]  # the scene's degree 2
        weights = []
        for b in maybe_out[dist <= reach]:
            w = (got - harmonic) / (np.log(before[b, [0, 3]]) - harmonic)
            if np.isclose(w[0], w[1], rtol=1e-8, atol=1e-10) and -1e-9 <= w[0] <= 1 + 1e-9:
                weights.append(w[0])
        assert any(abs(w - expected) < 0.1 for w in weights), (a, weights, expected)


# the chamber of a piston: 5 bar up to the plate's left face x = 0.015 m (a knot of the 16 × 16
# elements of 2.5 mm), the box's ambient air (tools/scenes.py: 101325 Pa, 288.15 K) elsewhere
CHAMBER = {"regions": [{"shape": "rectangle", "lower": [0.0, 0.0], "upper": [0.015, 0.04],
                        "p": 5e5, "T": 288.15}]}
P_AMBIENT = 101325.0  # the box's ambient pressure (tools/scenes.py)


def chamber_sim(state: str, steps: int = 0) -> Simulation:
    return Simulation(plate_scene({"type": "strong", "fictitious_state": state},
                                  elements=ELEMENTS, dt=2e-7, end=max(steps, 1) * 2e-7,
                                  fluid_extra=CHAMBER), write=False)


def test_extend_projects_the_initial_state_onto_the_gas_alone():
    # the control point whose support [0.01, 0.0175] × [0.015, 0.0225] straddles the plate's
    # left face (Greville point 0.01375, 0.01875) holds the chamber's gas alone with "extend";
    # the plain projection (the paper's "evolve") mixes in the painted air under the plate
    # with the weight of the quadratic B-spline's last piece, 1/6 (its pieces: 1/6, 2/3, 1/6)
    def straddling_p(state):
        fluid = chamber_sim(state).background
        a = np.flatnonzero(np.all(np.isclose(fluid.control_points, [0.01375, 0.01875]), axis=1))
        return fluid.block.q[0][a[0], 0]

    np.testing.assert_allclose(straddling_p("extend"), 5e5, rtol=1e-12)
    # same T on both sides, so the conservative mix is a mix of p
    np.testing.assert_allclose(straddling_p("evolve"), 5e5 * 5 / 6 + P_AMBIENT / 6, rtol=1e-12)


def test_extend_books_its_mass_and_energy_so_the_budget_closes():
    steps = 20  # 4 µs: the chamber's gas pushes on the plate, the cover holds
    sim = chamber_sim("extend", steps)
    sim.run()
    out, booked = sim.system.integrals(), sim.system.extension.total
    # unbooked, the imbalance would be the booked source itself; the rest is the corrector's
    # (the mass's step_corrector column, ~4e-11 here) and, for the energy, what the strong
    # coupling leaves unbooked with "evolve" too (3.2e-3 J/m in this scene, 4e-4 of the
    # extension's 7.6 J/m)
    assert abs(booked[0]) > 1e-6  # the condition does move mass (3.6e-5 kg/m here)
    assert abs(out["budget_mass_imbalance"]) < 1e-5 * abs(booked[0])
    assert abs(out["budget_energy_imbalance"]) < 1e-2 * abs(booked[1])
    # a body at rest keeps its cover: the fill's maps were built once for all the passes
    assert sim.system._fill.builds == 1


def test_the_fill_rebuilds_when_the_cover_changes():
    rng = np.random.default_rng(7)  # any grid and states: the fill is pure geometry
    grid = np.stack(np.meshgrid(np.arange(8.0), np.arange(6.0), indexing="ij"), -1)
    ctrl = grid.reshape(-1, 2)
    gas = np.exp(rng.normal(size=(len(ctrl), 2)))
    cover = np.all((ctrl >= 1) & (ctrl <= 5), axis=1)
    fill = FictitiousFill(ctrl)
    first = fill.target(cover, gas)
    moved = np.all((ctrl >= [2, 1]) & (ctrl <= [6, 5]), axis=1)
    again = fill.target(moved, gas)
    assert fill.builds == 2
    np.testing.assert_array_equal(again, FictitiousFill(ctrl).target(moved, gas))
    np.testing.assert_array_equal(first, FictitiousFill(ctrl).target(cover, gas))


@pytest.mark.parametrize("coupling, key", [
    ({"type": "strong", "fictitious_state": "extend"}, "fictitious_state"),
    ({"type": "penalty", "initial_projection": "gas_only"}, "initial_projection")])
def test_a_projection_onto_the_gas_refuses_a_background_that_cannot(coupling, key):
    """Strong's extend and the penalty's gas_only both project the initial state onto the gas
    (coupling/base.py project_onto_gas); the FV background has no such projection."""
    data = {"name": "plate",
            "background": {"type": "fv_fluid", "lower": [0.0, 0.0], "upper": [0.04, 0.04],
                           "cells": list(ELEMENTS), "boundaries": dict(SLIP)},
            "bodies": [{"name": "plate", "material": dict(STEEL), "solid": {
                "type": "pd", "geometry": {"shape": "rectangle", "lower": [0.015, 0.015],
                                           "upper": [0.025, 0.025], "spacing": 1e-3}}}],
            "coupling": coupling, "time": {"end": 1e-6, "dt": 5e-8}}
    with pytest.raises(SceneError, match=key):
        Simulation(Scene.from_dict(data), write=False)
