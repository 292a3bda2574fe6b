"""The closed-form SUPG kernels (tau_kernels.py) against their numpy twins and their definitions,
and the parallel residual kernel against itself on one thread and on other grid shapes."""

import numba
import numpy as np
import pytest

from blastfsi.core.integrator import GeneralizedAlpha
from blastfsi.core.simulation import build_background
from blastfsi.plugins.iga_fluid import kernels as K
from blastfsi.plugins.iga_fluid import reference as R
from blastfsi.plugins.iga_fluid import tau_kernels as T
from blastfsi.plugins.iga_fluid.config import GasState, IGAFluidConfig, Stabilization
from blastfsi.plugins.iga_fluid.gas import IdealGas

LEVELS = GeneralizedAlpha().levels   # the step levels of the scene defaults (ρ∞ = 0.5, 3 passes)

GAS = IdealGas()


def _states(n, seed):
    """Air states from a weak ambient to a detonation core (p 1e4–1e8 Pa, T 200–4000 K,
    |u| up to 2 km/s); every fifth at rest, where the entropy and shear eigenvalues coincide."""
    rng = np.random.default_rng(seed)
    y = np.column_stack([10 ** rng.uniform(4, 8, n), rng.uniform(-2e3, 2e3, n),
                         rng.uniform(-2e3, 2e3, n), rng.uniform(200, 4000, n)])
    y[::5, 1:3] = 0.0
    th = np.empty((n, K.N_THERMO))
    GAS.thermo_into(y[:, 0].copy(), y[:, 3].copy(), th)
    return y, th


def _general_table(th, rng):
    """A non-ideal table row: (ρe)_T ≠ 0 and ρ_p, ρ_T, (ρe)_p changed by up to ±30 % (what a
    stiffened gas or JWL would supply); the closed forms must hold for any gas."""
    out = th.copy()
    out[[K.RHO_P, K.RHO_T, K.RHOE_P]] *= rng.uniform(0.7, 1.3, 3)
    out[K.RHOE_T] = 0.2 * th[K.RHO] * th[K.RHOE_P] * th[K.RHO_P] / (-th[K.RHO_T]) * rng.uniform()
    return out


def _metric_and_dt(rng, c, speed):
    """Element metric diagonal (2/h)² with aspect ratio up to 3 and a step from 0.01 to 2 times
    the CFL-0.5 step (fixed small steps of a coupled run, and long ones)."""
    h = rng.uniform(1e-3, 1e-1)
    g0 = 4.0 / h ** 2
    g1 = 4.0 / (h * rng.uniform(1 / 3, 3)) ** 2
    dt = 0.5 * h / (speed + c) * 10 ** rng.uniform(-2, np.log10(2))
    return g0, g1, 4.0 / dt ** 2


@pytest.mark.parametrize("general", [False, True])
def test_a0_solve_matches_a_dense_solve(general):
    rng = np.random.default_rng(1)
    y, th = _states(200, 0)
    out, ref = np.empty(4), np.empty(4)
    for yi, ti in zip(y, th):
        ti = _general_table(ti, rng) if general else ti
        r = rng.normal(size=4) * [1e2, 1e5, 1e5, 1e8]     # residual rows ~ U / 1 ms
        T.a0_solve_into(yi, ti, r, out)
        R.a0_solve_into(yi, ti, r, ref)
        # round-off of a 4×4 solve with condition number up to ~1e8 (units differ per row)
        np.testing.assert_allclose(out, ref, rtol=1e-8, atol=1e-13 * np.abs(ref).max())
        a0 = R.euler_matrices(yi[None], ti[None])[0][0]
        np.testing.assert_allclose(a0 @ out, r, rtol=1e-12, atol=1e-12 * np.abs(r).max())


def _spd3(rng, kind):
    q = np.linalg.qr(rng.normal(size=(3, 3)))[0]
    lam = {"distinct": rng.uniform(1, 2, 3), "double": np.array([1.3, 1.3, 1.9]),
           "triple": np.full(3, 1.7), "near": 1.5 + np.array([0.0, 1e-9, 0.4])}[kind]
    return (q * lam) @ q.T


@pytest.mark.parametrize("kind", ["distinct", "double", "triple", "near"])
def test_sym3_inverse_square_root(kind):
    rng = np.random.default_rng(2)
    for _ in range(50):
        s = _spd3(rng, kind) * 10 ** rng.uniform(-3, 12)   # any scale (1/s² of any Δt)
        t = rng.normal(size=3)
        out, ref = np.empty(3), np.empty(3)
        T.sym3_inv_sqrt_apply_into(s, t, out)
        R.sym3_inv_sqrt_apply_into(s, t, ref)
        scale = np.abs(ref).max()
        np.testing.assert_allclose(out, ref, rtol=0, atol=1e-13 * scale)  # eigenvalues ≤ 2:1
        twice = np.empty(3)
        T.sym3_inv_sqrt_apply_into(s, out, twice)              # S^(−1/2) S^(−1/2) t = S⁻¹ t
        np.testing.assert_allclose(s @ twice, t, rtol=0, atol=1e-13 * np.abs(t).max())


