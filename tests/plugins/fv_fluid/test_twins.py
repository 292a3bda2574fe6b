"""Every numba kernel of the FV fluid agrees with its plain-numpy twin (reference.py)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from blastfsi.plugins.fv_fluid import kernels as K
from blastfsi.plugins.fv_fluid import reference as R

GAMMA, GAS_R = 1.4, 287.05      # air (SCENES.md)
# Round-off: every kernel and twin evaluate the same formulas in a different order, so results
# agree to a few ulps of the largest term (p ~ 1e5–1e7 Pa, ρu² of the same size).
RTOL = 1e-12


def _states(rng, n, spread=1.0):
    """Admissible W = (ρ, u, v, p) (n, 4): densities and pressures over a decade or more."""
    w = np.empty((n, 4))
    w[:, 0] = 1.2 * np.exp(spread * rng.normal(size=n))
    w[:, 1:3] = 300.0 * rng.normal(size=(n, 2))
    w[:, 3] = 1e5 * np.exp(spread * rng.normal(size=n))
    return w


def _rows(w):
    """W (n, 4) as the step's kernels hold it: (4, n), one row per variable."""
    return np.ascontiguousarray(w.T)


def _conservative(w):
    u = np.empty_like(w)
    u[:, 0] = w[:, 0]
    u[:, 1:3] = w[:, :1] * w[:, 1:3]
    u[:, 3] = w[:, 3] / (GAMMA - 1) + 0.5 * w[:, 0] * np.sum(w[:, 1:3] ** 2, axis=1)
    return u


def _pair(kernel, twin, *args, outs):
    a = [np.zeros_like(o) for o in outs]
    b = [np.zeros_like(o) for o in outs]
    ra = getattr(K, kernel)(*args, *a)
    rb = getattr(R, twin or kernel)(*args, *b)
    return a, b, ra, rb


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 10_000))
def test_state_conversions(seed):
    rng = np.random.default_rng(seed)
    u = _conservative(_states(rng, 30))
    (a,), (b,), _, _ = _pair("primitive_into", None, u, GAMMA, outs=[_rows(u)])
    np.testing.assert_allclose(a, b, rtol=RTOL, atol=0)
    (ya,), (yb,), _, _ = _pair("y_from_conservative_into", None, u, GAS_R, GAMMA, outs=[u])
    np.testing.assert_allclose(ya, yb, rtol=RTOL, atol=0)
    (ua,), (ub,), _, _ = _pair("conservative_from_y_into", None, ya, GAS_R, GAMMA, outs=[u])
    np.testing.assert_allclose(ua, ub, rtol=RTOL, atol=0)
    np.testing.assert_allclose(ua, u, rtol=1e-11, atol=0)    # the round trip, a few ulps


@pytest.mark.parametrize("kind", [K.LIM_MINMOD, K.LIM_VAN_LEER, K.LIM_MC, K.LIM_SUPERBEE])
@pytest.mark.parametrize("bc", [(0, 0, 0, 0), (1, 2, 0, 3), (0, 1, 1, 0)])
def test_slopes(kind, bc):
    rng = np.random.default_rng(kind + 7 * sum(bc))
    nx, ny = 5, 4
    w = _rows(_states(rng, nx * ny))
    bc = np.array(bc, dtype=np.int64)
    (a1, a2), (b1, b2), _, _ = _pair("limited_slopes_into", None, w, nx, ny, bc, kind,
                                     np.zeros(2, dtype=np.bool_), outs=[w, w])
    np.testing.assert_allclose(a1, b1, rtol=RTOL, atol=1e-12)
    np.testing.assert_allclose(a2, b2, rtol=RTOL, atol=1e-12)


