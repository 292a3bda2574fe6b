"""Every numba kernel of the IGA fluid agrees with its plain-numpy twin (reference.py)."""

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from blastfsi.core.integrator import GeneralizedAlpha
from blastfsi.core.simulation import build_background
from blastfsi.plugins.iga_fluid import kernels as K
from blastfsi.plugins.iga_fluid import reference as R
from blastfsi.plugins.iga_fluid.config import GasState, IGAFluidConfig, Stabilization
from blastfsi.plugins.iga_fluid.gas import IdealGas

LEVELS = GeneralizedAlpha().levels   # the step levels of the scene defaults (ρ∞ = 0.5, 3 passes)

GAS = IdealGas()


def _knots(rng, p, n_el):
    inner = np.sort(rng.uniform(0.0, 1.0, n_el - 1))
    return np.concatenate([np.zeros(p + 1), inner, np.ones(p + 1)])


@settings(max_examples=40, deadline=None)
@given(p=st.integers(1, 4), seed=st.integers(0, 10_000))
def test_span_and_1d_basis(p, seed):
    rng = np.random.default_rng(seed)
    knots = _knots(rng, p, 6)
    n_basis = len(knots) - p - 1
    work = np.empty((p + 1, p + 3))
    for x in np.concatenate([rng.random(10), [0.0, 1.0]]):
        s = K.find_span(knots, p, n_basis, x)
        assert s == R.find_span(knots, p, n_basis, x)
        n1, d1, n2, d2 = (np.empty(p + 1) for _ in range(4))
        K.basis_d1_into(knots, p, s, x, n1, d1, work)
        R.basis_d1_into(knots, p, s, x, n2, d2)
        np.testing.assert_allclose(n1, n2, rtol=0, atol=1e-14)    # values O(1): round-off
        np.testing.assert_allclose(d1, d2, rtol=0, atol=1e-12 * max(np.abs(d2).max(), 1))


@pytest.mark.parametrize("rational", [False, True])
@pytest.mark.parametrize("p", [1, 2, 3])
def test_2d_basis_at_points(p, rational):
    rng = np.random.default_rng(p)
    kx = np.concatenate([np.zeros(p), np.linspace(0, 2, 5), np.full(p, 2.0)])
    ky = np.concatenate([np.zeros(p), np.linspace(0, 1, 4), np.ones(p)])
    nbx, nby = 4 + p, 3 + p
    w = rng.uniform(0.5, 2, nbx * nby)
    pts = np.column_stack([rng.uniform(-0.1, 2.1, 25), rng.uniform(-0.1, 1.1, 25)])
    nloc = (p + 1) ** 2
    outs = []
    for mod in (K, R):
        o = (np.empty((25, nloc), np.int64), np.empty((25, nloc)), np.empty((25, nloc, 2)),
             np.empty(25, bool))
        mod.basis_2d_at_points_into(kx, ky, p, nbx, nby, w, rational, pts, True, *o)
        outs.append(o)
    assert np.array_equal(outs[0][0], outs[1][0]) and np.array_equal(outs[0][3], outs[1][3])
    np.testing.assert_allclose(outs[0][1], outs[1][1], rtol=0, atol=1e-14)
    np.testing.assert_allclose(outs[0][2], outs[1][2], rtol=0, atol=1e-12)


def _fluid(tau="direct", dc="yzb", mu=0.0, kappa=0.0, weights=False, seed=0, p=2, cap=None):
    nx, ny = 4, 3
    w = (tuple(np.random.default_rng(seed).uniform(0.7, 1.4, (nx + p) * (ny + p)))
         if weights else None)
    cfg = IGAFluidConfig(lower=(0.0, 0.0), upper=(0.4, 0.3), elements=(nx, ny), degree=p,
                         weights=w, ambient=GasState(p=1e5, T=300.0, u=(50.0, -20.0)),
                         stabilization=Stabilization(tau=tau, dc=dc, k_cap=cap is not None,
                                                     cap=cap or "k_cap",
                                                     cap_factor=1e-4 if cap == "explicit" else 0.3),
                         mu=mu, kappa=kappa)
    f = build_background("iga_fluid", cfg, LEVELS)
    rng = np.random.default_rng(seed + 1)
    y = f.block.q[0]
    y[:, 0] *= rng.uniform(0.7, 1.5, len(y))          # ±50 % pressure: large gradients
    y[:, 1:3] += rng.uniform(-80, 80, (len(y), 2))
    y[:, 3] *= rng.uniform(0.8, 1.3, len(y))
    f.block.qa[0][:] = y
    f.block.qa[1][:] = rng.normal(size=y.shape) * np.array([1e7, 1e4, 1e4, 3e4])
    return f


