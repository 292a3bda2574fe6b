"""The bound-preserving limiter (plugins/iga_fluid/limiter.py): its kernels against their numpy
twins, its wave-speed bound against the exact Riemann solver, the graph scheme's conservation
and positivity, and the limiter on a point blast that stops at step 1 without it."""

import math
import sys
from pathlib import Path

import numpy as np
import pytest

from blastfsi.core.errors import InstabilityError, SceneError
from blastfsi.core.integrator import NonFiniteIncrement
from blastfsi.core.simulation import build_background
from blastfsi.plugins.iga_fluid import limiter as L
from blastfsi.plugins.iga_fluid import reference as R
from blastfsi.plugins.iga_fluid.config import (
    Boundaries,
    GasState,
    IGAFluidConfig,
    Region,
    Stabilization,
)
from blastfsi.plugins.iga_fluid.exact import GasState as ExactState
from blastfsi.plugins.iga_fluid.exact import RiemannSolution
from blastfsi.plugins.iga_fluid.model import IGAFluid

sys.path.insert(0, str(Path(__file__).resolve().parents[3] / "benchmarks"))
import fluid_limiter_study as study  # noqa: E402
import fluid_problems as fp  # noqa: E402

from blastfsi.core.integrator import GeneralizedAlpha

LEVELS = GeneralizedAlpha().levels   # the step levels of the scene defaults (ρ∞ = 0.5, 3 passes)

GAMMA = 1.4
SLIP = Boundaries(left="slip", right="slip", bottom="slip", top="slip")


def _fluid(p=2, n=(4, 3), boundaries=SLIP, limiter=True, **kw):
    cfg = IGAFluidConfig(lower=(0.0, 0.0), upper=(0.4, 0.3), elements=n, degree=p, gas=fp.GAS,
                         ambient=GasState(p=1.0, T=1.0), boundaries=boundaries,
                         stabilization=Stabilization(limiter=limiter, **kw))
    return build_background("iga_fluid", cfg, LEVELS)


def _random_states(f, seed=0):
    """Admissible conservative states with jumps of 1e3 in p and 1e2 in ρ between neighbours."""
    rng = np.random.default_rng(seed)
    n = f.n_ctrl
    rho = 10.0 ** rng.uniform(-1, 1, n)
    vel = rng.uniform(-2, 2, (n, 2))
    p = 10.0 ** rng.uniform(-1.5, 1.5, n)
    return np.column_stack([rho, rho * vel[:, 0], rho * vel[:, 1],
                            p / (GAMMA - 1) + 0.5 * rho * (vel ** 2).sum(axis=1)])


@pytest.mark.parametrize("p", [1, 2, 3])
def test_graph_kernels_match_numpy(p):
    f = _fluid(p)
    lim = f._lim
    u = _random_states(f)
    d1, d2 = np.empty(lim["cols"].size), np.empty(lim["cols"].size)
    L.graph_viscosity_into(u, lim["row_ptr"], lim["cols"], lim["c"], GAMMA, d1)
    R.graph_viscosity_into(u, lim["row_ptr"], lim["cols"], lim["c"], GAMMA, d2)
    np.testing.assert_allclose(d1, d2, rtol=1e-13, atol=0)
    fl = np.empty((f.n_ctrl, 2, 4))
    L.fluxes_into(u, GAMMA, fl)
    o1, o2 = np.empty_like(u), np.empty_like(u)
    L.low_order_step_into(u, lim["row_ptr"], lim["cols"], lim["c"], lim["mass"], d1, fl, 1e-3, o1)
    R.low_order_step_into(u, lim["row_ptr"], lim["cols"], lim["c"], lim["mass"], d1, fl, 1e-3, o2)
    scale = np.abs(o2 - u).max(axis=0)              # the update's own size per variable
    assert np.all(np.abs(o1 - o2) <= 1e-12 * scale), np.abs(o1 - o2).max(axis=0) / scale


@pytest.mark.parametrize("p", [1, 2, 4])
def test_graph_coefficients_partition_of_unity(p):
    """Σ_j c_ij = ∫N_i ∇(Σ_j N_j) = 0 and Σ_i m_i = the domain's area (0.4 × 0.3 m²)."""
    f = _fluid(p)
    lim = f._lim
    rows = np.repeat(np.arange(f.n_ctrl), np.diff(lim["row_ptr"]))
    sums = np.zeros((f.n_ctrl, 2))
    np.add.at(sums, rows, lim["c"])
    assert np.abs(sums).max() < 1e-14 * np.abs(lim["c"]).max() * 10
    assert lim["mass"].min() > 0 and math.isclose(lim["mass"].sum(), 0.12, rel_tol=1e-13)


