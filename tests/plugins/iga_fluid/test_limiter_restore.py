"""The limiter's restoration kernels (plugins/iga_fluid/limiter_restore.py) against their numpy
twins, bit for bit (the kernels form every value as the numpy expressions do; the lumped sums
go through BLAS's ddot in both), and the restored totals against a fresh whole-field
evaluation of ∫U(Y_h)."""

import sys
from pathlib import Path

import numpy as np
import pytest

from blastfsi.core.integrator import GeneralizedAlpha
from blastfsi.core.simulation import build_background
from blastfsi.plugins.iga_fluid import limiter as L
from blastfsi.plugins.iga_fluid import limiter_restore as LR
from blastfsi.plugins.iga_fluid.config import Boundaries, GasState, IGAFluidConfig, Stabilization

sys.path.insert(0, str(Path(__file__).resolve().parents[3] / "benchmarks"))
import fluid_problems as fp  # noqa: E402

LEVELS = GeneralizedAlpha().levels   # the step levels of the scene defaults (ρ∞ = 0.5, 3 passes)
#: slip on three sides (imposed normal velocities), outflow on the right: rows of every kind
SIDES = Boundaries(left="slip", right="outflow", bottom="slip", top="slip")


def _fluid(p):
    cfg = IGAFluidConfig(lower=(0.0, 0.0), upper=(0.5, 0.4), elements=(5, 4), degree=p,
                         gas=fp.GAS, ambient=GasState(p=1.0, T=1.0), boundaries=SIDES,
                         stabilization=Stabilization(limiter=True))
    return build_background("iga_fluid", cfg, LEVELS)


def _randomised(f, seed):
    """Random admissible Y (p, T within 10 % of the ambient 1, |u_k| ≤ 0.1 of its sound speed
    1.2: a limited field's roughness, where 8 restoration passes suffice; docs/verification/
    fluid.md §5), Ẏ and α-levels, the imposed entries zero in Y as the boundaries make them,
    and a random fifth of the points with a kept velocity (as a strong coupling holds them)."""
    rng = np.random.default_rng(seed)
    n = f.n_ctrl
    b = f.block
    b.q[0][:] = np.column_stack([rng.uniform(0.9, 1.1, n), rng.uniform(-0.1, 0.1, (n, 2)),
                                 rng.uniform(0.9, 1.1, n)])
    b.q[0][b.fixed] = 0.0
    for a in (b.q[1], b.qa[0], b.qa[1]):
        a[:] = rng.normal(0.0, 1.0, a.shape)
    kept = rng.random(n) < 0.2
    f.hold_velocities(np.nonzero(kept)[0])
    return rng


def _copies(state):
    return LR.RowState(*(a.copy() for a in state))


def _assert_states_equal(s1, s2):
    for name, a1, a2 in zip(LR.RowState._fields, s1, s2):
        assert np.array_equal(a1.view(np.uint8), a2.view(np.uint8)), name