@pytest.mark.parametrize("kind", [K.LIM_MINMOD, K.LIM_VAN_LEER, K.LIM_MC, K.LIM_SUPERBEE])
def test_walled_slopes_are_zero_as_the_mirror_ghosts_give(kind):
    # a strip of one cell between slip walls in y (and one in x): the kernel sets those slopes
    # to zero, the twin computes them from the mirror ghosts (any velocity, so the mirrored
    # component's differences have opposite signs)
    rng = np.random.default_rng(kind)
    bc = np.zeros(4, dtype=np.int64)
    for nx, ny, walled in ((8, 1, (False, True)), (1, 7, (True, False))):
        w = _rows(_states(rng, nx * ny))
        (a1, a2), (b1, b2), _, _ = _pair("limited_slopes_into", None, w, nx, ny, bc, kind,
                                         np.array(walled), outs=[w, w])
        np.testing.assert_allclose(a1, b1, rtol=RTOL, atol=1e-12)
        np.testing.assert_allclose(a2, b2, rtol=RTOL, atol=1e-12)
        assert not (a2 if walled[1] else a1).any()


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 10_000))
def test_hllc_flux(seed):
    rng = np.random.default_rng(seed)
    left, right = _states(rng, 20, spread=2.0), _states(rng, 20, spread=2.0)
    left[:, 1] *= rng.choice([0.1, 1.0, 10.0], size=20)   # sub- and supersonic, both signs
    twin = R.hllc_flux(*left.T, *right.T, GAMMA)
    for k in range(20):
        f = np.array(K.hllc_flux(*left[k], *right[k], GAMMA))
        scale = np.abs(twin[k]).max()
        np.testing.assert_allclose(f, twin[k], rtol=0, atol=RTOL * scale * 10)


@pytest.mark.parametrize("bc", [(0, 0, 0, 0), (1, 2, 3, 0), (2, 1, 0, 1)])
@pytest.mark.parametrize("hancock", [False, True])
def test_face_fluxes_update_and_side_rates(bc, hancock):
    rng = np.random.default_rng(sum(bc))
    nx, ny = 6, 5
    w = _states(rng, nx * ny)
    bc = np.array(bc, dtype=np.int64)
    ext = _states(rng, 4)
    ws = _rows(w)
    sx, sy = np.empty_like(ws), np.empty_like(ws)
    K.limited_slopes_into(ws, nx, ny, bc, K.LIM_MC, np.zeros(2, dtype=np.bool_), sx, sy)
    # the reconstruction's centre: W itself (SSP-RK2) or a perturbed W (a Hancock half step)
    wc = _rows(w * (1.0 + 0.05 * rng.normal(size=w.shape))) if hancock else ws
    flag = (rng.random(nx * ny) < 0.3).astype(np.int8)     # some cells on the fallback
    fx = np.empty((4, (nx + 1) * ny))
    fy = np.empty((4, nx * (ny + 1)))
    walled = np.zeros(2, dtype=np.bool_)
    xs, ys = np.empty((2, 4, nx * ny)), np.empty((2, 4, nx * ny))
    (xa, ya), (xb, yb), _, _ = _pair("face_states_into", None, wc, sx, sy, walled, outs=[xs, ys])
    np.testing.assert_array_equal(xa, xb)   # W_c ± s/2: the same two operations in both
    np.testing.assert_array_equal(ya, yb)
    (ax, ay), (bx, by), _, _ = _pair("face_fluxes_into", None, ws, sx, sy, xa, ya, flag, nx, ny,
                                     GAMMA, bc, ext, walled, outs=[fx, fy])
    scale = max(np.abs(bx).max(), np.abs(by).max())
    np.testing.assert_allclose(ax, bx, rtol=0, atol=RTOL * scale * 10)
    np.testing.assert_allclose(ay, by, rtol=0, atol=RTOL * scale * 10)
    u = _conservative(w)
    (ua,), (ub,), _, _ = _pair("flux_update_into", None, u, ax, ay, nx, ny, 1e-6, 2e-6,
                               walled, outs=[u])
    np.testing.assert_allclose(ua, ub, rtol=RTOL, atol=RTOL * scale * 1e-6)
    (ra,), (rb,), _, _ = _pair("side_rates_into", None, ax, ay, nx, ny, 0.01, 0.02,
                               walled, outs=[np.empty((4, 4))])
    np.testing.assert_allclose(ra, rb, rtol=RTOL, atol=RTOL * scale)


