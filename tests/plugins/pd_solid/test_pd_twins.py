"""Every numba kernel of the PD solid agrees with its plain-numpy twin on small random inputs."""

import numba
import numpy as np
import pytest

from blastfsi.plugins.pd_solid import kernels as K
from blastfsi.plugins.pd_solid import reference as R
from blastfsi.plugins.pd_solid.families import build_families

# twins differ only by rounding: 1e-12 relative is ~1e4 ulp of headroom for sums of ~25 terms
RTOL = 1e-12


#: plate sides: 7² points (~1e3 directed bonds) run every kernel's serial loop, 30² (~2e4 directed
#: bonds, ~1e4 pairs, both above K.PARALLEL_MIN, checked in _setup) the prange loop of every kernel
#: that counts bonds or pairs (jacobian_ratio_into counts points: its own test below)
SIDES = pytest.mark.parametrize("n_side", [7, 30], ids=["serial", "parallel"])


def _setup(seed, support="rectangular", n_side=7):
    rng = np.random.default_rng(seed)
    h = 0.01  # 1 cm spacing, arbitrary
    g = (np.arange(n_side) + 0.5) * h
    X = np.array([(a, b) for a in g for b in g]) + rng.uniform(-0.3, 0.3, (n_side ** 2, 2)) * h
    vol = h * h * rng.uniform(0.8, 1.2, len(X))
    fam = build_families(X, 2.5 * h, support)
    dmg = rng.uniform(0, 1, fam.n_pairs) * (rng.random(fam.n_pairs) < 0.2)
    if n_side >= 30:  # the parallel branch of every kernel is taken
        assert min(fam.n_pairs, fam.n_directed) >= K.PARALLEL_MIN
    return rng, X, vol, fam, dmg


def _close(a, b):
    scale = max(np.abs(b).max(), 1e-300)
    assert np.abs(a - b).max() <= RTOL * scale


@SIDES
@pytest.mark.parametrize("support", ["rectangular", "circular"])
def test_kernel_weights_and_mass(support, n_side):
    rng, X, vol, fam, dmg = _setup(1, support, n_side)
    nd = fam.n_directed
    outs = [np.empty(nd) for _ in range(4)]
    args = (X, fam.offsets, fam.neighbors, fam.pair_of, dmg, fam.delta, support == "rectangular")
    K.kernel_weights_into(*args, outs[0], outs[1])
    R.kernel_weights_into(*args, outs[2], outs[3])
    _close(outs[0], outs[2])
    _close(outs[1], outs[3])
    m1, m2 = np.empty(len(X)), np.empty(len(X))
    K.shape_mass_into(outs[1], vol, fam.offsets, fam.neighbors, m1)
    R.shape_mass_into(outs[1], vol, fam.offsets, fam.neighbors, m2)
    _close(m1, m2)


def test_cubic_spline_values():
    # φ(0) = 1, φ(1/2) = 1 − 6/4 + 6/8 = 1/4 = 2(1/2)³, φ(1) = 0 (notes §c.1)
    for z, want in [(0.0, 1.0), (0.5, 0.25), (1.0, 0.0), (1.5, 0.0), (-0.5, 0.25)]:
        assert K.cubic_spline(z) == pytest.approx(want, abs=1e-15)
        assert float(R.cubic_spline(z)) == pytest.approx(want, abs=1e-15)


@SIDES
@pytest.mark.parametrize("order", [1, 2])
def test_rk_weights(order, n_side):
    rng, X, vol, fam, dmg = _setup(2, n_side=n_side)
    nd, n = fam.n_directed, len(X)
    om0, om = np.empty(nd), np.empty(nd)
    K.kernel_weights_into(X, fam.offsets, fam.neighbors, fam.pair_of, dmg, fam.delta, True,
                          om0, om)
    # the model's tolerances (CorrespondenceForces._moment_tolerances): moment_rtol·δ², and
    # damaged_family_ratio (0.05, fracture.md §C.5) of the intact family's smallest eigenvalues,
    # on damaged weights
    low = np.empty((n, 2))
    R.moment_eigen_min_into(X, vol, fam.offsets, fam.neighbors, om0, fam.delta, order, low)
    tol = np.maximum(1e-6 * fam.delta ** 2, 0.05 * low)
    p1, p2 = np.empty((nd, 2)), np.empty((nd, 2))
    r1, r2 = np.empty(n, np.int64), np.empty(n, np.int64)
    K.rk_gradient_weights_into(X, vol, fam.offsets, fam.neighbors, om, fam.delta, order, tol,
                               p1, r1)
    R.rk_gradient_weights_into(X, vol, fam.offsets, fam.neighbors, om, fam.delta, order, tol,
                               p2, r2)
    assert np.array_equal(r1, r2)
    # Jacobi vs LAPACK SVD: agree to the conditioning of M (~1e4 here) times rounding
    assert np.abs(p1 - p2).max() <= 1e-9 * np.abs(p2).max()