def _residual(f, mod, dt=1e-6, use_inertia=False, supg_weight=None):
    y, yd = f.block.qa
    yq = np.empty((f.nel * f.nq, 4))
    mod.interpolate_qp_into(y, f.elem_ctrl, f.elem_tab, f.tab_N, yq)
    th = np.empty((f.nel * f.nq, K.N_THERMO))
    mod.ideal_gas_thermo_into(yq[:, 0].copy(), yq[:, 3].copy(), GAS.R, GAS.cv, GAS.gamma, th)
    r = np.empty((f.n_ctrl, 4))
    m = np.empty((f.n_ctrl, 4, 4))
    nu = np.empty(f.nel * f.nq)
    # a random conservative rate (scaled like U/1 ms) for the inertia option
    inertia = np.random.default_rng(3).normal(size=(f.nel * f.nq, 4)) * [1e3, 1e5, 1e5, 1e8]
    opt = f.residual_options(dt)._replace(use_inertia=bool(use_inertia))
    supg = np.ones((f.nel * f.nq, 4)) if supg_weight is None else supg_weight
    mod.fluid_residual_into(y, yd, f.tables, th, f.yref, opt, inertia, np.ones((f.nel * f.nq, 4)),
                            supg, r, m, nu)
    return r, m, nu, yq


CASES = [("none", "none", 0.0, 0.0, False, None), ("direct", "none", 0.0, 0.0, False, None),
         ("scalar", "none", 0.0, 0.0, False, None), ("none", "yzb", 0.0, 0.0, False, None),
         ("none", "residual", 0.0, 0.0, False, None), ("direct", "yzb", 0.0, 0.0, True, None),
         ("direct", "yzb", 0.0, 0.0, False, "k_cap"), ("none", "residual", 0.0, 0.0, False,
                                                       "explicit"),
         ("direct", "yzb", 1.8e-5, 0.025, False, None),
         ("scalar", "residual", 1.8e-5, 0.025, True, "k_cap")]


@pytest.mark.parametrize("inertia", [False, True])
@pytest.mark.parametrize("tau, dc, mu, kappa, weights, cap", CASES)
def test_residual_kernel_matches_numpy(tau, dc, mu, kappa, weights, cap, inertia):
    # μ, κ of air at 300 K; with dt = 1e-6 s the CFL is ≈ 0.05 on these 0.1 m elements;
    # cap factors 0.3 (k_cap) and 1e-4 (explicit bound, 0.01 m²/1e-6 s = 1e4 m²/s) make the
    # caps bind somewhere (checked below)
    f = _fluid(tau, dc, mu, kappa, weights, cap=cap)
    r1, m1, nu1, yq1 = _residual(f, K, use_inertia=inertia)
    r2, m2, nu2, yq2 = _residual(f, R, use_inertia=inertia)
    np.testing.assert_allclose(yq1, yq2, rtol=1e-14)
    # columns carry different units: compare each against its own size; 1e-9 covers the
    # Denman–Beavers (kernel) vs Schur square root (twin) inverse square roots
    scale = np.abs(r2).max(axis=0)
    assert np.all(np.abs(r1 - r2) <= 1e-9 * scale), np.abs(r1 - r2).max(axis=0) / scale
    np.testing.assert_allclose(m1, m2, rtol=1e-13, atol=1e-14 * np.abs(m2).max())
    np.testing.assert_allclose(nu1, nu2, rtol=1e-9, atol=0)
    if dc != "none":
        assert nu1.max() > 0                     # the DC branch was exercised
    if cap is not None:
        uncapped = _residual(_fluid(tau, dc, mu, kappa, weights), K, use_inertia=inertia)[2]
        assert np.any(nu1 < uncapped)            # the cap binds somewhere


@pytest.mark.parametrize("tau, mu, kappa", [("direct", 0.0, 0.0), ("scalar", 0.0, 0.0),
                                             ("direct", 1.8e-5, 0.025)])
