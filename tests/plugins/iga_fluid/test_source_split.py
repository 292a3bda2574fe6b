"""The source points' loops (plugins/iga_fluid/source_split.py) against their numpy twins, the
former numpy form of ``IGAFluid._exempt_sources`` and ``split_source_increment``: the same
arrays to the bit, inadmissible, zero-density and non-finite states included."""

import numpy as np
import pytest

from blastfsi.plugins.iga_fluid import limiter_restore as LR
from blastfsi.plugins.iga_fluid import source_split as SS

R, CV = 287.05, 717.625      # the ideal gas of the demo (γ = 1.4): any positive pair would do


def _bits(a):
    return np.ascontiguousarray(a).view(np.uint64)


def _rows(sourced):
    buffer = np.empty(sourced.size, dtype=np.int64)
    return buffer[:LR.rows_of_into(sourced, buffer)]


def _states(rng, n):
    """(p, u1, u2, T) rows: mostly ordinary, some with p ≤ 0 or T ≤ 0 (inadmissible
    conservative states), a zero temperature (ρ = inf) and NaN."""
    y = np.column_stack([rng.uniform(-2e4, 1e6, n), rng.normal(0, 300, n),
                         rng.normal(0, 300, n), rng.uniform(-50, 3000, n)])
    y[rng.random(n) < 0.05, 3] = 0.0
    y[rng.random(n) < 0.03, rng.integers(0, 4)] = np.nan
    return y


@pytest.mark.parametrize("seed", range(6))
def test_own_part_equals_the_numpy_form_bitwise(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 300))
    y, coupling_y = _states(rng, n), rng.normal(0, 1, (n, 4)) * [1e5, 50, 50, 500]
    sourced = rng.random(n) < 0.4
    u_high = rng.normal(0, 1, (n, 4)) * [1, 300, 300, 3e5]     # a third or so inadmissible
    u_own = rng.normal(size=(n, 4))
    expect = [u_own.copy(), u_high.copy(), sourced.copy()]
    with np.errstate(all="ignore"):
        limited_twin = SS.own_part(y, coupling_y, sourced, R, CV, *expect)
    got = [u_own.copy(), u_high.copy(), sourced.copy()]
    limited = SS.own_part_into(y, coupling_y, _rows(sourced), R, CV, np.empty((n, 4)),
                               np.empty((n, 4)), *got)
    assert limited == limited_twin
    for a, b in zip(got[:2], expect[:2]):
        np.testing.assert_array_equal(_bits(a), _bits(b))
    np.testing.assert_array_equal(got[2], expect[2])
    if seed == 0:
        assert limited and not got[2][sourced].all()   # the test reaches the limited branch


@pytest.mark.parametrize("seed", range(6))
def test_coupling_part_equals_the_numpy_form_bitwise(seed):
    rng = np.random.default_rng(100 + seed)
    n = int(rng.integers(1, 300))
    lhs = rng.normal(size=(n, 4, 4)) + 4.0 * np.eye(4)
    residual, delta = rng.normal(size=(n, 4)), rng.normal(size=(n, 4))
    fixed = rng.random((n, 4)) < 0.1
    sourced = rng.random(n) < 0.5
    sourced[0] = True
    scale = float(rng.uniform(1e-8, 1e-6))
    start = rng.normal(size=(n, 4))
    expect = start.copy()
    SS.coupling_part(lhs, residual, delta, fixed, sourced, scale, expect)
    rows = _rows(sourced)
    a, b = np.empty((n, 4, 4)), np.empty((n, 4, 1))
    SS.gather_system_into(lhs, residual, rows, a, b)
    own = np.linalg.solve(a[:rows.size], b[:rows.size])
    got = start.copy()
    SS.add_coupling_part_into(own, delta, fixed, rows, scale, got)
    np.testing.assert_array_equal(_bits(got), _bits(expect))
    assert not np.array_equal(got[sourced], start[sourced])    # it changed something
    np.testing.assert_array_equal(got[~sourced], start[~sourced])


@pytest.mark.parametrize("seed", range(6))
def test_floor_test_equals_the_numpy_form(seed):
    # states near the floor (ρ and ρe around κ × the reference's), zero density, NaN and inf
    from blastfsi.plugins.iga_fluid.limiter_sources import below_floor

    rng = np.random.default_rng(200 + seed)
    n, kappa = int(rng.integers(1, 300)), 0.1
    reference = np.column_stack([rng.uniform(0.1, 2, n), rng.normal(0, 100, n),
                                 rng.normal(0, 100, n), rng.uniform(1e5, 3e5, n)])
    u = reference * rng.uniform(0.0, 0.25, (n, 1))
    u[rng.random(n) < 0.05, 0] = 0.0
    u[rng.random(n) < 0.05, rng.integers(0, 4)] = np.nan
    u[rng.random(n) < 0.05, rng.integers(0, 4)] = np.inf
    sourced = rng.random(n) < 0.6
    want, got = np.zeros(n, bool), np.ones(n, bool)
    found_twin = below_floor(u, reference, kappa, sourced, want)
    assert SS.below_floor_into(u, reference, kappa, sourced, got) == found_twin
    np.testing.assert_array_equal(got, want)
    if seed == 0:
        assert want.any() and not want.all()
