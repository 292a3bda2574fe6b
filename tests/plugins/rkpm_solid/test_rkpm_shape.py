"""RK shape functions: kernel values, numba/numpy twins, reproduction (hypothesis)."""

import numpy as np
import pytest
import scipy.sparse
from hypothesis import given, settings
from hypothesis import strategies as st

from blastfsi.core.errors import SceneError
from blastfsi.plugins.geometry.cloud import rectangle
from blastfsi.plugins.rkpm_solid import kernels, reference
from blastfsi.plugins.rkpm_solid.shape import BASIS_SIZE, neighbours, shape_values

H = 0.1
NODES = rectangle([0.0, 0.0], [1.0, 0.6], H).positions  # 10 × 6 cell centroids


def test_cubic_bspline_hand_values():
    # φ(0) = 1; φ(¼) = 1 − 6/16 + 6/64 = 0.71875; φ(½) = 1 − 1.5 + 0.75 = 0.25 = 2(½)³;
    # φ(¾) = 2(¼)³ = 0.03125; φ(1) = 0
    for z, want in [(0.0, 1.0), (0.25, 0.71875), (0.5, 0.25), (0.75, 0.03125), (1.0, 0.0),
                    (1.5, 0.0)]:
        assert kernels.cubic_bspline(z) == pytest.approx(want, abs=1e-15)
        assert reference.cubic_bspline(z) == pytest.approx(want, abs=1e-15)


@pytest.mark.parametrize("order", [1, 2])
@pytest.mark.parametrize("rect", [True, False])
def test_rk_values_kernel_matches_numpy(order, rect):
    rng = np.random.default_rng(0)
    pts = rng.uniform([0, 0], [1.0, 0.6], size=(40, 2))
    a = (2.5 if order == 1 else 3.0) * H
    off, nbr, val = shape_values(pts, NODES, a, rect, order)
    ref = reference.rk_values(pts, NODES, off, nbr, a, rect, BASIS_SIZE[order])
    assert np.max(np.abs(val - ref)) < 1e-12


def test_neighbours_are_exactly_the_support():
    rng = np.random.default_rng(1)
    pts = rng.uniform([0, 0], [1.0, 0.6], size=(30, 2))
    for rect in (True, False):
        off, nbr = neighbours(pts, NODES, 0.25, rect)
        for p in range(len(pts)):
            z = (pts[p] - NODES) / 0.25
            inside = (np.abs(z).max(1) < 1) if rect else (np.linalg.norm(z, axis=1) < 1)
            assert set(nbr[off[p]:off[p + 1]]) == set(np.nonzero(inside)[0])


def _reproduce(pts, order, rect, coef_fn):
    a = (2.5 if order == 1 else 3.0) * H
    off, nbr, val = shape_values(pts, NODES, a, rect, order)
    rows = np.repeat(np.arange(len(pts)), np.diff(off))
    return np.bincount(rows, val * coef_fn(NODES[nbr]), minlength=len(pts))


points = st.lists(st.tuples(st.floats(0.0, 1.0), st.floats(0.0, 0.6)), min_size=1,
                  max_size=20).map(np.array)
coeffs = st.lists(st.floats(-10, 10), min_size=6, max_size=6).map(np.array)


@settings(max_examples=40, deadline=None)
@given(pts=points, c=coeffs, rect=st.booleans())
def test_linear_basis_reproduces_linear_fields(pts, c, rect):
    def p(x):
        return c[0] + c[1] * x[..., 0] + c[2] * x[..., 1]

    got = _reproduce(pts, 1, rect, p)
    assert np.max(np.abs(got - p(pts))) <= 1e-12 * (1 + np.abs(c).sum())


@settings(max_examples=40, deadline=None)
@given(pts=points, c=coeffs, rect=st.booleans())
def test_quadratic_basis_reproduces_quadratic_fields(pts, c, rect):
    """Quadratic consistency: Σ_I Ψ_I(x) p(x_I) = p(x) for every quadratic p (and only with the
    quadratic basis: the linear basis misses x y, see the next test)."""

    def p(x):
        x1, x2 = x[..., 0], x[..., 1]
        return c[0] + c[1] * x1 + c[2] * x2 + c[3] * x1 * x1 + c[4] * x1 * x2 + c[5] * x2 * x2

    got = _reproduce(pts, 2, rect, p)
    assert np.max(np.abs(got - p(pts))) <= 1e-11 * (1 + np.abs(c).sum())