@pytest.mark.parametrize("general", [False, True])
def test_euler_tau_is_the_inverse_square_root_of_the_supg_matrix(general):
    rng = np.random.default_rng(3)
    y, th = _states(300, 4)
    out, ref, twice = np.empty(4), np.empty(4), np.empty(4)
    for yi, ti in zip(y, th):
        ti = _general_table(ti, rng) if general else ti
        g0, g1, f = _metric_and_dt(rng, ti[K.C_SOUND], np.hypot(yi[1], yi[2]))
        z = rng.normal(size=4) * [1e3, 1.0, 1.0, 1e-1]        # A0⁻¹ Res: Pa, m/s, m/s, K per s
        T.euler_tau_apply_into(yi, ti, g0, g1, f, z, out)
        R.euler_tau_apply_into(yi, ti, g0, g1, f, z, ref)
        a0, a1, a2 = (m[0] for m in R.euler_matrices(yi[None], ti[None]))
        b1, b2 = np.linalg.solve(a0, a1), np.linalg.solve(a0, a2)
        m = g0 * b1 @ b1 + g1 * b2 @ b2 + f * np.eye(4)
        # componentwise scale |M^(−1/2)| |z| of the Schur twin; the twin itself is good to
        # 2.4e-13 there (40-digit mpmath: benchmarks/fluid_tau_accuracy.py)
        scale = np.abs(R.inv_sqrt(m)) @ np.abs(z)
        assert np.all(np.abs(out - ref) <= 1e-11 * scale)
        T.euler_tau_apply_into(yi, ti, g0, g1, f, out, twice)
        mz = m @ twice                                        # M (M^(−1/2))² z = z
        assert np.all(np.abs(mz - z) <= 1e-10 * (np.abs(m) @ np.abs(twice)))


# inviscid, direct τ, YZβ × 1, no cap, quasi-linear inertia; dt = 1e-6 s (CFL ≈ 0.05 here)
_OPTIONS = K.residual_options(dt=1e-6, tau_kind=K.TAU_DIRECT, tau_iters=10, dc_kind=K.DC_YZB)


def _residual(f, threads):
    y, yd = f.block.qa
    nqp = f.nel * f.nq
    yq = np.empty((nqp, 4))
    K.interpolate_qp_into(y, f.elem_ctrl, f.elem_tab, f.tab_N, yq)
    th = np.empty((nqp, K.N_THERMO))
    GAS.thermo_into(yq[:, 0].copy(), yq[:, 3].copy(), th)
    r, m, nu = np.empty((f.n_ctrl, 4)), np.empty((f.n_ctrl, 4, 4)), np.empty(nqp)
    before = numba.get_num_threads()
    numba.set_num_threads(threads)
    try:
        K.fluid_residual_into(y, yd, f.tables, th, f.yref, _OPTIONS, np.zeros((1, 4)),
                              np.ones((nqp, 4)), np.ones((nqp, 4)), r, m, nu)
    finally:
        numba.set_num_threads(before)
    return r, m, nu, th


@pytest.mark.parametrize("p, elements", [(1, (7, 3)), (2, (3, 8)), (3, (9, 2)), (2, (1, 1))])
def test_parallel_residual_covers_every_element_once(p, elements):
    """Grid shapes that stripe by columns, by rows, with uneven colours and a single element:
    the kernel's residual equals the numpy twin's, and 1 and 2 threads agree exactly."""

    cfg = IGAFluidConfig(lower=(0.0, 0.0), upper=(0.4, 0.3), elements=elements, degree=p,
                         ambient=GasState(p=1e5, T=300.0, u=(50.0, -20.0)),
                         stabilization=Stabilization(tau="direct", dc="yzb"))
    f = build_background("iga_fluid", cfg, LEVELS)
    rng = np.random.default_rng(5)
    f.block.qa[0][:] = f.block.q[0] * rng.uniform(0.7, 1.4, (f.n_ctrl, 4))  # large gradients
    f.block.qa[1][:] = rng.normal(size=(f.n_ctrl, 4)) * [1e7, 1e4, 1e4, 3e4]
    r1, m1, nu1, th = _residual(f, 1)
    y, yd = f.block.qa
    r2, m2, nu2 = np.empty_like(r1), np.empty_like(m1), np.empty_like(nu1)
    R.fluid_residual_into(y, yd, f.tables, th, f.yref, _OPTIONS, np.zeros((1, 4)),
                          np.ones((nu2.size, 4)), np.ones((nu2.size, 4)), r2, m2, nu2)
    scale = np.abs(r2).max(axis=0)
    assert np.all(np.abs(r1 - r2) <= 1e-9 * scale)      # as test_twins: Schur twin's accuracy
    np.testing.assert_allclose(m1, m2, rtol=1e-13, atol=1e-14 * np.abs(m2).max())
    np.testing.assert_allclose(nu1, nu2, rtol=1e-9, atol=0)
    if numba.config.NUMBA_NUM_THREADS < 2:
        pytest.skip("one numba thread on this machine")
    r3, m3, nu3, _ = _residual(f, 2)
    assert np.array_equal(r1, r3) and np.array_equal(m1, m3) and np.array_equal(nu1, nu3)
