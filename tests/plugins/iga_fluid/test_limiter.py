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


def test_limit_blends_only_where_the_bound_is_broken():
    u_low = np.array([[1.0, 0.0, 0.0, 2.5], [1.0, 0.5, 0.0, 2.5]])
    u_high = np.array([[1.1, 0.1, 0.0, 2.6], [1.0, 3.0, 0.0, 2.5]])   # 2nd: ρe = −2 < 0
    out, theta = np.empty_like(u_low), np.empty(2)
    upper = np.full((2, 2), 1e9)                    # no upper bound here
    n = L.limit_into(u_high, u_low, 0.1, upper, out, theta)
    assert n == 1 and theta[0] == 1.0 and np.array_equal(out[0], u_high[0])
    rho_e = out[1, 3] - 0.5 * (out[1, 1] ** 2 + out[1, 2] ** 2) / out[1, 0]
    bound = 0.1 * (2.5 - 0.125)                     # κ (ρe)_low of the second point
    assert 0.0 < theta[1] < 1.0 and bound <= rho_e < bound * (1 + 1e-6)


def test_limit_caps_an_overshoot_of_the_local_maximum():
    """Upper bounds: ρ ≤ ρ_max and E ≤ E_max (linear, so θ is exact)."""
    u_low = np.array([[1.0, 0.0, 0.0, 2.5]])
    u_high = np.array([[3.0, 0.0, 0.0, 10.0]])
    upper = np.array([[1.1, 3.0]])                  # ρ_max, E_max
    out, theta = np.empty_like(u_low), np.empty(1)
    assert L.limit_into(u_high, u_low, 0.1, upper, out, theta) == 1
    # ρ binds first: θ = (1.1 − 1)/(3 − 1) = 0.05 < (3 − 2.5)/(10 − 2.5)
    assert math.isclose(theta[0], 0.05, rel_tol=1e-12)
    assert math.isclose(out[0, 0], 1.1, rel_tol=1e-12) and out[0, 3] <= 3.0


def test_limiter_needs_an_ideal_gas():
    from blastfsi.plugins.iga_fluid.gas import GasModel, IdealGas

    class Other(IdealGas):
        name = "other"

    assert issubclass(Other, GasModel)
    cfg = IGAFluidConfig(elements=(2, 2), stabilization=Stabilization(limiter=True))
    with pytest.raises(SceneError, match="ideal gas"):
        IGAFluid(cfg, LEVELS, gas=Other())


def _sedov(n, limiter, ambient_ratio=1e-6):
    """Cylindrical Sedov on the quarter [0, 1.2]² (slip symmetry axes): energy E0 = 1 per unit
    length (full plane) in a disc of 3.5 elements, ρ = 1, ambient p = ``ambient_ratio`` × the
    disc's."""
    h = 1.2 / n
    r0 = 3.5 * h
    p_in = (GAMMA - 1.0) / (math.pi * r0 ** 2)
    return IGAFluidConfig(
        lower=(0.0, 0.0), upper=(1.2, 1.2), elements=(n, n), degree=2, gas=fp.GAS,
        ambient=GasState(p=p_in * ambient_ratio, T=p_in * ambient_ratio),
        regions=(Region(shape="disc", center=(0.0, 0.0), radius=r0, p=p_in, T=p_in),),
        boundaries=Boundaries(left="slip", bottom="slip", right="outflow", top="outflow"),
        stabilization=Stabilization(limiter=limiter))


def test_point_blast_runs_with_the_limiter_and_stops_without():
    """The issue's failure: Sedov with ambient/disc pressure 1e-6 stops at step 1 without the
    limiter; with it, ρ, p, T stay positive (measured: 12 steps at 12², no failure)."""
    with pytest.raises((InstabilityError, NonFiniteIncrement)):
        fp.run(_sedov(12, limiter=False), 1.0, max_steps=3)
    out = fp.run(_sedov(12, limiter=True), 1.0, max_steps=12)
    y = out.fluid.block.q[0]
    assert out.fluid.limited_points > 0
    assert y[:, 0].min() > 0 and y[:, 3].min() > 0


@pytest.mark.slow
@pytest.mark.parametrize("n", [20, 40])
def test_sedov_shock_radius(n):
    """Shock radius at t = 1 against R = ξ0 (E t²/ρ0)^(1/4), ξ0 = 1.004 for cylindrical γ = 1.4
    (Kamm & Timmes 2007, LA-UR-07-2849, α = 0.984 = ξ0^−4) within 2 elements; ρ, p, T > 0
    (measured: peak ρ at r = 0.987 at 20², 0.981 at 40²)."""
    out = fp.run(_sedov(n, limiter=True), 1.0)
    y = out.fluid.block.q[0]
    assert y[:, 0].min() > 0 and y[:, 3].min() > 0
    r = np.linspace(0.0, 1.15, 600)
    rho = out.fluid.probe("rho", np.column_stack([r, np.full_like(r, 1e-9)]))
    assert abs(r[rho.argmax()] - 1.004) < 2 * 1.2 / n


@pytest.mark.slow
@pytest.mark.xfail(reason="acceptance 1 %: the per-point blend does not conserve; measured "
                          "+2.0 % at 20², +1.55 % at 40² (docs/verification/fluid.md §5)",
                   strict=False)
def test_sedov_total_energy_within_one_percent():
    out = fp.run(_sedov(20, limiter=True), 1.0, record_integrals=True)
    e = [h[1]["energy"] for h in out.history]
    assert abs(e[-1] / e[0] - 1) < 0.01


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
    a dense grid to t = 0.15 and L¹(ρ) against the exact solution is 0.174 (measured; the jump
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