@pytest.mark.parametrize("bc", [(0, 0, 0, 0), (1, 2, 3, 0)])
def test_hancock_predictor(bc):
    rng = np.random.default_rng(11 + sum(bc))
    nx, ny = 6, 5
    w = _rows(_states(rng, nx * ny, spread=2.0))
    bc = np.array(bc, dtype=np.int64)
    sx, sy = np.empty_like(w), np.empty_like(w)
    K.limited_slopes_into(w, nx, ny, bc, K.LIM_MC, np.zeros(2, dtype=np.bool_), sx, sy)
    sx[3, 3] = -10.0 * w[3, 3]             # cell 3's pressure slope: a negative face pressure
    flag = np.zeros(nx * ny, dtype=np.int8)
    # λ = Δt/Δx of a Courant number ~ 1 for |u| + c ~ 700 m/s (the states above)
    wa, wb = np.empty_like(w), np.empty_like(w)
    fa, fb = flag.copy(), flag.copy()
    na = K.hancock_predict_into(w, sx, sy, 1.0 / 700, 0.5 / 700, GAMMA, wa, fa)
    nb = R.hancock_predict_into(w, sx, sy, 1.0 / 700, 0.5 / 700, GAMMA, wb, fb)
    scale = np.abs(wb).max(axis=1)[:, None]   # per row: ρ, u, v and p differ in size
    np.testing.assert_allclose(wa / scale, wb / scale, rtol=0, atol=10 * RTOL)
    np.testing.assert_array_equal(fa, fb)
    assert na == nb >= 1 and fa[3] == 1


@pytest.mark.parametrize("hancock", [False, True])
def test_muscl_stage(hancock):
    """The fused stage (slopes, predictor, fluxes, update, fallback, side rates) against the
    twins' composition, on a state with a 1e4 pressure jump that triggers the fallback."""
    rng = np.random.default_rng(3)
    nx, ny = 7, 6
    w = _states(rng, nx * ny)
    w[: nx * 2, 3] *= 1e4
    u = _conservative(w)
    bc = np.array((0, 1, 2, 0), dtype=np.int64)
    ext = _states(rng, 4)
    n = nx * ny
    lam = 0.45 / 4e4                       # Δt/Δx: Courant ~ 0.5 for |u| + c ~ 4e4 m/s here
    walled = np.zeros(2, dtype=np.bool_)
    args = (u, lam, lam, hancock, nx, ny, 0.01, 0.01, GAMMA, bc, ext, walled, K.LIM_MC, 32)
    outs = [np.empty((4, n)), np.empty((4, n)), np.empty((4, n)), np.empty((4, n)),
            np.empty((2, 4, n)), np.empty((2, 4, n)),
            np.zeros(n, np.int8), np.empty((4, (nx + 1) * ny)), np.empty((4, nx * (ny + 1))),
            np.empty((n, 4)), np.empty((4, 4))]
    a, b, ca, cb = _pair("muscl_stage_into", None, *args, outs=outs)
    assert ca == cb > 0                    # the fallback fired (the jump of 1e4)
    for k in (6, 9, 10):                   # the flags, the update, the side rates
        np.testing.assert_allclose(a[k], b[k], rtol=1e-11, atol=1e-11 * np.abs(b[k]).max())


@pytest.mark.parametrize("hancock", [False, True])
def test_explicit_target(hancock):
    """The step's target in one call (U(Y_n), one or two stages, Y(U*), the weighted rates)
    against the twins' composition, with the fallback firing (a 1e4 pressure jump)."""
    rng = np.random.default_rng(3)
    nx, ny = 7, 6
    n = nx * ny
    w = _states(rng, n)
    w[: nx * 2, 3] *= 1e4
    y = np.empty((n, 4))
    K.y_from_conservative_into(_conservative(w), GAS_R, GAMMA, y)
    bc = np.array((0, 1, 2, 0), dtype=np.int64)
    ext = _states(rng, 4)
    dt = 0.35 * 0.01 / 4e4                 # Courant ~ 0.35 for |u| + c ~ 4e4 m/s, Δx = 0.01 m
    res = []
    for mod in (K, R):
        work = K.empty_work(n, nx, ny)
        outs = [np.empty((n, 4)), np.empty((n, 4)), np.empty((n, 4)), np.empty((4, 4))]
        count = mod.explicit_target_into(y, dt, hancock, nx, ny, 0.01, 0.01, GAS_R, GAMMA, bc,
                                         ext, np.zeros(2, dtype=np.bool_), K.LIM_MC, 32, work,
                                         False, *outs)
        res.append((count, outs))
    (ca, a), (cb, b) = res
    assert ca == cb > 0
    for x, y_ in zip(a, b):
        assert np.isfinite(y_).all()
        np.testing.assert_allclose(x, y_, rtol=1e-11, atol=1e-11 * np.abs(y_).max())