@pytest.mark.parametrize("left, right", [
    ((1.0, 0.0, 1.0), (0.125, 0.0, 0.1)),                 # Sod (Toro test 1)
    ((1.0, -2.0, 0.4), (1.0, 2.0, 0.4)),                  # double rarefaction (Toro test 2)
    ((1.0, 0.0, 1000.0), (1.0, 0.0, 0.01)),               # Toro test 3 (strong shock)
    ((1.0, 0.0, 1.0), (1.0, 0.0, 1e-5)),                  # pressure ratio 1e5 at equal ρ
    ((5.99924, 19.5975, 460.894), (5.99242, -6.19633, 46.0950)),   # Toro test 5 (collision)
])
def test_lambda_max_bounds_the_exact_wave_speeds(left, right):
    """The two-rarefaction bound is ≥ the fastest |wave speed| of the exact solution (Toro's
    tests, Riemann Solvers 3rd ed. Table 4.1) and within 3× of it for these cases."""
    lam = L.lambda_max(left[0], left[1], left[2], right[0], right[1], right[2], GAMMA)
    exact = RiemannSolution.solve(ExactState(*left), ExactState(*right), GAMMA)
    speeds = exact.wave_speeds()
    fastest = max(abs(speeds["left_outer"]), abs(speeds["right_outer"]))
    assert fastest <= lam * (1 + 1e-12) and lam < 3 * fastest


def test_low_order_update_conserves_and_stays_positive_in_a_closed_box():
    """Slip walls all round: Σ m_i U_i keeps mass and energy to round-off (momentum changes by
    the walls' pressure force only), and ρ, ρe stay positive from states 1e3 apart."""
    f = _fluid(2, n=(6, 5))
    lim = f._lim
    u0 = _random_states(f, seed=3)
    for k in (1, 2):                               # the walls' normal velocity is imposed
        u0[lim["fixed_u"][k - 1], k] = 0.0
    np.copyto(lim["u_n"], u0)
    dt = 0.3 * f.h_min / 10.0                       # waves here are ≲ 10 m/s
    f._low_order_into(dt)
    ul = lim["u_low"]
    m = lim["mass"]
    for k in (0, 3):
        assert abs(m @ ul[:, k] / (m @ u0[:, k]) - 1) < 1e-13
    rho_e = ul[:, 3] - 0.5 * (ul[:, 1] ** 2 + ul[:, 2] ** 2) / ul[:, 0]
    assert ul[:, 0].min() > 0 and rho_e.min() > 0


def _limiting_case(p=2, n=(10, 8), seed=4):
    """A fluid's graph, an admissible low-order state, its bounds (κ = 0.1, 10 % slack) and a
    high-order state: the low-order one perturbed by 1 %, and by 30 % at a tenth of the points,
    which pushes some of them out of their bounds (ρe < 0, ρ above the neighbours' largest)."""
    f = _fluid(p, n=n)
    lim = f._lim
    rng = np.random.default_rng(seed)
    u_low = _random_states(f, seed)
    bounds = np.empty((f.n_ctrl, L.N_BOUNDS))
    L.neighbour_bounds_into(u_low, lim["row_ptr"], lim["cols"], 0.1, 0.1, bounds)
    size = np.where(rng.random(f.n_ctrl) < 0.1, 0.3, 0.01)[:, None]
    u_high = u_low * (1.0 + size * rng.normal(0.0, 1.0, u_low.shape))
    return f, u_low, u_high, bounds


