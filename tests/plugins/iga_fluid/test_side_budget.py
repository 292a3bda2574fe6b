"""The side budget's loops equal the numpy operations they replace, bit for bit."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from blastfsi.plugins.iga_fluid import kernels as K
from blastfsi.plugins.iga_fluid.budget import (
    SIDES,
    _add_reaction_into,
    _completed_reactions_into,
    _constrain_into,
    column_sums_into,
    completed_reactions,
    normal_fluxes,
)


def _random_sides(rng, n_ctrl):
    """A fixed side (or −1: a free row) for each entry of (n_ctrl, 4), and the budget's
    ``flat`` indices of the fixed entries and their ``key`` side * 4 + column."""
    side = rng.integers(-1, len(SIDES), (n_ctrl, 4))
    flat = np.flatnonzero(side.ravel() >= 0)
    return side, flat, side.ravel()[flat] * 4 + flat % 4


@settings(max_examples=40, deadline=None)
@given(n_ctrl=st.integers(1, 40), seed=st.integers(0, 2**31 - 1))
def test_reaction_sums_equal_bincount_bitwise(n_ctrl, seed):
    rng = np.random.default_rng(seed)
    side, flat, key = _random_sides(rng, n_ctrl)
    residual = rng.normal(size=(n_ctrl, 4)) * 10.0 ** rng.uniform(-3, 3, (n_ctrl, 4))
    reaction = rng.normal(size=(len(SIDES), 4))
    # the array form: np.take, then np.bincount added to the reactions
    want = reaction.ravel() + np.bincount(key, weights=residual.ravel()[flat],
                                          minlength=reaction.size)
    _add_reaction_into(residual.reshape(-1), flat, key, np.empty(reaction.size),
                       reaction.reshape(-1))
    assert np.array_equal(reaction.ravel().view(np.int64), want.view(np.int64))


@settings(max_examples=40, deadline=None)
@given(n_ctrl=st.integers(1, 40), seed=st.integers(0, 2**31 - 1))
def test_constrain_equals_reaction_then_product_bitwise(n_ctrl, seed):
    # the model's constrain as it was: add_reaction's bincount, then residual *= free; with
    # negative entries on fixed rows (−0.0 after the product), an inf and a NaN
    rng = np.random.default_rng(seed)
    side, flat, key = _random_sides(rng, n_ctrl)
    free = (side < 0).astype(float)
    residual = rng.normal(size=(n_ctrl, 4)) * 10.0 ** rng.uniform(-3, 3, (n_ctrl, 4))
    residual.ravel()[rng.integers(0, residual.size, 2)] = [np.inf, np.nan]
    reaction = rng.normal(size=(len(SIDES), 4))
    want_reaction = reaction.ravel() + np.bincount(key, weights=residual.ravel()[flat],
                                                   minlength=reaction.size)
    with np.errstate(invalid="ignore"):  # inf × 0 on a fixed row is NaN in both forms
        want_residual = residual * free
    _constrain_into(residual, free, flat, key, np.empty(reaction.size), reaction)
    assert np.array_equal(reaction.ravel().view(np.int64), want_reaction.view(np.int64))
    assert np.array_equal(residual.view(np.int64), want_residual.view(np.int64))


def _one_side_flux(y, thermo, normals, weights):
    """∮F·n of one side in the form the budget had (one side's arrays at a time)."""
    rho = thermo[:, K.RHO]
    un = y[:, 1] * normals[:, 0] + y[:, 2] * normals[:, 1]
    wu = weights * un
    e_tot = thermo[:, K.E_INT] + 0.5 * (y[:, 1] ** 2 + y[:, 2] ** 2)
    return np.array([wu @ rho, wu @ (rho * y[:, 1]) + weights @ (y[:, 0] * normals[:, 0]),
                     wu @ (rho * y[:, 2]) + weights @ (y[:, 0] * normals[:, 1]),
                     wu @ (rho * e_tot + y[:, 0])])


@settings(max_examples=30, deadline=None)
@given(sizes=st.lists(st.integers(1, 130), min_size=4, max_size=4),
       seed=st.integers(0, 2**31 - 1))
def test_all_sides_at_once_equal_each_side_alone_bitwise(sizes, seed):
    # sizes up to 130 points a side: the BLAS dot's unrolled blocks and its tail both occur
    rng = np.random.default_rng(seed)
    bounds = np.cumsum([0] + sizes)
    m = bounds[-1]
    y = np.column_stack([rng.uniform(1e4, 1e6, m), rng.normal(0, 300, (m, 2)),
                         rng.uniform(250, 3000, m)])
    thermo = rng.uniform(0.1, 1e6, (m, K.N_THERMO))
    normals = rng.choice([-1.0, 0.0, 1.0], (m, 2))
    weights = rng.uniform(0.0, 1e-3, m)
    out = np.empty((len(SIDES), 4))
    normal_fluxes(y, thermo, normals, weights, bounds, out)
    for s in range(len(SIDES)):
        seg = slice(bounds[s], bounds[s + 1])
        # each side on its own arrays (fresh, as the per-side work arrays were)
        want = _one_side_flux(y[seg].copy(), thermo[seg].copy(), normals[seg].copy(),
                              weights[seg].copy())
        assert out[s].tobytes() == want.tobytes()


@settings(max_examples=40, deadline=None)
@given(n=st.integers(1, 3000), k=st.integers(2, 6), seed=st.integers(0, 2**31 - 1))
def test_column_sums_equal_numpys_sum_over_rows_bitwise(n, k, seed):
    rng = np.random.default_rng(seed)
    a = rng.normal(size=(n, k)) * 10.0 ** rng.uniform(-3, 3, (n, k))
    out = np.empty(k)
    column_sums_into(a, out)
    assert out.tobytes() == a.sum(axis=0).tobytes()


@settings(max_examples=60, deadline=None)
@given(n_ctrl=st.integers(1, 60), seed=st.integers(0, 2**31 - 1))
def test_completed_reactions_equal_einsum_and_bincount_bitwise(n_ctrl, seed):
    # rates' completion of the fixed rows by α_m M̃ Δ: the loop against the numpy form it
    # replaced (fancy indexing, np.einsum's dot of four, np.bincount), entries of mixed
    # magnitudes and signs so that the order of the four products' sum shows
    rng = np.random.default_rng(seed)
    side, flat, key = _random_sides(rng, n_ctrl)
    node, col = flat // 4, flat % 4
    scale = 10.0 ** rng.uniform(-8, 8, (n_ctrl, 4))
    y_end, y_eval = rng.normal(size=(n_ctrl, 4)) * scale, rng.normal(size=(n_ctrl, 4)) * scale
    mass = rng.normal(size=(n_ctrl, 4, 4)) * 10.0 ** rng.uniform(-6, 6, (n_ctrl, 4, 4))
    reaction = rng.normal(size=len(SIDES) * 4)
    gamma_dt, alpha_m = float(rng.uniform(1e-9, 1e-6)), float(rng.uniform(0.5, 1.5))
    want = completed_reactions(y_end, y_eval, mass, node, col, key, gamma_dt, alpha_m, reaction)
    got = np.empty(reaction.size)
    _completed_reactions_into(y_end, y_eval, mass, node, col, key, gamma_dt, alpha_m, reaction,
                              np.empty(reaction.size), got)
    assert np.array_equal(got.view(np.int64), want.view(np.int64))


def test_completed_reactions_order_is_that_of_einsum():
    # four products whose sum depends on the order: (p0 + p2) + (p1 + p3) = 2 here, the
    # sequential ((p0 + p1) + p2) + p3 = 1 (1e16 + 1 rounds to 1e16); np.einsum gives 2
    mass = np.array([[[1.0, 1.0, -1.0, 1.0]]] * 1)
    delta = np.array([[1e16, 1.0, 1e16, 1.0]])        # products 1e16, 1, −1e16, 1
    args = (delta, np.zeros_like(delta), mass, np.array([0]), np.array([0]), np.array([0]),
            1.0, 1.0, np.zeros(16))
    assert completed_reactions(*args)[0] == 2.0
    got = np.empty(16)
    _completed_reactions_into(*args[:-1], np.zeros(16), np.empty(16), got)
    assert got[0] == 2.0