def test_walled_strip_has_no_flux_across():
    """One cell between two slip walls in y: no y-flux, and x-fluxes as without the flag."""
    rng = np.random.default_rng(21)
    nx, ny = 8, 1
    w = _states(rng, nx)
    ws = _rows(w)
    bc = np.zeros(4, dtype=np.int64)
    sx, sy = np.empty_like(ws), np.empty_like(ws)
    K.limited_slopes_into(ws, nx, ny, bc, K.LIM_MC, np.zeros(2, dtype=np.bool_), sx, sy)
    flag = np.zeros(nx, dtype=np.int8)
    ext = np.zeros((4, 4))
    out = {}
    for walled in ((False, False), (False, True)):
        fx, fy = np.empty((4, (nx + 1) * ny)), np.empty((4, nx * (ny + 1)))
        xs, ys = np.empty((2, 4, nx)), np.empty((2, 4, nx))
        K.face_states_into(ws, sx, sy, np.array(walled), xs, ys)
        (ax, ay), (bx, by), _, _ = _pair("face_fluxes_into", None, ws, sx, sy, xs, ys, flag, nx,
                                         ny, GAMMA, bc, ext, np.array(walled), outs=[fx, fy])
        np.testing.assert_allclose(ax, bx, rtol=0, atol=RTOL * 10 * np.abs(bx).max())
        np.testing.assert_allclose(ay, by, rtol=0, atol=RTOL * 10 * np.abs(by).max())
        out[walled] = ax, ay
    np.testing.assert_array_equal(out[False, True][0], out[False, False][0])
    assert not out[False, True][1].any()
    # the update and the side rates leave the walled direction's zero fluxes out: the same
    # bits as adding them (x − (+0) = x; sums of +0 are +0)
    fx, fy = out[False, True]
    u = _conservative(w)
    for kernel, args, shape in (("flux_update_into", (u, fx, fy, nx, ny, 1e-6, 2e-6), u.shape),
                                ("side_rates_into", (fx, fy, nx, ny, 0.01, 0.02), (4, 4))):
        a, b = np.empty(shape), np.empty(shape)
        getattr(K, kernel)(*args, np.zeros(2, np.bool_), a)
        getattr(K, kernel)(*args, np.array([False, True]), b)
        assert a.tobytes() == b.tobytes()


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 10_000))
def test_residual_source_and_totals(seed):
    rng = np.random.default_rng(seed)
    n = 12
    y = np.empty((n, 4))
    K.y_from_conservative_into(_conservative(_states(rng, n)), GAS_R, GAMMA, y)
    y_target = y * (1.0 + 0.01 * rng.normal(size=y.shape))
    u_target = np.empty_like(y)
    K.conservative_from_y_into(y_target, GAS_R, GAMMA, u_target)
    source = rng.normal(size=(n, 4))
    # arbitrary coefficients of generalized-α's size: scale = (α_m/γ) V/Δt, c_s, V, γ_a
    (ra, ma), (rb, mb), _, _ = _pair("explicit_residual_into", None, y, y_target, u_target,
                                     source, 3.0e2, 0.25, GAS_R, GAMMA, 1e-4,
                                     outs=[y, np.empty((n, 4, 4))])
    np.testing.assert_allclose(ra, rb, rtol=1e-9, atol=1e-9 * np.abs(rb).max())
    np.testing.assert_allclose(ma, mb, rtol=1e-8, atol=1e-8 * np.abs(mb).max())
    sa, sb = source.copy(), source.copy()
    K.source_rate_update(y, u_target, 3.0e2, 0.6, GAS_R, GAMMA, sa, np.empty_like(y))
    R.source_rate_update(y, u_target, 3.0e2, 0.6, GAS_R, GAMMA, sb, np.empty_like(y))
    np.testing.assert_allclose(sa, sb, rtol=1e-9, atol=1e-9 * np.abs(sb).max())
    (ta,), (tb,), _, _ = _pair("totals_into", None, y, GAS_R, GAMMA, 1e-4, outs=[np.empty(5)])
    np.testing.assert_allclose(ta, tb, rtol=1e-12, atol=1e-12 * np.abs(tb).max())
    # the sides' rates at the α_m level: (γ, α_m) of ρ∞ = 0.5 are (2/3, 5/6)
    step, old_rate = rng.normal(size=(4, 4)), rng.normal(size=(4, 4))
    (sa, ra), (sb, rb) = [old_rate.copy(), np.empty((4, 4))], [old_rate.copy(), np.empty((4, 4))]
    K.side_rates_commit(step, 2 / 3, 5 / 6, sa, ra)
    R.side_rates_commit(step, 2 / 3, 5 / 6, sb, rb)
    np.testing.assert_allclose(sa, sb, rtol=RTOL, atol=RTOL)
    np.testing.assert_allclose(ra, rb, rtol=RTOL, atol=RTOL)
    assert not np.allclose(sa, old_rate)