@pytest.mark.parametrize("p", [1, 2, 3])
def test_bounds_and_pair_limits_match_numpy(p):
    """Twins: neighbourhood bounds (numpy reductions), pair limits (closed-form roots of the
    quadratic ρ(t)(ρe(t) − ρe_min) against the kernel's bisection: 2^-40 ≈ 1e-12) and the
    application."""
    f, u_low, u_high, bounds = _limiting_case(p)
    lim = f._lim
    b2 = np.empty_like(bounds)
    R.neighbour_bounds_into(u_low, lim["row_ptr"], lim["cols"], 0.1, 0.1, b2)
    np.testing.assert_allclose(bounds, b2, rtol=1e-14)
    pairs = lim["pairs"]
    flux = np.random.default_rng(1).normal(0.0, 0.2, (lim["cols"].size, 4)) * \
        np.abs(u_low).mean(axis=0)
    flux -= flux[pairs.transpose]                    # antisymmetric
    nnz = flux.shape[0]
    steps = [np.empty(nnz) for _ in range(4)]
    args = (u_low, u_high, flux, lim["mass"], lim["row_ptr"], lim["cols"], bounds)
    L.pair_steps_into(*args, steps[0], steps[1])
    R.pair_steps_into(*args, steps[2], steps[3])
    assert 0.01 < np.mean(steps[0] < 1) and np.abs(steps[0] - steps[2]).max() < 1e-9
    assert 0.01 < np.mean(steps[1] < 1) and np.abs(steps[1] - steps[3]).max() < 1e-9
    outside = np.empty(f.n_ctrl, bool)
    L.outside_into(u_high, bounds, outside)
    s1, s2 = outside.copy(), outside.copy()
    l1, l2 = np.empty(nnz), np.empty(nnz)
    n1 = L.pair_limits_into(steps[0], steps[1], lim["row_ptr"], lim["cols"], pairs.transpose,
                            s1, l1)
    n2 = R.pair_limits_into(steps[0], steps[1], lim["row_ptr"], lim["cols"], pairs.transpose,
                            s2, l2)
    assert n1 == n2 > outside.sum() and np.array_equal(s1, s2) and np.array_equal(l1, l2)
    o1, o2 = np.empty_like(u_low), np.empty_like(u_low)
    c1, c2 = np.empty(f.n_ctrl, bool), np.empty(f.n_ctrl, bool)
    n1 = L.apply_limits_into(u_high, flux, l1, lim["mass"], lim["row_ptr"], lim["cols"], o1, c1)
    n2 = R.apply_limits_into(u_high, flux, l1, lim["mass"], lim["row_ptr"], lim["cols"], o2, c2)
    assert n1 == n2 and np.array_equal(c1, c2)
    np.testing.assert_allclose(o1, o2, rtol=1e-12, atol=1e-14 * np.abs(u_high).max())


@pytest.mark.parametrize("p", [1, 2, 4])
def test_pair_flux_limiting_conserves_and_keeps_the_bounds(p):
    """Σ_i m_i U_i of the limited state is the low-order state's to round-off (antisymmetric
    fluxes, symmetric limiters, the total difference taken where U^H is outside), every point
    ends inside its bounds (the convex combinations of GNPT 2018), and points whose pairs are all
    unlimited keep U^H bit for bit."""
    f, u_low, u_high, bounds = _limiting_case(p)
    pairs = f._lim["pairs"]
    m = f._lim["mass"]
    outside = np.empty(f.n_ctrl, bool)
    assert L.outside_into(u_high, bounds, outside) > 0
    out = np.empty_like(u_high)
    n = pairs.limit_into(u_high, u_low, bounds, out)
    assert 0 < n < f.n_ctrl
    total = m @ np.abs(u_high)
    assert np.all(np.abs(m @ out - m @ u_low) <= 1e-13 * total)
    assert L.outside_into(out, bounds, outside) == 0
    assert np.array_equal(out[~pairs.changed], u_high[~pairs.changed])


@pytest.mark.parametrize("p", [2, 4])
def test_pair_flux_limiting_leaves_exempt_points_to_their_sources(p):
    """Points a coupling's source acts on (``exempt``) are held to no bounds: every second
    point outside its bounds is exempt here; they never join the limited set S, every
    other point still ends inside its bounds, and Σ_i m_i U_i is still the low-order state's."""
    f, u_low, u_high, bounds = _limiting_case(p)
    pairs = f._lim["pairs"]
    m = f._lim["mass"]
    outside = np.empty(f.n_ctrl, bool)
    L.outside_into(u_high, bounds, outside)
    exempt = np.zeros(f.n_ctrl, bool)
    exempt[np.nonzero(outside)[0][::2]] = True
    assert 0 < exempt.sum() < outside.sum()
    out = np.empty_like(u_high)
    assert pairs.limit_into(u_high, u_low, bounds, out, exempt) > 0
    assert not (pairs.limited & exempt).any()
    total = m @ np.abs(u_high)
    assert np.all(np.abs(m @ out - m @ u_low) <= 1e-13 * total)
    L.outside_into(out, bounds, outside)
    assert not (outside & ~exempt).any()
    # a non-finite exempt point (a diverging source) is not hidden: the state is left as it is
    u_high[np.nonzero(exempt)[0][0], 3] = np.nan
    assert pairs.limit_into(u_high, u_low, bounds, out, exempt) == 0
    np.testing.assert_array_equal(out, u_high)


def test_pair_flux_limiting_leaves_an_admissible_state_alone():
    f, u_low, _, bounds = _limiting_case()
    u_high = u_low * 1.01                          # inside the 10 % slack and above κ
    out = np.empty_like(u_high)
    assert f._lim["pairs"].limit_into(u_high, u_low, bounds, out) == 0
    assert np.array_equal(out, u_high)


