"""The limiter's per-call kernels of session 7 (plugins/iga_fluid/limiter_graph.py,
limiter_pairs.py, limiter_states.py) against the kernels they replace, bit for bit (the same
expressions in the same order), and against their plain-numpy twins."""

import sys
from pathlib import Path

import numpy as np
import pytest

from blastfsi.core.integrator import GeneralizedAlpha
from blastfsi.core.simulation import build_background
from blastfsi.plugins.iga_fluid import limiter as L
from blastfsi.plugins.iga_fluid import limiter_graph as LG
from blastfsi.plugins.iga_fluid import limiter_pairs as LP
from blastfsi.plugins.iga_fluid import limiter_states as LS
from blastfsi.plugins.iga_fluid import reference as R
from blastfsi.plugins.iga_fluid.config import (
    Boundaries,
    GasState,
    IGAFluidConfig,
    Stabilization,
)

sys.path.insert(0, str(Path(__file__).resolve().parents[3] / "benchmarks"))
import fluid_problems as fp  # noqa: E402

LEVELS = GeneralizedAlpha().levels   # the step levels of the scene defaults (ρ∞ = 0.5, 3 passes)
GAMMA = 1.4                          # fp.GAS's
#: every row kind: inflow (imposed whole), slip (imposed normal velocity), outflow
SIDES = Boundaries(left="inflow", right="outflow", bottom="slip", top="slip")


def _fluid(p, n=(6, 5)):
    cfg = IGAFluidConfig(lower=(0.0, 0.0), upper=(0.6, 0.5), elements=n, degree=p, gas=fp.GAS,
                         ambient=GasState(p=1.0, T=1.0), boundaries=SIDES,
                         inflow=GasState(p=2.0, u=(0.5, 0.0), T=1.5),
                         stabilization=Stabilization(limiter=True))
    return build_background("iga_fluid", cfg, LEVELS)


def _states(f, seed):
    """Conservative states with jumps of 1e3 in p and 1e2 in ρ between neighbours."""
    rng = np.random.default_rng(seed)
    n = f.n_ctrl
    rho = 10.0 ** rng.uniform(-1, 1, n)
    vel = rng.uniform(-2, 2, (n, 2))
    p = 10.0 ** rng.uniform(-1.5, 1.5, n)
    return np.column_stack([rho, rho * vel[:, 0], rho * vel[:, 1],
                            p / (GAMMA - 1) + 0.5 * rho * (vel ** 2).sum(axis=1)])


def _y(f, seed):
    """Random Y = (p, u1, u2, T) within a factor 10 of the ambient, |u| ≤ 2."""
    rng = np.random.default_rng(seed)
    n = f.n_ctrl
    return np.column_stack([10.0 ** rng.uniform(-1, 1, n), rng.uniform(-2, 2, (n, 2)),
                            10.0 ** rng.uniform(-1, 1, n)])


def _bits_equal(a, b):
    return np.array_equal(np.ascontiguousarray(a).view(np.uint8),
                          np.ascontiguousarray(b).view(np.uint8))


@pytest.mark.parametrize("p", [1, 2, 3])
def test_graph_viscosity_matches_the_per_call_kernel_and_numpy(p):
    f = _fluid(p)
    lim = f._lim
    u = _states(f, p)
    d_old, d_new, d_np = (np.empty(lim["cols"].size) for _ in range(3))
    L.graph_viscosity_into(u, lim["row_ptr"], lim["cols"], lim["c"], GAMMA, d_old)
    LG.graph_viscosity_into(u, lim["row_ptr"], lim["cols"], f._graph_work(), GAMMA, d_new)
    R.graph_viscosity_into(u, lim["row_ptr"], lim["cols"], lim["c"], GAMMA, d_np)
    assert _bits_equal(d_new, d_old)
    # the numpy twin's vectorised p^(−z) and powers round differently: 1e-13 of d
    np.testing.assert_allclose(d_new, d_np, rtol=1e-13, atol=0)