@pytest.mark.parametrize("order", [1, 2])
def test_moment_eigen_min(order):
    rng, X, vol, fam, dmg = _setup(6)
    nd, n = fam.n_directed, len(X)
    om0, om = np.empty(nd), np.empty(nd)
    K.kernel_weights_into(X, fam.offsets, fam.neighbors, fam.pair_of, dmg, fam.delta, True,
                          om0, om)
    lo1, lo2 = np.empty((n, 2)), np.empty((n, 2))
    K.moment_eigen_min_into(X, vol, fam.offsets, fam.neighbors, om, fam.delta, order, lo1)
    R.moment_eigen_min_into(X, vol, fam.offsets, fam.neighbors, om, fam.delta, order, lo2)
    # Jacobi vs LAPACK on M (entries ~1e-4): rounding relative to the largest eigenvalue
    assert np.abs(lo1 - lo2).max() <= 1e-12 * 1e-4


def test_damaged_family_tolerance():
    rng, X, vol, fam, dmg = _setup(7)
    n = len(X)
    judged = rng.uniform(1.0, 2.0, (n, 2))
    dmg0 = np.where(rng.random(fam.n_pairs) < 0.5, dmg, 0.0)  # half the damage was there first
    t1, t2 = np.empty((n, 2)), np.empty((n, 2))
    K.damaged_family_tolerance_into(fam.offsets, fam.pair_of, dmg, dmg0, judged, 0.5, t1)
    R.damaged_family_tolerance_into(fam.offsets, fam.pair_of, dmg, dmg0, judged, 0.5, t2)
    assert np.array_equal(t1, t2) and 0 < np.count_nonzero(t1 == 0.5) < t1.size


def test_sym_eig_matches_numpy():
    rng = np.random.default_rng(3)
    for k in (2, 5):
        a = rng.normal(size=(k, k))
        a = a @ a.T
        w = a.copy()
        v = np.empty((k, k))
        K.sym_eig_into(w, v, k)
        np.testing.assert_allclose(np.sort(np.diag(w)), np.linalg.eigvalsh(a), rtol=1e-12,
                                   atol=1e-12 * np.abs(a).max())
        np.testing.assert_allclose(v @ np.diag(np.diag(w)) @ v.T, a, atol=1e-12 * np.abs(a).max())


