"""The penalty coupling's loops (coupling/penalty_kernels.py) equal their array twins bit for bit.

The twin is the array form ``PenaltySystem.solve_increments`` had before the loops, with Π and Πᵀ
as scipy CSR products (the products ``PointTransfer`` reproduces bitwise,
tests/coupling/test_transfer.py).
"""

import numpy as np
import scipy.sparse as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from blastfsi.coupling.penalty_kernels import (
    condense_into_fluid,
    distribute_add_into,
    drag_into,
    solid_increments_into,
)

MOM = VEL = [1, 2]  # the IGA fluid's momentum rows and velocity columns of Y = (p, u, v, T)


def _twin(c, alpha_m, cv, node_drag, mass, residual, fixed, idx, val, res_f, drag_f, dv_fluid):
    n, dim = residual.shape
    m, nloc = idx.shape
    n_sub = m // n
    pi = sp.csr_matrix((val.ravel(), idx.ravel(), np.arange(0, m * nloc + 1, nloc)),
                       shape=(m, res_f.shape[0]))
    pi_t = pi.T.tocsr()
    k = c * np.broadcast_to(cv[:, None], (cv.size, dim))
    k_node = c * node_drag
    s = alpha_m * mass
    fixed_q = np.repeat(fixed, n_sub, axis=0)
    share = np.where(fixed_q, 0.0, k / np.repeat(s + k_node, n_sub, axis=0))
    kept = np.where(fixed_q, k, k * np.repeat(s / (s + k_node), n_sub, axis=0))
    res_f[:, MOM] += pi_t @ (share * np.repeat(residual, n_sub, axis=0))
    for j, v in enumerate(VEL):
        drag_f[:, v] += (pi_t @ kept[:, j:j + 1])[:, 0] / c
    update = np.empty((n, dim))
    (k * (pi @ dv_fluid[:, VEL])).reshape(n, n_sub, -1).sum(axis=1, out=update)
    out = update - residual
    out /= s + k_node
    out[fixed] = 0.0
    update -= k_node * out
    return out, update


@settings(max_examples=60, deadline=None)
@given(n=st.integers(1, 12), n_sub=st.sampled_from([1, 9]), nloc=st.sampled_from([4, 9]),
       seed=st.integers(0, 2**31 - 1))
def test_condensed_solve_loops_equal_the_array_form_bitwise(n, n_sub, nloc, seed):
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
    want_r, want_d = res_f.copy(), drag_f.copy()
    want_out, want_update = _twin(c, alpha_m, cv, node_drag, mass, residual, fixed, idx, val,
                                  want_r, want_d, dv_fluid)
    sums = np.zeros((n_ctrl, dim)), np.zeros(n_ctrl)
    condense_into_fluid(c, alpha_m, cv, node_drag, mass, residual, fixed, idx, val,
                        np.array(MOM), np.array(VEL), res_f, drag_f, *sums)
    out, update = np.empty((n, dim)), np.empty((n, dim))
    solid_increments_into(c, alpha_m, cv, node_drag, mass, residual, fixed, idx, val, dv_fluid,
                          np.array(VEL), out, update)
    for got, want in ((res_f, want_r), (drag_f, want_d), (out, want_out),
                      (update, want_update)):
        assert np.array_equal(got.view(np.int64), want.view(np.int64))


@settings(max_examples=40, deadline=None)
@given(n=st.integers(1, 12), n_sub=st.sampled_from([1, 9]), seed=st.integers(0, 2**31 - 1))
def test_drag_and_distribution_loops_equal_the_array_form_bitwise(n, n_sub, seed):
    rng = np.random.default_rng(seed)
    n_ctrl, dim, m, nloc = 30, 2, n * n_sub, 9
    cv_node = 10.0 ** rng.uniform(3, 6, n)       # C V_P of the demo's magnitude
    fractions = rng.dirichlet(np.ones(n_sub))      # the cell rule's weights sum to 1
    inside = rng.random(m) > 0.2
    idx, val = rng.integers(0, n_ctrl, (m, nloc)), rng.random((m, nloc))
    fluid_state, v_solid = rng.normal(size=(n_ctrl, 4)), rng.normal(size=(n, dim))
    pi = sp.csr_matrix((val.ravel(), idx.ravel(), np.arange(0, m * nloc + 1, nloc)),
                       shape=(m, n_ctrl))
    pi_t = pi.T.tocsr()
    # the array form (PenaltySystem._solid_residual and evaluate before the loops)
    want_cv = np.empty(m)
    np.multiply(cv_node[:, None], fractions[None], out=want_cv.reshape(n, n_sub))
    want_cv[~inside] = 0.0
    want_vf = pi @ fluid_state[:, VEL]
    want_drag = want_vf - np.repeat(v_solid, n_sub, axis=0)
    want_drag *= want_cv[:, None]
    want_force = np.empty((n, dim))
    want_drag.reshape(n, n_sub, -1).sum(axis=1, out=want_force)
    res_f, drag_f = rng.normal(size=(n_ctrl, 4)), rng.random((n_ctrl, 4))
    want_r, want_d = res_f.copy(), drag_f.copy()
    want_r[:, MOM] += pi_t @ want_drag
    rows = (pi_t @ want_cv[:, None])[:, 0]
    for v in VEL:
        want_d[:, v] += rows

    cv, vf, drag, force = np.empty(m), np.empty((m, dim)), np.empty((m, dim)), np.empty((n, dim))
    drag_into(cv_node, fractions, inside, idx, val, fluid_state, np.array(VEL), v_solid, cv, vf,
              drag, force)
    sums = np.empty((n_ctrl, dim))
    distribute_add_into(idx, val, drag, np.array(MOM), sums, res_f)
    distribute_add_into(idx, val, cv[:, None], np.array(VEL), sums, drag_f)
    for got, want in ((cv, want_cv), (vf, want_vf), (drag, want_drag), (force, want_force),
                      (res_f, want_r), (drag_f, want_d)):
        assert np.array_equal(got.view(np.int64), want.view(np.int64))