@pytest.mark.parametrize("p", [1, 2])
def test_imposed_rows_match_numpy_and_the_rows_imposed(p):
    f = _fluid(p)
    lim = f._lim
    assert lim["fixed_all"].size and lim["fixed_u"][1].size     # inflow and slip rows here
    u = _states(f, 10 + p)
    y_imposed = f.block.q[0]
    f._conservative_into(y_imposed, lim["u_lim"])
    out = np.empty_like(u)
    args = (u, y_imposed, lim["fixed_u"][0], lim["fixed_u"][1], lim["fixed_all"], lim["u_lim"])
    LG.impose_rows_into(*args, out)
    assert _bits_equal(out, LG.impose_rows(*args))
    # slip: v = 0 at the bottom and top walls, ρ kept (the corners are inflow's: imposed whole)
    rows = np.setdiff1d(lim["fixed_u"][1], lim["fixed_all"])
    assert np.all(out[rows, 2] == 0.0) and _bits_equal(out[rows, 0], u[rows, 0])
    inflow = lim["fixed_all"]
    assert _bits_equal(out[inflow], lim["u_lim"][inflow])


@pytest.mark.parametrize("p", [1, 3])
def test_conservative_states_match_the_gas_model_s_numpy_expressions(p):
    """The kernel against the expressions the fluid formed with the gas model's table (the
    numpy twin), bit for bit, a point at T = 0 included (inf and nan where numpy has them)."""
    f = _fluid(p)
    y = _y(f, 20 + p)
    y[3, 3] = 0.0
    out = np.empty_like(y)
    LS.conservative_into(y, f.gas.R, f.gas.cv, out)
    th = np.empty((f.n_ctrl, 7))
    with np.errstate(all="ignore"):
        R.ideal_gas_thermo_into(y[:, 0], y[:, 3], f.gas.R, f.gas.cv, GAMMA, th)
    rho = th[:, 0]
    assert _bits_equal(out, LS.conservative(y, f.gas.R, f.gas.cv))
    assert _bits_equal(out[:, 0], rho) and not np.isfinite(out[3]).all()


@pytest.mark.parametrize("p", [1, 2])
def test_outside_test_matches_numpy_and_leaves_out_the_exempt_points(p):
    f = _fluid(p)
    lim = f._lim
    u = _states(f, 30 + p)
    bounds = np.empty((f.n_ctrl, L.N_BOUNDS))
    # κ = 0.9, no slack: tight bounds, so that many random points break them
    L.neighbour_bounds_into(u, lim["row_ptr"], lim["cols"], 0.9, 0.0, bounds)
    u_iter = u * np.random.default_rng(p).uniform(0.8, 1.2, u.shape)
    u_iter[5, 0] = np.nan
    exempt = np.zeros(f.n_ctrl, bool)
    exempt[::3] = True
    mask = np.empty(f.n_ctrl, bool)
    count = LS.outside_free_into(u_iter, bounds, exempt, mask)
    plain = np.empty(f.n_ctrl, bool)
    L.outside_into(u_iter, bounds, plain)
    assert np.array_equal(mask, plain & ~exempt) and count == mask.sum() > 0
    assert np.array_equal(mask, LS.outside_free(u_iter, bounds, exempt)) and mask[5]


@pytest.mark.parametrize("p", [1, 2, 3])
def test_whole_totals_match_the_quadrature_totals(p):
    """The one-kernel totals against the fluid's three-kernel evaluation, bit for bit, and
    against the numpy twin to round-off of the sums."""
    f = _fluid(p)
    y = _y(f, 40 + p)
    old = f._quadrature_totals(y).copy()
    new = f._whole_totals(y, np.empty(4))
    assert _bits_equal(new, old)
    twin = LS.whole_totals(y, f.elem_ctrl, f.elem_tab, f.tab_N, f.qp_weights, f.gas.R, f.gas.cv)
    np.testing.assert_allclose(new, twin, rtol=1e-13, atol=1e-13 * np.abs(old).max())