@pytest.mark.parametrize("p", [1, 2, 3])
def test_set_rows_matches_numpy(p):
    f = _fluid(p)
    rng = _randomised(f, p)
    rows = np.sort(rng.choice(f.n_ctrl, f.n_ctrl // 2, replace=False))
    y = f.block.q[0][rows]
    rho = y[:, 0] / (f.gas.R * y[:, 3])
    vel = y[:, 1:3] + rng.normal(0.0, 0.1, (rows.size, 2))
    etot = f.gas.cv * y[:, 3] * rng.uniform(0.5, 2.0, rows.size) + 0.5 * (vel ** 2).sum(axis=1)
    u = np.column_stack([rho, rho * vel[:, 0], rho * vel[:, 1], rho * etot])
    const = f._row_constants(1e-3)
    s1, s2 = _copies(f._row_state()), _copies(f._row_state())
    LR.set_rows_into(rows, u, s1, const)
    LR.set_rows(rows, u, s2, const)
    _assert_states_equal(s1, s2)
    changed = np.any(s1.y != f.block.q[0], axis=1)
    assert changed[rows].all() and not changed[np.setdiff1d(np.arange(f.n_ctrl), rows)].any()
    assert np.array_equal(s1.y[f.block.fixed], f.block.q[0][f.block.fixed])   # imposed: kept


@pytest.mark.parametrize("p", [1, 2, 3])
def test_restore_totals_matches_numpy_and_restores_the_whole_field_totals(p):
    """Rows inside bounds of 10 % slack (κ = 0.1 below) asked for totals 1e-4 off the field's
    (the size of a limited pass's defect, docs/verification/fluid.md §5): kernel and twin leave
    the same bits, every point stays inside its bounds, and a fresh whole-field evaluation
    meets the target to the restoration's 1e-13 (a tenth of the rows at their density bound:
    the correction leaves them out)."""
    f = _fluid(p)
    rng = _randomised(f, 10 + p)
    lim = f._lim
    y = f.block.q[0]
    u = np.empty((f.n_ctrl, 4))
    f._conservative_into(y, u)
    L.neighbour_bounds_into(u, lim["row_ptr"], lim["cols"], 0.1, 0.1, lim["bounds"])
    rows = np.sort(rng.choice(f.n_ctrl, f.n_ctrl // 2, replace=False))
    at_bound = rows[::10]
    lim["bounds"][at_bound, 2] = u[at_bound, 0]
    whole = np.empty(5)
    f._quadrature_totals(y, whole)
    target = whole[:4] * (1.0 + 1e-4 * np.array([1.0, 1.0, -1.0, 1.0]))
    args = (f._row_constants(1e-3), lim["mass"], lim["bounds"], f.tables)
    s1, s2 = _copies(f._row_state()), _copies(f._row_state())
    defect = np.empty(4)
    work = LR.restore_work(f.n_ctrl, f.nel)
    ok = LR.restore_totals_into(rows, target, whole, s1, *args, work, defect)
    ok2, defect2 = LR.restore_totals(rows, target, whole, s2, *args)
    _assert_states_equal(s1, s2)
    assert ok and ok2 and np.array_equal(defect, defect2)
    u_new = np.empty_like(u)
    f._conservative_into(s1.y, u_new)
    outside = np.empty(f.n_ctrl, bool)
    assert L.outside_into(u_new, lim["bounds"], outside) == 0
    left_out = rows[~work.use[:rows.size]]
    assert np.isin(at_bound, left_out).all()
    np.testing.assert_allclose(u_new[left_out], u[left_out], rtol=1e-15)  # Y ↔ U round trip
    fresh = f._quadrature_totals(s1.y)
    scale = np.abs(target)
    scale[1:3] = np.sqrt(2.0 * abs(target[0] * target[3]))
    assert np.all(np.abs(fresh - target) <= LR.RESTORED * scale), (fresh - target) / scale


@pytest.mark.parametrize("p", [1, 2])
def test_rings_match_numpy(p):
    f = _fluid(p)
    lim = f._lim
    flags = np.random.default_rng(p).random(f.n_ctrl) < 0.1
    out = np.ones_like(flags)
    LR.grow_into(flags, lim["row_ptr"], lim["cols"], out)
    assert np.array_equal(out, LR.grow(flags, lim["row_ptr"], lim["cols"]))
    assert flags.sum() < out.sum() and np.all(out[flags])
    rows = np.empty(f.n_ctrl, np.int64)
    n = LR.rows_of_into(out, rows)
    assert np.array_equal(rows[:n], np.nonzero(out)[0])


@pytest.mark.parametrize("p", [1, 2])
def test_restore_keeps_fast_kept_velocity_rows_inside_their_bounds(p):
    """Rows whose velocity is kept (a penalty's source points, a strong coupling's slaved ones)
    keep it when written, so the bounds must judge the momentum ρ' v of the corrected ρ'. Every
    row kept at 10 × the sound speed (kinetic energy 20 × the internal), asked for 3 % more mass
    and 3 % less energy: each row's ρ up and E down by about that, which the old judgement (the
    momentum left as it was) passed at ρe ≈ 0.95 ρe and wrote at ρe < 0 (the free piston's
    stop: docs/verification/free_piston.md §10). Now nothing is written outside the bounds,
    and kernel and twin agree bit for bit."""
    f = _fluid(p)
    _randomised(f, 20 + p)
    lim = f._lim
    y = f.block.q[0]
    free = ~f.block.fixed[:, 1]
    y[free, 1] = 12.0                                  # |u| = 10 c (c = 1.2)
    f.hold_velocities(np.arange(f.n_ctrl))
    u = np.empty((f.n_ctrl, 4))
    f._conservative_into(y, u)
    L.neighbour_bounds_into(u, lim["row_ptr"], lim["cols"], 0.1, 0.1, lim["bounds"])
    rows = np.arange(f.n_ctrl)
    whole = np.empty(5)
    f._quadrature_totals(y, whole)
    target = whole[:4] * np.array([1.03, 1.0, 1.0, 0.97])
    args = (f._row_constants(1e-3), lim["mass"], lim["bounds"], f.tables)
    s1, s2 = _copies(f._row_state()), _copies(f._row_state())
    LR.restore_totals_into(rows, target, whole, s1, *args, LR.restore_work(f.n_ctrl, f.nel),
                           np.empty(4))
    LR.restore_totals(rows, target, whole, s2, *args)
    _assert_states_equal(s1, s2)
    u_new = np.empty_like(u)
    f._conservative_into(s1.y, u_new)
    outside = np.empty(f.n_ctrl, bool)
    assert L.outside_into(u_new, lim["bounds"], outside) == 0