def test_flag_bad_cells():
    rng = np.random.default_rng(5)
    u = _conservative(_states(rng, 12))
    u[2, 0] = -1.0                        # negative density
    u[5, 3] = 0.1 * 0.5 * (u[5, 1] ** 2 + u[5, 2] ** 2) / u[5, 0]   # negative internal energy
    u[7, 3] = np.nan
    fa = np.zeros(12, dtype=np.int8)
    fa[5] = 1                             # already flagged: not counted again
    fb = fa.copy()
    assert K.flag_bad_cells(u, GAMMA, fa) == R.flag_bad_cells(u, GAMMA, fb) == 2
    np.testing.assert_array_equal(fa, fb)
    assert set(np.flatnonzero(fa)) == {2, 5, 7}


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 10_000))
def test_secant_mass(seed):
    rng = np.random.default_rng(seed)
    wa, wb = _states(rng, 10), _states(rng, 10)
    ya = np.column_stack([wa[:, 3], wa[:, 1:3], wa[:, 3] / (wa[:, 0] * GAS_R)])
    yb = np.column_stack([wb[:, 3], wb[:, 1:3], wb[:, 3] / (wb[:, 0] * GAS_R)])
    out = np.empty((10, 4, 4))
    (a,), (b,), _, _ = _pair("secant_mass_into", None, ya, yb, GAS_R, GAMMA, 2e-4,
                             outs=[out])
    np.testing.assert_allclose(a, b, rtol=1e-9, atol=0)    # the twin divides by each leg
    # the defining property: M (Y_b − Y_a) = V (U(Y_b) − U(Y_a))
    ua, ub = np.empty((10, 4)), np.empty((10, 4))
    K.conservative_from_y_into(ya, GAS_R, GAMMA, ua)
    K.conservative_from_y_into(yb, GAS_R, GAMMA, ub)
    lhs = np.einsum("ckl,cl->ck", a, yb - ya)
    np.testing.assert_allclose(lhs, 2e-4 * (ub - ua), rtol=1e-11,
                               atol=1e-11 * 2e-4 * np.abs(ub - ua).max())


def test_signal_rate_and_first_bad_cell():
    rng = np.random.default_rng(9)
    w = _states(rng, 15)
    yw = np.empty_like(w)
    K.y_from_conservative_into(_conservative(w), GAS_R, GAMMA, yw)
    for inv in ((100.0, 50.0), (100.0, 0.0)):            # 2-D, and a walled y (a strip)
        assert K.max_signal_rate(yw, GAS_R, GAMMA, *inv) == pytest.approx(
            R.max_signal_rate(yw, GAS_R, GAMMA, *inv), rel=RTOL)
    yw[4, 3] = -1.0
    assert np.isnan(K.max_signal_rate(yw, GAS_R, GAMMA, 1.0, 1.0))
    assert np.isnan(R.max_signal_rate(yw, GAS_R, GAMMA, 1.0, 1.0))
    y = np.abs(rng.normal(size=(8, 4))) + 1.0
    assert K.first_bad_cell(y) == R.first_bad_cell(y) == (-1, 0)
    for c, k, v, code in ((3, 0, -1.0, 2), (1, 3, 0.0, 3), (2, 1, np.inf, 1)):
        bad = y.copy()
        bad[c, k] = v
        assert K.first_bad_cell(bad) == R.first_bad_cell(bad) == (c, code)


