"""The spline space: basis against scipy, partition of unity, continuity, approximation order."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.interpolate import BSpline

from blastfsi.plugins.iga_fluid import kernels as K
from blastfsi.plugins.iga_fluid.spline import (
    SplineSpace,
    greville,
    l2_error,
    l2_project,
    open_uniform_knots,
)


def _random_open_knots(rng, p, n_el, a=-0.3, b=1.7):
    inner = np.sort(rng.uniform(a, b, n_el - 1))
    return np.concatenate([np.full(p + 1, a), inner, np.full(p + 1, b)])


def _ours(knots, p, x):
    n_basis = len(knots) - p - 1
    vals = np.zeros((x.size, n_basis))
    ders = np.zeros((x.size, n_basis))
    nv, dv = np.empty(p + 1), np.empty(p + 1)
    work = np.empty((p + 1, p + 3))
    for i, xi in enumerate(x):
        s = K.find_span(knots, p, n_basis, xi)
        K.basis_d1_into(knots, p, s, xi, nv, dv, work)
        vals[i, s - p:s + 1] = nv
        ders[i, s - p:s + 1] = dv
    return vals, ders


@pytest.mark.parametrize("p", [1, 2, 3, 4])
@pytest.mark.parametrize("kind", ["uniform", "random"])
def test_basis_matches_scipy(p, kind):
    rng = np.random.default_rng(10 + p)
    knots = (open_uniform_knots(0.0, 2.0, 7, p) if kind == "uniform"
             else _random_open_knots(rng, p, 9))
    n_basis = len(knots) - p - 1
    x = np.concatenate([rng.uniform(knots[0], knots[-1], 200), knots[p:n_basis + 1]])
    ref = BSpline(knots, np.eye(n_basis), p, extrapolate=False)
    v_ref = ref(x)
    d_ref = ref.derivative()(x)
    # scipy returns NaN at the right end with extrapolate=False: use the last span's polynomial
    end = x == knots[-1]
    last = BSpline(knots, np.eye(n_basis), p, extrapolate=True)
    v_ref[end] = last(x[end] - 0.0)
    d_ref[end] = last.derivative()(x[end])
    vals, ders = _ours(knots, p, x)
    # 1e-13: the acceptance tolerance; derivatives scale with 1/h_min, so compare relatively
    np.testing.assert_allclose(vals, v_ref, rtol=0, atol=1e-13)
    scale = np.abs(d_ref).max()
    np.testing.assert_allclose(ders, d_ref, rtol=0, atol=1e-13 * scale)


@pytest.mark.parametrize("p", [1, 2, 3, 4])
def test_continuity_is_exactly_p_minus_1(p):
    """Fit each span's polynomial from p + 1 samples; derivatives 0..p−1 agree at the knots,
    the p-th jumps (maximal smoothness, C^{p−1} and no more)."""
    rng = np.random.default_rng(20 + p)
    knots = _random_open_knots(rng, p, 6, 0.0, 1.0)
    n_basis = len(knots) - p - 1
    nv, dv = np.empty(p + 1), np.empty(p + 1)
    work = np.empty((p + 1, p + 3))
    for s in range(p + 1, n_basis):            # interior knot knots[s] between spans s-1 and s
        kx = knots[s]
        pieces = []
        for span in (s - 1, s):
            a, b = knots[span], knots[span + 1]
            xs = np.linspace(a, b, p + 1)
            samples = np.empty((p + 1, p + 1))
            for i, xv in enumerate(xs):
                K.basis_d1_into(knots, p, span, xv, nv, dv, work)
                samples[i] = nv
            # polynomial per local function, in powers of (x - kx) for conditioning
            coeffs = [np.polyfit(xs - kx, samples[:, a_], p) for a_ in range(p + 1)]
            funcs = {span - p + a_: c for a_, c in enumerate(coeffs)}
            pieces.append(funcs)
        left, right = pieces
        for f in set(left) | set(right):
            cl = left.get(f, np.zeros(p + 1))
            cr = right.get(f, np.zeros(p + 1))
            for d in range(p + 1):
                # derivative d at x = kx is d! * coefficient of (x - kx)^d (highest power first)
                jump = abs(cl[p - d] - cr[p - d]) * np.prod(np.arange(1, d + 1))
                scale = max(abs(cl[p - d]), abs(cr[p - d]), 1.0) * np.prod(np.arange(1, d + 1))
                if d < p:
                    assert jump <= 1e-8 * scale, (p, s, f, d, jump)
        # some function must have a jump in the p-th derivative (not C^p)
        jumps = [abs(left.get(f, np.zeros(p + 1))[0] - right.get(f, np.zeros(p + 1))[0])
                 for f in set(left) | set(right)]
        assert max(jumps) > 1e-3 * max(np.abs(c[0]).max() for c in left.values())


@settings(max_examples=30, deadline=None)
@given(p=st.integers(1, 4), seed=st.integers(0, 10_000), rational=st.booleans())
def test_partition_of_unity_and_zero_gradient_sum(p, seed, rational):
    rng = np.random.default_rng(seed)
    w = rng.uniform(0.5, 2.0, (5 + p) * (4 + p)) if rational else None
    sp = SplineSpace((0.0, -1.0), (2.0, 0.5), (5, 4), p, w)
    pts = np.column_stack([rng.uniform(0, 2, 40), rng.uniform(-1, 0.5, 40)])
    pts[:2] = [[0.0, -1.0], [2.0, 0.5]]                 # corners belong to the domain
    idx, val, grad, inside = sp.basis_at(pts, gradients=True)
    assert inside.all()
    assert np.all(val >= -1e-15)                        # non-negative basis
    np.testing.assert_allclose(val.sum(axis=1), 1.0, rtol=0, atol=1e-14)
    np.testing.assert_allclose(grad.sum(axis=1), 0.0, rtol=0, atol=1e-12 * np.abs(grad).max())
    assert idx.min() >= 0 and idx.max() < sp.n_ctrl


@pytest.mark.parametrize("p", [1, 2, 3])
def test_greville_reproduces_linear_fields(p):
    """Σ_A x_A N_A(x) = x with x_A the Greville abscissae (linear precision of B-splines)."""
    sp = SplineSpace((0.0, 0.0), (1.0, 2.0), (4, 3), p)
    rng = np.random.default_rng(3)
    pts = np.column_stack([rng.random(30), 2 * rng.random(30)])
    idx, val, _, _ = sp.basis_at(pts)
    lin = 2.0 * sp.control_points[:, 0] - 3.0 * sp.control_points[:, 1] + 0.5
    np.testing.assert_allclose(np.sum(val * lin[idx], axis=1),
                               2.0 * pts[:, 0] - 3.0 * pts[:, 1] + 0.5, atol=1e-13)
    np.testing.assert_allclose(greville(open_uniform_knots(0, 1, 4, p), p)[[0, -1]], [0, 1])


def test_rational_gradient_matches_finite_differences():
    rng = np.random.default_rng(7)
    p = 2
    w = rng.uniform(0.5, 2.0, (4 + p) * (3 + p))
    sp = SplineSpace((0.0, 0.0), (1.0, 1.0), (4, 3), p, w)
    x = np.array([[0.37, 0.61]])
    h = 1e-6                                            # central difference step, error O(h²)
    _, _, grad, _ = sp.basis_at(x, gradients=True)
    for d in range(2):
        e = np.zeros((1, 2))
        e[0, d] = h
        _, vp, _, _ = sp.basis_at(x + e)
        _, vm, _, _ = sp.basis_at(x - e)
        np.testing.assert_allclose(grad[0, :, d], (vp - vm)[0] / (2 * h), atol=1e-7)


@pytest.mark.parametrize("p", [1, 2, 3, 4])
def test_l2_projection_converges_at_rate_p_plus_1(p, capsys):
    def f(x):
        return np.sin(2.0 * x[:, 0] + 0.5) * np.cos(1.5 * x[:, 1])

    errors = []
    ns = [4, 8, 16]
    for n in ns:
        sp = SplineSpace((0.0, 0.0), (1.0, 1.0), (n, n), p)
        errors.append(l2_error(sp, l2_project(sp, f), f))
    rates = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    with capsys.disabled():
        print(f"\nL2 projection p={p}: errors {[f'{e:.3e}' for e in errors]}, "
              f"rates {np.round(rates, 3).tolist()}")
    # the optimal rate is p + 1; allow 0.25 below it (pre-asymptotic coarse grids)
    assert rates[-1] >= p + 1 - 0.25, (errors, rates)
    assert errors[-1] < 1e-2 ** (p / 2 + 0.5)      # and it is small in absolute terms


def test_outside_points_flagged():
    sp = SplineSpace((0.0, 0.0), (1.0, 1.0), (3, 3), 2)
    idx, val, grad, inside = sp.basis_at(np.array([[-0.1, 0.5], [0.5, 1.0 + 1e-12],
                                                   [0.5, 0.5]]), gradients=True)
    assert inside.tolist() == [False, False, True]
    assert np.all(val[:2] == 0) and np.all(grad[:2] == 0) and np.all(idx[:2] == 0)