@pytest.mark.parametrize("p", [1, 2, 3, 4])
def test_a_limited_step_conserves_mass_and_energy_in_a_closed_box(p):
    """A 1e5:1 blast in a slip box (u·n = 0 on every side: nothing crosses it): every step in
    which the limiter acted ends with the quadrature totals ∫U(Y_h) of mass and energy it began
    with, to 1e-12 of them (measured ≤ 7e-14: the round-off of the sums; a step it did not act
    in moves them by up to 7e-4 here, the 3-pass corrector's own non-conservation)."""
    cfg = IGAFluidConfig(lower=(0.0, 0.0), upper=(1.0, 1.0), elements=(12, 12), degree=p,
                         gas=fp.GAS, ambient=GasState(p=1e-5, T=1e-5), boundaries=SLIP,
                         regions=(Region(shape="disc", center=(0.4, 0.45), radius=0.25, p=1.0,
                                         T=1.0),),
                         stabilization=Stabilization(limiter=True))
    f = build_background("iga_fluid", cfg, LEVELS)
    acted, worst = [], []
    conserve = f._conserve

    def recorded(dt):
        acted.append(dt)
        conserve(dt)

    f._conserve = recorded
    system = fp.UncoupledSystem(LEVELS, background=f)
    integ = fp.GeneralizedAlpha(rho_inf=0.5, passes=3)
    t = 0.0
    for n in range(8):
        # the CFL step of each step's start (a step fixed at the first one's reaches Courant
        # 1.03 by step 6 at p = 1 and 3, which the limiter refuses)
        dt = f.stable_dt().dt
        start = f._quadrature_totals(f.block.q[0])
        acted.clear()
        integ.step(system, t, dt)
        t += dt
        f.check(n + 1, t, dt)
        if acted:
            end = f._quadrature_totals(f.block.q[0])
            worst.append(np.abs(end - start)[[0, 3]] / np.abs(start[[0, 3]]))
    assert f.limited_points > 0 and len(worst) >= 3             # measured: 3–8 of 8 steps
    assert np.max(worst) < 1e-12


def test_limiter_needs_an_ideal_gas():
    from blastfsi.plugins.iga_fluid.gas import GasModel, IdealGas

    class Other(IdealGas):
        name = "other"

    assert issubclass(Other, GasModel)
    cfg = IGAFluidConfig(elements=(2, 2), stabilization=Stabilization(limiter=True))
    with pytest.raises(SceneError, match="ideal gas"):
        IGAFluid(cfg, LEVELS, gas=Other())


def test_point_blast_runs_with_the_limiter_and_stops_without():
    """The issue's failure: Sedov with ambient/disc pressure 1e-6 stops at step 1 without the
    limiter; with it, ρ, p, T stay positive (measured: 12 steps at 12², no failure)."""
    with pytest.raises((InstabilityError, NonFiniteIncrement)):
        fp.run(fp.sedov_config(12, limiter=False), 1.0, max_steps=3)
    out = fp.run(fp.sedov_config(12, limiter=True), 1.0, max_steps=12)
    y = out.fluid.block.q[0]
    assert out.fluid.limited_points > 0
    assert y[:, 0].min() > 0 and y[:, 3].min() > 0


@pytest.mark.slow
def test_sedov_against_the_similarity_solution():
    """20² and 40²: ρ, p, T > 0 to t = 1; the shock radius within 2 elements of the similarity
    solution's (sedov.py; ξ0 = 1.00402) at t = 0.25, 0.5, 0.75, 1; total energy ∫U(Y_h) within
    1 % at every step; peak ρ rising with resolution toward (γ + 1)/(γ − 1) = 6 (numbers in
    docs/verification/fluid.md §5, from `fluid_limiter_study.py sedov`)."""
    peaks = []
    for n in (20, 40):
        r = study.sedov_run(n)
        assert r["min_p"] > 0 and r["min_T"] > 0, (n, r)
        assert np.abs(r["radius_offsets"]).max() < 2.0, (n, r)
        assert r["energy_max"] < 0.01, (n, r)
        peaks.append(r["peak_rho"])
    assert peaks[0] < peaks[1] < 6.0, peaks


def _strip(nx, limiter):
    """Planar jump on [0, 1] × [0, 2/nx]: ρ = 1, p = 1 | ρ = 1, p = 1e-5 (pressure and
    temperature ratio 1e5), outflow ends, slip top and bottom."""
    w = 2.0 / nx
    return IGAFluidConfig(
        lower=(0.0, 0.0), upper=(1.0, w), elements=(nx, 2), degree=2, gas=fp.GAS,
        ambient=GasState(p=1e-5, T=1e-5),
        regions=(Region(shape="rectangle", lower=(-1.0, -1.0), upper=(0.5, 2 * w), p=1.0,
                        T=1.0),),
        boundaries=Boundaries(left="outflow", right="outflow", bottom="slip", top="slip"),
        stabilization=Stabilization(limiter=limiter))