def test_linear_basis_does_not_reproduce_quadratics():
    pts = np.array([[0.43, 0.27]])
    # Σ Ψ_I x_I² = x² + Σ Ψ_I (x_I − x)², and the second moment is of order a² ≈ 6e-2
    got = _reproduce(pts, 1, True, lambda x: x[..., 0] ** 2)
    assert abs(got[0] - 0.43**2) > 1e-3  # the consistency test above can fail


def test_too_small_support_is_a_scene_error():
    # a = 0.6h at a node: only that node is in the support, the moment matrix has rank 1
    with pytest.raises(SceneError, match="support_factor"):
        shape_values(np.array([[0.45, 0.25]]), NODES, 0.06, True, 1)
    # quadratic basis at 2.5h: near an edge only two node rows carry weight
    with pytest.raises(SceneError, match="quadratic"):
        shape_values(np.array([[0.5, 0.001]]), NODES, 0.25, True, 2)


# 30 cells take the kernels' serial loops; 4100 cells (past kernels.PARALLEL_MIN cells, and
# cell–node entries) their prange loops
@pytest.mark.parametrize("nc", [30, kernels.PARALLEL_MIN + 4], ids=["serial", "parallel"])
def test_kinematics_and_force_kernels_match_numpy(nc):
    rng = np.random.default_rng(2)
    n = 12
    off = np.concatenate([[0], np.cumsum(rng.integers(1, 6, nc))]).astype(np.int64)
    nbr = rng.integers(0, n, off[-1]).astype(np.int64)
    # a cell lists a node once (the assembled CSR has unique columns per row)
    for c in range(nc):
        seg = nbr[off[c]:off[c + 1]]
        nbr[off[c]:off[c + 1]] = rng.permutation(n)[:len(seg)]
    grad = rng.normal(size=(off[-1], 2))
    disp = 0.01 * rng.normal(size=(n, 2))
    rng.normal(size=(n, 2))  # unused draw, kept so the later random inputs stay the same
    F, J = np.empty((nc, 2, 2)), np.empty(nc)
    kernels.kinematics_into(off, nbr, grad, disp, F, J)
    Fr, Jr = reference.kinematics(off, nbr, grad, disp)
    assert np.allclose(F, Fr, rtol=0, atol=1e-14)
    assert np.allclose(J, Jr, rtol=0, atol=1e-14)
    cauchy = rng.normal(size=(nc, 3, 3))
    cauchy = 0.5 * (cauchy + cauchy.transpose(0, 2, 1))
    area = rng.uniform(0.5, 1.5, nc)
    scale = rng.uniform(0, 1, nc)
    P = np.empty((nc, 2, 2))
    kernels.piola_into(F, J, cauchy, scale, P)
    out = np.empty((n, 2))
    kernels.force_into(*kernels.node_entries(off, nbr, n), grad, area, P, out)
    want = reference.force(off, nbr, grad, area, F, cauchy, scale)
    assert np.max(np.abs(out[: len(want)] - want)) < 1e-12 * np.abs(want).max()
    # the per-node gather adds in the order of a scatter over the cells: the same bits
    scatter = np.zeros((n, 2))
    for c in range(nc):
        for e in range(off[c], off[c + 1]):
            scatter[nbr[e], 0] -= area[c] * (P[c, 0, 0] * grad[e, 0] + P[c, 0, 1] * grad[e, 1])
            scatter[nbr[e], 1] -= area[c] * (P[c, 1, 0] * grad[e, 0] + P[c, 1, 1] * grad[e, 1])
    assert np.array_equal(out, scatter)
    F2 = F + 0.01 * rng.normal(size=F.shape)
    inc = np.empty((nc, 2, 2))
    kernels.incremental_gradient_into(F2, F, 1e-3, inc)
    assert np.allclose(inc, reference.incremental_gradient(F2, F, 1e-3), rtol=1e-12, atol=0)
    # interpolation u(x_c) = Σ_I Ψ_I d_I against scipy's sparse product (the cells as points);
    # ≤ 5 terms each ≤ max|Ψ| max|d|: rounding below 1e-14 of that
    values = rng.normal(size=off[-1])
    got = np.empty((nc, 2))
    kernels.interpolate_into(off, nbr, values, disp, got)
    matrix = scipy.sparse.csr_matrix((values, nbr, off), shape=(nc, n))
    assert np.max(np.abs(got - matrix @ disp)) < 1e-14 * np.abs(disp).max() * np.abs(values).max()