def test_supg_weight_scales_the_supg_term(tau, mu, kappa):
    """Per-point, per-row weights of the residual SUPG sees (the couplings'
    ``supg_in_bodies``): kernel = twin for random weights with exact zeros; weight 0 everywhere
    is the τ-none residual bit for bit (SUPG skipped); a uniform ½ adds half the SUPG term
    (linear in the residual; round-off of the ≈ 1e7-sized Galerkin rows bounds the
    difference)."""
    f = _fluid(tau, "yzb", mu, kappa)
    nqp = f.nel * f.nq
    w = np.random.default_rng(7).uniform(0.0, 1.0, (nqp, 4))
    w[::3] = 0.0                                         # whole points off
    w[1::3, 1:3] = 0.0                                   # the momentum rows off
    r1 = _residual(f, K, supg_weight=w)[0]
    r2 = _residual(f, R, supg_weight=w)[0]
    scale = np.abs(r2).max(axis=0)
    assert np.all(np.abs(r1 - r2) <= 1e-9 * scale)      # as above: the twin's τ accuracy
    full = _residual(f, K)[0]
    off = _residual(f, K, supg_weight=np.zeros((nqp, 4)))[0]
    untouched = _residual(_fluid("none", "yzb", mu, kappa), K)[0]
    assert np.array_equal(off, untouched)
    assert not np.array_equal(full, off)                 # there is an SUPG term to switch off
    half = _residual(f, K, supg_weight=np.full((nqp, 4), 0.5))[0]
    assert np.all(np.abs((half - off) - 0.5 * (full - off)) <= 1e-12 * scale)


def test_point_residual_matches_numpy():
    f = _fluid(mu=1.8e-5, kappa=0.025)
    rng = np.random.default_rng(5)
    pts = np.column_stack([rng.uniform(0, 0.4, 30), rng.uniform(0, 0.3, 30)])
    w = rng.uniform(1e-4, 2e-4, 30)
    idx, val, grad, _ = f.basis_at(pts, gradients=True)
    yp = np.empty((30, 4))
    K.interpolate_points_into(f.block.qa[0], idx, val, yp)
    yp2 = np.empty((30, 4))
    R.interpolate_points_into(f.block.qa[0], idx, val, yp2)
    np.testing.assert_allclose(yp, yp2, rtol=1e-14)
    th = np.empty((30, K.N_THERMO))
    GAS.thermo_into(yp[:, 0].copy(), yp[:, 3].copy(), th)
    free = rng.integers(0, 2, (f.n_ctrl, 4)).astype(float)
    outs = []
    for mod in (K, R):
        r = np.ones((f.n_ctrl, 4))
        m = np.ones((f.n_ctrl, 4, 4))
        mod.point_residual_into(f.block.qa[0], f.block.qa[1], idx, val, grad, w, th,
                                f.config.mu, f.config.kappa, free, r, m)
        outs.append((r, m))
    scale = np.abs(outs[1][0]).max(axis=0)
    assert np.all(np.abs(outs[0][0] - outs[1][0]) <= 1e-12 * scale)
    np.testing.assert_allclose(outs[0][1], outs[1][1], rtol=1e-13)
    assert np.all(outs[0][0][free == 0] == 1.0)           # fixed rows untouched


def _inv_sqrt_mp(m, digits=50):
    """M^(−1/2) = V Λ^(−1/2) V⁻¹ in ``digits``-digit arithmetic (mpmath), rounded to float."""
    import mpmath as mp

    with mp.workdps(digits):
        lam, vec = mp.eig(mp.matrix(m.tolist()))
        x = vec * mp.diag([1 / mp.sqrt(v) for v in lam]) * mp.inverse(vec)
        return np.array([[float(mp.re(x[i, j])) for j in range(4)] for i in range(4)])


@settings(max_examples=30, deadline=None)
@given(st.floats(1e3, 1e9), st.floats(-1e3, 1e3), st.floats(-1e3, 1e3), st.floats(100, 5e3),
       st.floats(1e-9, 1e-4), st.floats(1e-4, 1e-1))