def _limiting_case(p, seed):
    """An admissible low-order state, its bounds (κ = 0.1, 10 % slack), a high-order state
    (perturbed by 1 %, and by 50 % at a fifth of the points: some outside), antisymmetric pair
    fluxes, and every third point outside its bounds exempt."""
    f = _fluid(p, n=(10, 8))
    lim = f._lim
    rng = np.random.default_rng(seed)
    u_low = _states(f, seed)
    bounds = np.empty((f.n_ctrl, L.N_BOUNDS))
    L.neighbour_bounds_into(u_low, lim["row_ptr"], lim["cols"], 0.1, 0.1, bounds)
    size = np.where(rng.random(f.n_ctrl) < 0.2, 0.5, 0.01)[:, None]
    u_high = u_low * (1.0 + size * rng.normal(0.0, 1.0, u_low.shape))
    pairs = lim["pairs"]
    flux = rng.normal(0.0, 0.2, (lim["cols"].size, 4)) * np.abs(u_low).mean(axis=0)
    flux -= flux[pairs.transpose]
    outside = np.empty(f.n_ctrl, bool)
    L.outside_into(u_high, bounds, outside)
    exempt = np.zeros(f.n_ctrl, bool)
    exempt[np.nonzero(outside)[0][1::3]] = True
    return f, u_low, u_high, bounds, flux, outside & ~exempt, exempt


@pytest.mark.parametrize("p, seed", [(1, 4), (2, 5), (3, 6)])
def test_lazy_pair_limits_match_the_eager_kernels_and_numpy(p, seed):
    """The limits, the set S and its size: bit for bit those of the eager pair steps (every
    pair, exempt rows at 1) followed by pair_limits_into; the set equal to the numpy twins'
    (closed-form roots: their limits within 1e-9 of the kernels' bisection/roots, as in
    test_limiter.py); fewer steps computed than the eager 2 per pair."""
    f, u_low, u_high, bounds, flux, start, exempt = _limiting_case(p, seed)
    lim, pairs = f._lim, f._lim["pairs"]
    rp, cols, m, tr = lim["row_ptr"], lim["cols"], lim["mass"], pairs.transpose
    nnz, n = cols.size, f.n_ctrl
    free_pairs = np.repeat(exempt, np.diff(rp))
    steps, back = np.empty(nnz), np.empty(nnz)
    L.pair_steps_into(u_low, u_high, flux, m, rp, cols, bounds, steps, back)
    steps[free_pairs] = back[free_pairs] = 1.0
    s_eager, l_eager = start.copy(), np.empty(nnz)
    n_eager = L.pair_limits_into(steps, back, rp, cols, tr, s_eager, l_eager)
    s_lazy, l_lazy = start.copy(), np.empty(nnz)
    have_steps, have_back = np.empty(n, bool), np.empty(nnz, bool)
    n_lazy = LP.lazy_pair_limits_into(u_low, u_high, flux, m, rp, cols, bounds, tr, exempt,
                                      s_lazy, np.empty(nnz), np.empty(nnz), have_steps,
                                      have_back, l_lazy)
    assert n_lazy == n_eager > start.sum() and np.array_equal(s_lazy, s_eager)
    assert _bits_equal(l_lazy, l_eager) and not (s_lazy & exempt).any()
    # steps computed: the rows of S towards the base, and back the pairs below 1 of rows
    # while they were outside S
    assert np.array_equal(have_steps, s_lazy)
    assert np.diff(rp)[s_lazy].sum() + have_back.sum() < 2 * nnz
    steps_np, back_np = np.empty(nnz), np.empty(nnz)
    R.pair_steps_into(u_low, u_high, flux, m, rp, cols, bounds, steps_np, back_np)
    steps_np[free_pairs] = back_np[free_pairs] = 1.0
    s_np, l_np = start.copy(), np.empty(nnz)
    assert R.pair_limits_into(steps_np, back_np, rp, cols, tr, s_np, l_np) == n_lazy
    assert np.array_equal(s_np, s_lazy) and np.abs(l_np - l_lazy).max() < 1e-9