@SIDES
def test_gradients_kinematics_and_force(n_side):
    rng, X, vol, fam, dmg = _setup(4, n_side=n_side)
    nd, n, npair = fam.n_directed, len(X), fam.n_pairs
    om0, om = np.empty(nd), np.empty(nd)
    K.kernel_weights_into(X, fam.offsets, fam.neighbors, fam.pair_of, dmg, fam.delta, True,
                          om0, om)
    phi, rank = np.empty((nd, 2)), np.empty(n, np.int64)
    K.rk_gradient_weights_into(X, vol, fam.offsets, fam.neighbors, om, fam.delta, 2,
                               np.full((n, 2), 1e-6 * fam.delta ** 2), phi, rank)
    vals = rng.normal(size=(n, 2))
    g1, g2 = np.empty((n, 2, 2)), np.empty((n, 2, 2))
    K.nodal_gradient_into(vals, vol, fam.offsets, fam.neighbors, phi, g1)
    R.nodal_gradient_into(vals, vol, fam.offsets, fam.neighbors, phi, g2)
    _close(g1, g2)
    b1, b2 = np.empty((npair, 2, 2)), np.empty((npair, 2, 2))
    K.bond_gradient_into(vals, X, fam.pairs, g1, b1)
    R.bond_gradient_into(vals, X, fam.pairs, g1, b2)
    _close(b1, b2)
    f = np.eye(2)[None] + 0.1 * rng.normal(size=(npair, 2, 2))
    fd = rng.normal(size=(npair, 2, 2))
    l1, l2, j1, j2 = (np.empty((npair, 2, 2)), np.empty((npair, 2, 2)), np.empty(npair),
                      np.empty(npair))
    K.tl_velocity_gradient_into(f, fd, l1, j1)
    R.tl_velocity_gradient_into(f, fd, l2, j2)
    _close(l1, l2)
    _close(j1, j2)
    sig = rng.normal(size=(npair, 3, 3))
    sig = sig + np.transpose(sig, (0, 2, 1))
    p1, p2 = np.empty((npair, 2, 2)), np.empty((npair, 2, 2))
    K.piola_into(sig, f, j1, p1)
    R.piola_into(sig, f, j1, p2)
    _close(p1, p2)
    K.midpoint_rate_into(0.1 * fd, 1.0 / 6.0, 1e-7, l1)
    R.midpoint_rate_into(0.1 * fd, 1.0 / 6.0, 1e-7, l2)
    _close(l1, l2)
    r1, r2 = np.empty(n), np.empty(n)
    rk = np.where(rng.random(n) < 0.1, 1, 5)
    K.jacobian_ratio_into(0.1 * g1 / np.abs(g1).max(), 2.0 / 3.0, rk, r1)
    R.jacobian_ratio_into(0.1 * g1 / np.abs(g1).max(), 2.0 / 3.0, rk, r2)
    _close(r1, r2)
    sig_old = rng.normal(size=(npair, 3, 3))
    K.level_stress_into(sig_old, sig, 2.0 / 3.0, p1)
    R.level_stress_into(sig_old, sig, 2.0 / 3.0, p2)
    _close(p1, p2)
    m = np.empty(n)
    K.shape_mass_into(om0, vol, fam.offsets, fam.neighbors, m)
    m[0] = 0.0  # a point without bonds gets no force in both
    nw1, nw2, f1, f2 = (np.empty((n, 2, 2)), np.empty((n, 2, 2)), np.empty((n, 2)),
                        np.empty((n, 2)))
    args = (p1, X, vol, fam.offsets, fam.neighbors, fam.pair_of, fam.reverse, om, m, phi,
            fam.pairs, fam.pair_directions(), np.empty((npair, 6)))
    K.bond_force_into(*args, nw1, f1)
    R.bond_force_into(*args, nw2, f2)
    _close(f1, f2)
    _close(nw1, nw2)
    pdir = fam.pair_directions()
    lr = rng.normal(size=(npair, 2, 2))
    jac_p = rng.uniform(0.9, 1.1, npair)
    args = (rng.normal(size=(npair, 3, 3)), sig, lr, fam.pairs, pdir, om, np.abs(m) + 1e-9,
            vol, jac_p)
    assert K.stress_power(*args) == pytest.approx(R.stress_power(*args), rel=1e-12)


@SIDES
def test_pmb_and_bond_scalars(n_side):
    rng, X, vol, fam, dmg = _setup(5, n_side=n_side)
    nd, n, npair = fam.n_directed, len(X), fam.n_pairs
    own = fam.owners()
    intact = (dmg[fam.pair_of] < 0.5).astype(np.uint8)
    x = X + 1e-3 * rng.normal(size=X.shape) * 0.01
    f1, f2 = np.empty((n, 2)), np.empty((n, 2))
    inv_len = 1.0 / np.linalg.norm(X[fam.neighbors] - X[own], axis=1)
    surface = rng.uniform(1.0, 3.0, n)  # any positive per-point factors
    K.pmb_force_into(x, fam.offsets, fam.neighbors, intact, inv_len, 1e12, surface, vol, f1)
    R.pmb_force_into(x, fam.offsets, fam.neighbors, intact, inv_len, 1e12, surface, vol, f2)
    _close(f1, f2)
    lp = np.linalg.norm(X[fam.pairs[:, 1]] - X[fam.pairs[:, 0]], axis=1)
    s1, s2 = np.empty(npair), np.empty(npair)
    K.pair_stretch_into(x, fam.pairs, lp, s1)
    R.pair_stretch_into(x, fam.pairs, lp, s2)
    _close(s1, s2)
    om0, om = np.empty(nd), np.empty(nd)
    K.kernel_weights_into(X, fam.offsets, fam.neighbors, fam.pair_of, dmg, fam.delta, True,
                          om0, om)
    m0 = np.empty(n)
    K.shape_mass_into(om0, vol, fam.offsets, fam.neighbors, m0)
    a1, a2 = np.empty(n), np.empty(n)
    K.point_average_into(om0, vol, fam.offsets, fam.neighbors, fam.pair_of, dmg, m0, a1)
    R.point_average_into(om0, vol, fam.offsets, fam.neighbors, fam.pair_of, dmg, m0, a2)
    _close(a1, a2)
    K.broken_fraction_into(fam.offsets, fam.pair_of, dmg, 0.5, a1)
    R.broken_fraction_into(fam.offsets, fam.pair_of, dmg, 0.5, a2)
    _close(a1, a2)