def test_matrix_kernels(p, u1, u2, T, dt, h):
    """Euler/viscous matrices, 4×4 inverse and the Denman–Beavers M^(−1/2) on SUPG matrices."""
    y = np.array([p, u1, u2, T])
    th1, th2 = np.empty((1, 7)), np.empty((1, 7))
    K.ideal_gas_thermo_into(y[:1], y[3:], GAS.R, GAS.cv, GAS.gamma, th1)
    R.ideal_gas_thermo_into(y[:1], y[3:], GAS.R, GAS.cv, GAS.gamma, th2)
    np.testing.assert_allclose(th1, th2, rtol=1e-15)
    ms1 = [np.empty((4, 4)) for _ in range(3)]
    ms2 = [np.empty((4, 4)) for _ in range(3)]
    K.euler_matrices_into(y, th1[0], *ms1)
    R.euler_matrices_into(y, th1[0], *ms2)
    for a, b in zip(ms1, ms2):
        np.testing.assert_allclose(a, b, rtol=1e-14, atol=1e-14 * np.abs(b).max())
    a0inv = np.empty((4, 4))
    assert K.inv4_into(ms1[0], a0inv, np.empty((4, 8)))
    # rows of A0⁻¹ carry different units: compare each row with LAPACK's at its own size
    lap = np.linalg.inv(ms1[0])
    assert np.all(np.abs(a0inv - lap) <= 1e-12 * np.abs(lap).max(axis=1, keepdims=True))
    g = 4.0 / h ** 2                                       # G of a square span of size h
    au1, au2 = ms1[1] @ a0inv, ms1[2] @ a0inv
    mt = g * (au1 @ au1 + au2 @ au2) + 4.0 / dt ** 2 * np.eye(4)
    out = np.empty((4, 4))
    work = [np.empty((4, 4)) for _ in range(4)] + [np.empty((4, 8))]
    K.inv_sqrt_db_into(mt, 30, out, *work)
    # independent of both: a 50-digit eigendecomposition (M is similar to an SPD matrix, so
    # diagonalisable). scipy's fractional_matrix_power of the balanced matrix, used before,
    # is itself off by 4e-11 on ill-balanced cases (h = 1e-4, Δt = 6.5e-5 found by hypothesis)
    ref = _inv_sqrt_mp(mt)
    twin = np.empty((4, 4))
    R.inv_sqrt_db_into(mt, 30, twin)
    np.testing.assert_allclose(out, ref, rtol=0, atol=1e-10 * np.abs(ref).max())
    np.testing.assert_allclose(twin, ref, rtol=0, atol=1e-10 * np.abs(ref).max())
    k1, k2 = np.empty((2, 2, 4, 4)), np.empty((2, 2, 4, 4))
    K.viscous_matrices_into(u1, u2, 1.8e-5, 0.025, k1)
    R.viscous_matrices_into(u1, u2, 1.8e-5, 0.025, k2)
    np.testing.assert_array_equal(k1, k2)


def test_viscous_matrices_give_the_viscous_flux():
    """Σ_j K_ij Y_,j equals F_i^diff written from τ_ij = μ(u_i,j + u_j,i) − (2μ/3) div u δ_ij."""
    rng = np.random.default_rng(1)
    mu, kappa = 1.8e-5, 0.025                              # air at 300 K
    u = rng.normal(size=2)
    gy = rng.normal(size=(4, 2))                           # ∂Y_k/∂x_j
    gu = gy[1:3]
    div = np.trace(gu)
    tau = mu * (gu + gu.T) - 2 * mu / 3 * div * np.eye(2)
    k = R.viscous_matrices(u[0], u[1], mu, kappa)[0]
    for i in range(2):
        flux = sum(k[i, j] @ gy[:, j] for j in range(2))
        ref = np.array([0.0, tau[i, 0], tau[i, 1], tau[i] @ u + kappa * gy[3, i]])
        np.testing.assert_allclose(flux, ref, rtol=1e-13, atol=1e-20)
        for mod in (K, R):                                 # the flux kernel and its twin
            fd = np.empty((2, 4))
            mod.viscous_flux_into(gy, u[0], u[1], mu, kappa, fd)
            np.testing.assert_allclose(fd[i], ref, rtol=1e-13, atol=1e-20)


def test_limits_and_checks():
    rng = np.random.default_rng(2)
    y = np.column_stack([rng.uniform(1e4, 1e6, 20), rng.normal(size=(20, 2)) * 100,
                         rng.uniform(200, 900, 20)])
    th = np.empty((20, 7))
    GAS.thermo_into(y[:, 0].copy(), y[:, 3].copy(), th)
    assert K.max_wave_speed(y, th) == pytest.approx(R.max_wave_speed(y, th), rel=1e-15)
    assert K.first_bad_point(y, th) == R.first_bad_point(y, th) == (-1, 0)
    bad_values = [(0, np.nan), (0, -1.0), (3, np.nan), (3, -1.0), (1, np.inf)]  # u < 0 is fine
    for i, (j, v) in itertools.product([3, 11], bad_values):
        bad = y.copy()
        bad[i, j] = v
        GAS.thermo_into(bad[:, 0].copy(), bad[:, 3].copy(), th)
        assert K.first_bad_point(bad, th) == R.first_bad_point(bad, th)
        assert K.first_bad_point(bad, th)[0] == i
    y[5, 2] = np.inf
    assert np.isnan(K.max_wave_speed(y, th)) and np.isnan(R.max_wave_speed(y, th))