@pytest.mark.parametrize("nx,ny", [(5, 4), (1, 3), (2, 1)])
def test_dual_basis(nx, ny):
    rng = np.random.default_rng(nx * 10 + ny)
    lower, upper = np.array([0.1, -0.2]), np.array([0.6, 0.4])
    dx, dy = (upper - lower) / [nx, ny]
    pts = lower + (upper - lower) * rng.uniform(-0.1, 1.1, size=(40, 2))
    pts[:4] = [lower, upper, [lower[0], upper[1]], [upper[0], lower[1]]]   # the corners
    m = len(pts)
    outs = [np.empty((m, 4), np.int64), np.empty((m, 4)), np.empty((m, 4, 2)),
            np.empty(m, bool)]
    a, b, _, _ = _pair("dual_basis_into", None, pts, lower, upper, dx, dy, nx, ny, outs=outs)
    for x, y in zip(a, b):
        np.testing.assert_allclose(x, y, rtol=0, atol=1e-13)


def test_vectorised_sweep_is_the_scalar_flux_bit_for_bit():
    """The interior faces' SIMD sweep (:func:`K._hllc_run` over runs of faces) gives exactly
    :func:`K.hllc_flux` of each face's two states, called one face at a time."""
    rng = np.random.default_rng(5)
    nx, ny = 9, 7
    w = _states(rng, nx * ny, spread=2.0)
    w[::5, 1] *= 10.0                       # supersonic faces of both signs among them
    w[::7, 2] *= -10.0
    w = _rows(w)
    sx, sy = np.empty_like(w), np.empty_like(w)
    bc = np.array((1, 1, 1, 1), dtype=np.int64)
    walled = np.zeros(2, dtype=np.bool_)
    K.limited_slopes_into(w, nx, ny, bc, K.LIM_MC, walled, sx, sy)
    xs, ys = np.empty((2, 4, nx * ny)), np.empty((2, 4, nx * ny))
    K.face_states_into(w, sx, sy, walled, xs, ys)
    fx, fy = np.empty((4, (nx + 1) * ny)), np.empty((4, nx * (ny + 1)))
    K.face_fluxes_into(w, sx, sy, xs, ys, np.zeros(nx * ny, np.int8), nx, ny, GAMMA, bc,
                       np.zeros((4, 4)), walled, fx, fy)
    for j in range(ny):
        for i in range(1, nx):
            a, b = xs[1, :, i - 1 + nx * j], xs[0, :, i + nx * j]
            f = K.hllc_flux(a[0], a[1], a[2], a[3], b[0], b[1], b[2], b[3], GAMMA)
            assert tuple(fx[:, i + (nx + 1) * j]) == f
    for g in range(nx, nx * ny):
        a, b = ys[1, :, g - nx], ys[0, :, g]
        fm, fn, ft, fe = K.hllc_flux(a[0], a[2], a[1], a[3], b[0], b[2], b[1], b[3], GAMMA)
        assert tuple(fy[:, g]) == (fm, ft, fn, fe)


