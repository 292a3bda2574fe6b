"""The penalty coupling's loops (coupling/penalty_kernels.py) equal their numpy twins
(coupling/reference.py: the array form they replace) bit for bit."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from blastfsi.coupling import penalty_kernels as K
from blastfsi.coupling import reference as R

MOM = VEL = np.array([1, 2])  # the IGA fluid's momentum rows and velocity columns, Y = (p, u, v, T)


def _bits_equal(got, want):
    return np.array_equal(np.asarray(got).view(np.int64), np.asarray(want).view(np.int64))


@settings(max_examples=60, deadline=None)
@given(n=st.integers(1, 12), n_sub=st.sampled_from([1, 9]), nloc=st.sampled_from([4, 9]),
       seed=st.integers(0, 2**31 - 1))
def test_condensed_solve_loops_equal_their_twins_bitwise(n, n_sub, nloc, seed):
    rng = np.random.default_rng(seed)
    n_ctrl, dim, m = 30, 2, n * n_sub
    # magnitudes of the demo: C V ~ 1e3–1e6, masses ~ 1e-3–1, c = α_f γ Δt ~ 1e-7
    cv = 10.0 ** rng.uniform(3, 6, m)
    cv[rng.random(m) < 0.2] = 0.0                            # points outside the fluid
    node_drag = np.repeat(cv.reshape(n, n_sub).sum(axis=1)[:, None], dim, axis=1)
    mass = np.repeat(10.0 ** rng.uniform(-3, 0, n)[:, None], dim, axis=1)
    residual = rng.normal(size=(n, dim))
    fixed = rng.random((n, dim)) < 0.2
    idx = rng.integers(0, n_ctrl, (m, nloc))                 # repeats allowed, as at a corner
    val = rng.random((m, nloc))
    res_f, drag_f = rng.normal(size=(n_ctrl, 4)), rng.random((n_ctrl, 4))
    dv_fluid = rng.normal(size=(n_ctrl, 4))
    c, alpha_m = 10.0 ** rng.uniform(-8, -6), 5 / 6   # α_m of the first-order form, ρ∞ = 0.5
    args = (c, alpha_m, cv, node_drag, mass, residual, fixed, idx, val)
    want_r, want_d = res_f.copy(), drag_f.copy()
    R.condense_into_fluid(*args, MOM, VEL, want_r, want_d)
    K.condense_into_fluid(*args, MOM, VEL, res_f, drag_f, np.empty((n_ctrl, dim)),
                          np.empty(n_ctrl))
    want_out, want_update, out, update = (np.empty((n, dim)) for _ in range(4))
    R.solid_increments_into(*args, dv_fluid, VEL, want_out, want_update)
    K.solid_increments_into(*args, dv_fluid, VEL, out, update)
    for got, want in ((res_f, want_r), (drag_f, want_d), (out, want_out),
                      (update, want_update)):
        assert _bits_equal(got, want)


@settings(max_examples=40, deadline=None)
@given(n=st.integers(1, 12), n_sub=st.sampled_from([1, 9]), seed=st.integers(0, 2**31 - 1))
def test_drag_and_distribution_loops_equal_their_twins_bitwise(n, n_sub, seed):
    rng = np.random.default_rng(seed)
    n_ctrl, dim, m, nloc = 30, 2, n * n_sub, 9
    # C_P V_P of the demo's magnitude, 1e3–1e6: c = β E Δt / h² ~ 1e5–1e7, V_P ~ 1e-3–1e-2
    c, volumes = 10.0 ** rng.uniform(5, 7), 10.0 ** rng.uniform(-3, -2, n)
    weight = np.where(rng.random(n) < 0.5, 1.0, rng.random(n))   # 1 − min(d, cap): 1 undamaged
    fractions = rng.dirichlet(np.ones(n_sub))      # the cell rule's weights sum to 1
    inside = rng.random(m) > 0.2
    idx, val = rng.integers(0, n_ctrl, (m, nloc)), rng.random((m, nloc))
    fluid_state, v_solid = rng.normal(size=(n_ctrl, 4)), rng.normal(size=(n, dim))
    got = [np.empty(m), np.empty((m, dim)), np.empty((m, dim)), np.empty((n, dim)),
           np.empty((n, dim))]
    want = [np.empty_like(a) for a in got]
    args = (c, weight, volumes, fractions, inside, idx, val, fluid_state, VEL, v_solid)
    R.drag_into(*args, *want)
    K.drag_into(*args, *got)
    cv, _, drag, _, _ = got
    for values, rows in ((drag, MOM), (cv[:, None], VEL)):   # the drag's rows; its derivative
        out = rng.normal(size=(n_ctrl, 4))
        want.append(out.copy())
        R.distribute_add_into(idx, val, values, rows, want[-1])
        K.distribute_add_into(idx, val, values, rows, np.empty((n_ctrl, values.shape[1])), out)
        got.append(out)
    for g, w in zip(got, want):
        assert _bits_equal(g, w)


@settings(max_examples=40, deadline=None)
@given(n=st.integers(1, 40), seed=st.integers(0, 2**31 - 1))
def test_body_residual_loop_equals_its_twin_bitwise(n, seed):
    rng = np.random.default_rng(seed)
    dim = 2
    # masses 1e-3–1 kg/m (the demo's points), accelerations and forces over six decades
    mass = np.repeat(10.0 ** rng.uniform(-3, 0, n)[:, None], dim, axis=1)
    acc, internal, force = (rng.normal(size=(n, dim)) * 10.0 ** rng.uniform(0, 6, (n, dim))
                            for _ in range(3))
    fixed = rng.random((n, dim)) < 0.2
    got, want = np.full((n, dim), np.nan), np.full((n, dim), np.nan)
    R.body_residual_into(mass, acc, internal, force, fixed, want)
    K.body_residual_into(mass, acc, internal, force, fixed, got)
    assert _bits_equal(got, want)


@settings(max_examples=40, deadline=None)
@given(n_ctrl=st.integers(1, 30), n=st.integers(1, 12), n_sub=st.sampled_from([1, 9]),
       seed=st.integers(0, 2**31 - 1))
def test_kinetic_lumped_loops_equal_their_twins(n_ctrl, n, n_sub, seed):
    """``energy_exchange = "kinetic_lumped"``'s loops: its energy rows and dense tangent bit for
    bit, the dissipation (a sum whose order differs: numpy's is pairwise) to round-off."""
    rng = np.random.default_rng(seed)
    energy = 3                                    # the IGA fluid's energy row
    # momenta Πᵀ f of the demo's magnitude (up to 1e6 N/m per point), velocities up to 1 km/s
    sums = rng.normal(size=(n_ctrl, 2)) * 10.0 ** rng.uniform(0, 6, (n_ctrl, 1))
    state = rng.normal(size=(n_ctrl, 4)) * 1e3
    drag = 10.0 ** rng.uniform(3, 6, (n_ctrl, 4))
    got = rng.normal(size=(n_ctrl, 4))
    want = got.copy()
    R.kinetic_rows_into(sums, state, VEL, energy, want)
    K.kinetic_rows_into(sums, state, VEL, energy, got)
    assert _bits_equal(got, want)
    got, want = np.full((n_ctrl, 4, 4), np.nan), np.full((n_ctrl, 4, 4), np.nan)
    R.kinetic_tangent_into(drag, state, VEL, energy, want)
    K.kinetic_tangent_into(drag, state, VEL, energy, got)
    assert _bits_equal(got, want)
    drag_q, v_fluid = rng.normal(size=(n * n_sub, 2)), rng.normal(size=(n * n_sub, 2))
    v_solid = rng.normal(size=(n, 2))
    assert K.dissipation(drag_q, v_fluid, v_solid) == pytest.approx(
        R.dissipation(drag_q, v_fluid, v_solid), rel=1e-12, abs=1e-12 * np.abs(drag_q).sum())


@settings(max_examples=40, deadline=None)
@given(sizes=st.lists(st.integers(1, 500), min_size=1, max_size=3),
       seed=st.integers(0, 2**31 - 1))
def test_bodies_momentum_change_equals_its_twin_bitwise(sizes, seed):
    # one to three bodies of 1–500 points (the demo: one of 450), fixed rows with Δ = 0
    rng = np.random.default_rng(seed)
    masses = [np.repeat(10.0 ** rng.uniform(-3, 0, n)[:, None], 2, axis=1) for n in sizes]
    deltas = [rng.normal(size=(n, 2)) * 10.0 ** rng.uniform(-3, 3, (n, 2)) for n in sizes]
    for d in deltas:
        d[rng.random(d.shape) < 0.1] = 0.0
    want = R.bodies_momentum_change(masses, deltas)
    got = np.full(2, np.nan)
    got[:] = 0.0
    for m, d in zip(masses, deltas):
        K.add_momentum_change_into(m, d, np.empty(2), got)
    assert _bits_equal(got, want)