def test_farfield_flux_matches_numpy():
    f = _fluid()
    rng = np.random.default_rng(9)
    m = 12
    pts = np.column_stack([np.zeros(m), rng.uniform(0, 0.3, m)])      # the left side
    idx, val, _, _ = f.basis_at(pts)
    y = np.empty((m, 4))
    K.interpolate_points_into(f.block.qa[0], idx, val, y)
    th = np.empty((m, K.N_THERMO))
    GAS.thermo_into(y[:, 0].copy(), y[:, 3].copy(), th)
    normals = np.tile([-1.0, 0.0], (m, 1))
    w = rng.uniform(0.01, 0.02, m)
    yext = np.array([1e5, 10.0, 0.0, 300.0])
    free = np.ones((f.n_ctrl, 4))
    out = [np.zeros((f.n_ctrl, 4)) for _ in range(2)]
    K.farfield_flux_into(f.block.qa[0], idx, val, normals, w, th, yext, 0.1, 40, free, out[0])
    R.farfield_flux_into(f.block.qa[0], idx, val, normals, w, th, yext, 0.1, 40, free, out[1])
    scale = np.abs(out[1]).max(axis=0)
    assert np.all(scale > 0)
    # Denman–Beavers (kernel) against the Schur square root (twin)
    assert np.all(np.abs(out[0] - out[1]) <= 1e-9 * scale)


def test_farfield_flux_is_the_upwind_flux_difference_for_a_small_jump():
    """For Y_ext = Y + δ, the term is A⁻ ΔU with A⁻ the negative part of ∂F_n/∂U: compare with
    the conservative Jacobian's eigendecomposition (ε → 0 limit, supersonic-free state)."""
    y = np.array([1e5, 80.0, 30.0, 300.0])
    th = np.empty((1, K.N_THERMO))
    GAS.thermo_into(y[:1], y[3:], th)
    a0, a1, a2 = R.euler_matrices(y[None], th)
    n = np.array([-0.6, 0.8])
    an_u = (n[0] * a1[0] + n[1] * a2[0]) @ np.linalg.inv(a0[0])       # ∂F_n/∂U
    lam, vec = np.linalg.eig(an_u)
    a_minus = np.real(vec @ np.diag(np.minimum(lam.real, 0)) @ np.linalg.inv(vec))
    dy = np.array([50.0, 0.1, -0.2, 0.05])                             # a small exterior jump
    ref = a_minus @ (a0[0] @ dy)
    out = np.zeros((1, 4))
    K.farfield_flux_into(y[None].copy(), np.zeros((1, 1), np.int64), np.ones((1, 1)),
                         n[None], np.ones(1), th, y + dy, 1e-6, 60, np.ones((1, 4)), out)
    # ε = 1e-6 c smooths |λ| by ~ε²/|λ|: relative 1e-9 of the largest entry
    np.testing.assert_allclose(out[0], ref, rtol=0, atol=1e-9 * np.abs(ref).max())


def test_conservative_rate_matches_numpy_and_generalized_alpha():
    rng = np.random.default_rng(11)
    m = 20
    yq = np.column_stack([rng.uniform(1e4, 1e6, m), rng.normal(size=(m, 2)) * 100,
                          rng.uniform(200, 900, m)])
    th = np.empty((m, K.N_THERMO))
    GAS.thermo_into(yq[:, 0].copy(), yq[:, 3].copy(), th)
    u_old = rng.normal(size=(m, 4))
    ud_old = rng.normal(size=(m, 4))
    outs = []
    for mod in (K, R):
        u, rate = np.empty((m, 4)), np.empty((m, 4))
        mod.conservative_rate_into(yq, th, u_old, ud_old, 1e-6, 2 / 3, 5 / 6, u, rate)
        outs.append((u, rate))
    np.testing.assert_allclose(outs[0][0], outs[1][0], rtol=1e-15)
    np.testing.assert_allclose(outs[0][1], outs[1][1], rtol=1e-12)
    # the committed rate satisfies U − U_n = Δt((1 − γ)U̇_n + γU̇) (γ = 2/3 for ρ∞ = 0.5)
    u, rate = np.empty((m, 4)), np.empty((m, 4))
    K.conservative_rate_into(yq, th, u_old, ud_old, 1e-6, 2 / 3, 1.0, u, rate)
    np.testing.assert_allclose(u - u_old, 1e-6 * (ud_old / 3 + 2 / 3 * rate), rtol=1e-9,
                               atol=1e-12 * np.abs(u).max())