def _summary_states(rng, n):
    """Y of admissible cells, then copies with one bad cell each (every code of
    first_bad_cell, at the first, a middle and the last cell)."""
    y = np.empty((n, 4))
    K.y_from_conservative_into(_conservative(_states(rng, n)), GAS_R, GAMMA, y)
    states = [y]
    for c, k, v in ((0, 0, -1.0), (n // 2, 0, 0.0), (n // 2, 3, -1.0), (n - 1, 1, np.inf),
                    (n // 2, 2, np.nan), (3, 3, -np.inf)):
        bad = y.copy()
        bad[c, k] = v
        bad[n - 2, 0] = -2.0               # a later bad cell: the first one is reported
        states.append(bad)
    return states


@pytest.mark.parametrize("inv", [(100.0, 50.0), (100.0, 0.0)])   # 2-D, and a walled y
def test_state_summary_is_each_kernel_bit_for_bit(inv):
    """The fast path's one pass over Y* gives exactly what conservative_from_y_into,
    totals_into, max_signal_rate and first_bad_cell give one at a time (and its twin agrees)."""
    rng = np.random.default_rng(17)
    n = 40
    states = _summary_states(rng, n)
    for y in states:
        outs = [np.empty((n, 4)), np.empty(5), np.empty(1), np.empty(2, np.int64)]
        K.state_summary_into(y, GAS_R, GAMMA, 1e-4, *inv, *outs)
        u, tot = np.empty((n, 4)), np.empty(5)
        K.conservative_from_y_into(y, GAS_R, GAMMA, u)
        K.totals_into(y, GAS_R, GAMMA, 1e-4, tot)
        assert outs[0].tobytes() == u.tobytes()
        assert outs[1].tobytes() == tot.tobytes()
        rate = K.max_signal_rate(y, GAS_R, GAMMA, *inv)
        assert outs[2][0] == rate or (np.isnan(rate) and np.isnan(outs[2][0]))
        assert tuple(outs[3]) == K.first_bad_cell(y)
        twin = [np.empty_like(o) for o in outs]
        R.state_summary_into(y, GAS_R, GAMMA, 1e-4, *inv, *twin)
        np.testing.assert_array_equal(twin[3], outs[3])
        np.testing.assert_array_equal(twin[2], outs[2])      # NaN where bad, in both
        if outs[3][0] < 0:                 # finite totals: the twin sums in another order
            np.testing.assert_allclose(twin[1], outs[1], rtol=1e-12, atol=0)
            np.testing.assert_allclose(twin[0], outs[0], rtol=RTOL, atol=0)
    # T = 0 (which the separate kernels divide by, raising): no error, the cell reported
    y = states[0].copy()
    y[5, 3] = 0.0
    outs = [np.empty((n, 4)), np.empty(5), np.empty(1), np.empty(2, np.int64)]
    K.state_summary_into(y, GAS_R, GAMMA, 1e-4, *inv, *outs)
    assert tuple(outs[3]) == K.first_bad_cell(y) == (5, 3) and np.isnan(outs[2][0])


def test_source_rate_from_u_and_same_values():
    rng = np.random.default_rng(23)
    n = 30
    u, u_target, source = (rng.normal(size=(n, 4)) for _ in range(3))
    sa, sb = source.copy(), source.copy()
    K.source_rate_from_u(u, u_target, 3.0e2, 0.6, sa)      # (γ_a of ρ∞ ≈ 0.5's size)
    R.source_rate_from_u(u, u_target, 3.0e2, 0.6, sb)
    np.testing.assert_allclose(sa, sb, rtol=RTOL, atol=RTOL * np.abs(sb).max())
    b = u.copy()
    assert K.same_values(u, b) and R.same_values(u, b)
    for value in (np.nextafter(u[7, 2], np.inf), np.nan):
        b[7, 2] = value
        assert not K.same_values(u, b) and not R.same_values(u, b)


def _fresh_ir(kernel, *args) -> str:
    """LLVM IR of a fresh compile of ``kernel`` (a cached dispatcher keeps none) for ``args``."""
    import numba

    fn = numba.njit(kernel.py_func, error_model="numpy")
    fn(*args)
    return next(iter(fn.inspect_llvm().values()))


def test_the_face_sweep_vectorises():
    """The step's speed rests on LLVM vectorising its loops (docs/benchmarks/
    fluid_vs_pyclaw_fv_profile.md); the HLLC sweep, half the step, was scalar while hllc_flux
    was a call: vector sqrt in its IR (any SIMD width, ``<k x double>``)."""
    import re

    n = 64
    w = _rows(_states(np.random.default_rng(2), n))
    runs = [np.ascontiguousarray(w[k]) for k in (0, 1, 2, 3, 0, 1, 2, 3)]
    ir = _fresh_ir(K._hllc_run, *runs, GAMMA, *(np.empty(n) for _ in range(4)))
    assert re.search(r"llvm\.sqrt\.v\d+f64", ir)


@pytest.mark.slow
def test_the_cell_loops_vectorise():
    """The predictor (vector division) and the superbee slopes (vector selects) over (4, n)
    rows vectorise (slow: the slopes compile one copy per limiter)."""
    import re

    n = 64
    w = _rows(_states(np.random.default_rng(2), n))
    s = np.zeros_like(w)
    ir = _fresh_ir(K.hancock_predict_into, w, s, s, 1e-3, 1e-3, GAMMA, np.empty_like(w),
                   np.zeros(n, np.int8))
    assert re.search(r"fdiv <\d+ x double>", ir)
    ir = _fresh_ir(K.limited_slopes_into, w, 8, 8, np.zeros(4, np.int64), K.LIM_SUPERBEE,
                   np.zeros(2, np.bool_), s, np.empty_like(w))
    assert re.search(r"select <\d+ x i1> .*<\d+ x double>", ir)