def test_pressure_ratio_1e5_runs_positive_with_the_limiter():
    """The issue's 1e5 jump stops at step 1 without the limiter; with it ρ, p, T stay positive on
    a dense grid to t = 0.15 and L¹(ρ) against the exact solution is 0.186 (measured; the jump
    itself is 1, so 0.2 means the waves are in place)."""
    with pytest.raises((InstabilityError, NonFiniteIncrement)):
        fp.run(_strip(50, limiter=False), 0.15, max_steps=3)
    out = fp.run(_strip(50, limiter=True), 0.15)
    x = (np.arange(2000) + 0.5) / 2000
    y, th = out.fluid.state_at(np.column_stack([x, np.full_like(x, 0.02)]))
    assert y[:, 0].min() > 0 and y[:, 3].min() > 0 and th[:, 0].min() > 0
    exact = RiemannSolution.solve(ExactState(1.0, 0.0, 1.0), ExactState(1.0, 0.0, 1e-5), GAMMA)
    rho_ex, _, _ = exact(x, 0.15, 0.5)
    assert np.mean(np.abs(th[:, 0] - rho_ex)) < 0.2


@pytest.mark.slow
@pytest.mark.parametrize("name", [s[0] for s in study.STRIPS])
def test_strip_stays_positive_and_its_l1_error_falls(name):
    """The issue's strips at 50 and 100 elements against the exact Riemann solver: ρ, p, T > 0 at
    the control points and on a dense line, and L¹(ρ), L¹(p) fall (docs/verification/fluid.md
    §5; the contact's pressure stays exact, 4e-15)."""
    _, left, right, t_end = next(s for s in study.STRIPS if s[0] == name)
    runs = [study.strip(nx, left, right, t_end) for nx in (50, 100)]
    for r in runs:
        assert min(r["min_ctrl"]) > 0 and min(r["min_dense"]) > 0, r
    assert runs[1]["l1_rho"] < runs[0]["l1_rho"], runs
    assert runs[1]["l1_p"] < runs[0]["l1_p"] or runs[1]["l1_p"] < 1e-12, runs


@pytest.mark.slow
@pytest.mark.parametrize("n", [20, 40, 80])
@pytest.mark.parametrize("ratio", [1e3, 1e4, 1e5, 1e6])
def test_blast_matrix_stays_positive(ratio, n):
    """Pressure and temperature ratio both = ratio (equal density) in fluid_problems.blast: p, T
    > 0 at every control point to the end (measured min p 0.73–1 at 20² and 40²)."""
    out = fp.blast(ratio, n, temperature_ratio=ratio, stabilization=Stabilization(limiter=True))
    assert out.errors["min_p"] > 0 and out.errors["min_T"] > 0


@pytest.mark.parametrize("p", [1, 2, 3])
def test_element_totals_match_the_quadrature_totals(p):
    """limiter.element_totals (the restoration's local ∫U(Y_h)) over every element against the
    fluid's whole-field numpy path (interpolation, the gas model's thermo table, weighted sums) on
    random admissible control values: equal to round-off (1e-13 relative; the sums are in another
    order), and the totals of two halves of the elements add up to the whole."""
    cfg = IGAFluidConfig(lower=(0.0, 0.0), upper=(1.0, 0.8), elements=(5, 4), degree=p,
                         gas=fp.GAS, stabilization=Stabilization(limiter=True))
    f = build_background("iga_fluid", cfg, LEVELS)
    rng = np.random.default_rng(3)
    y = np.column_stack([rng.uniform(0.5, 2.0, f.n_ctrl), rng.uniform(-1, 1, (f.n_ctrl, 2)),
                         rng.uniform(0.5, 2.0, f.n_ctrl)])
    every = np.arange(f.nel)

    def local(elems):
        return L.element_totals(y, f.elem_ctrl, f.elem_tab, f.tab_N, f.tab_w, elems, f.gas.R,
                                f.gas.cv)

    whole = f._quadrature_totals(y)
    np.testing.assert_allclose(local(every), whole, rtol=1e-13, atol=1e-13 * np.abs(whole).max())
    np.testing.assert_allclose(local(every[::2]) + local(every[1::2]), whole, rtol=1e-13,
                               atol=1e-13 * np.abs(whole).max())