@pytest.mark.parametrize("mod", [K, R], ids=["numba", "numpy"])
def test_bond_gradient_of_two_points_at_one_place_is_their_mean_gradient(mod):
    """Debris points have no contact and can meet: a zero-length pair has no direction for the
    bond correction, so its gradient is the mean of its points' (it was NaN, and the NaN reached
    the force through the broken bond's zero weight: brittle fine strong run, step 1703)."""
    x = np.array([[0.0, 0.0], [0.3, 0.1], [0.3, 0.1]])  # points 1 and 2 coincide
    values = np.array([[0.0, 0.0], [1.0, 2.0], [-1.0, 0.5]])
    g_node = np.array([np.eye(2), [[1.0, 2.0], [3.0, 4.0]], [[-1.0, 0.0], [0.5, 2.0]]])
    pairs = np.array([[0, 1], [1, 2]])
    out = np.empty((2, 2, 2))
    mod.bond_gradient_into(values, x, pairs, g_node, out)
    np.testing.assert_array_equal(out[1], 0.5 * (g_node[1] + g_node[2]))
    np.testing.assert_allclose(out[0] @ (x[1] - x[0]), values[1] - values[0], rtol=1e-14)


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs 2 numba threads")
def test_kernels_give_the_same_bits_on_one_and_two_threads():
    """Every loop gathers per point or per pair and stress_power sums serially, so a second
    thread changes no bit (a race or a thread-dependent reduction would)."""
    rng, X, vol, fam, dmg = _setup(6, n_side=30)
    nd, n, npair = fam.n_directed, len(X), fam.n_pairs
    pdir = fam.pair_directions()
    sig, sig_old = rng.normal(size=(2, npair, 2, 2))
    rate = rng.normal(size=(npair, 2, 2))

    def run():
        om0, om, phi = np.empty(nd), np.empty(nd), np.empty((nd, 2))
        m, rank = np.empty(n), np.empty(n, np.int64)
        nw, f = np.empty((n, 2, 2)), np.empty((n, 2))
        K.kernel_weights_into(X, fam.offsets, fam.neighbors, fam.pair_of, dmg, fam.delta, True,
                              om0, om)
        K.shape_mass_into(om0, vol, fam.offsets, fam.neighbors, m)
        K.rk_gradient_weights_into(X, vol, fam.offsets, fam.neighbors, om, fam.delta, 2,
                                   np.full((n, 2), 1e-6 * fam.delta ** 2), phi, rank)
        K.bond_force_into(sig, X, vol, fam.offsets, fam.neighbors, fam.pair_of, fam.reverse, om,
                          m, phi, fam.pairs, pdir, np.empty((npair, 6)), nw, f)
        power = K.stress_power(sig_old, sig, rate, fam.pairs, pdir, om, m, vol, np.ones(npair))
        return [om, m, phi, rank, f, np.array([power])]

    before = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        one = run()
        numba.set_num_threads(2)
        two = run()
    finally:
        numba.set_num_threads(before)
    for a, b in zip(one, two):
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("n", [50, K.PARALLEL_MIN + 1], ids=["serial", "parallel"])
def test_jacobian_ratio_both_loops(n):
    rng = np.random.default_rng(7)
    g = 0.1 * rng.uniform(-1.0, 1.0, (n, 2, 2))   # |G| ≤ 0.1: both determinants positive
    rk = np.where(rng.random(n) < 0.1, 1, 5)       # some points without a 2D gradient
    r1, r2 = np.empty(n), np.empty(n)
    K.jacobian_ratio_into(g, 2.0 / 3.0, rk, r1)
    R.jacobian_ratio_into(g, 2.0 / 3.0, rk, r2)
    _close(r1, r2)


def test_current_configuration_and_increment_are_their_twins_bitwise():
    rng = np.random.default_rng(11)
    n = 450                                        # the demo bar's points
    # positions ~ 1e-2 m, displacements over six decades, J near 1, volumes ~ 4e-6 m²
    local, d, d_n = rng.normal(size=(n, 2)) * 1e-2, *(rng.normal(size=(n, 2)) *
                                                     10.0 ** rng.uniform(-9, -3, (n, 2))
                                                     for _ in range(2))
    jac, vol = 1.0 + 1e-3 * rng.normal(size=n), 4e-6 * rng.uniform(0.5, 1.0, n)
    got = [np.empty((n, 2)), np.empty(n), np.empty((n, 2))]
    want = [np.empty_like(a) for a in got]
    for mod, out in ((K, got), (R, want)):
        mod.current_configuration_into(local, d, jac, vol, out[0], out[1])
        mod.increment_into(d, d_n, 1.0 / (2.0 / 3.0), out[2])   # 1/α_f at ρ∞ = 0.5
    for a, b in zip(got, want):
        assert a.tobytes() == b.tobytes()
