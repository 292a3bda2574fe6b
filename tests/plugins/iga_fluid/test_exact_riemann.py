"""Exact Riemann solver (plugins/iga_fluid/exact.py) against Toro's published star states and
against the Rankine–Hugoniot and Riemann-invariant relations it must satisfy."""

import itertools
import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from blastfsi.core.errors import SceneError
from blastfsi.plugins.iga_fluid.exact import GasState, RiemannSolution, VacuumError, riemann_star

GAMMA = 1.4  # Toro's tests are for γ = 1.4 (Toro 3rd ed., §4.3.3)

# Toro, "Riemann Solvers and Numerical Methods for Fluid Dynamics", 3rd ed. (2009):
# initial data from Table 4.1, exact star pressure p* and velocity u* from Table 4.2, printed
# to the digits below (we compare to half a unit in the last printed digit).
TORO_TESTS = [
    # (left (ρ, u, p), right (ρ, u, p), p* Table 4.2, u* Table 4.2, abs tol p*, abs tol u*)
    ((1.0, 0.0, 1.0), (0.125, 0.0, 0.1), 0.30313, 0.92745, 5e-6, 5e-6),
    ((1.0, -2.0, 0.4), (1.0, 2.0, 0.4), 0.00189, 0.00000, 5e-6, 5e-6),
    ((1.0, 0.0, 1000.0), (1.0, 0.0, 0.01), 460.894, 19.5975, 5e-4, 5e-5),
    ((1.0, 0.0, 0.01), (1.0, 0.0, 100.0), 46.0950, -6.19633, 5e-5, 5e-6),
    ((5.99924, 19.5975, 460.894), (5.99242, -6.19633, 46.0950), 1691.64, 8.68975, 5e-3, 5e-6),
]


@pytest.mark.parametrize("left, right, p_ref, u_ref, tol_p, tol_u", TORO_TESTS[:4],
                         ids=[f"toro{i + 1}" for i in range(4)])
def test_star_state_matches_toro_table_4_2(left, right, p_ref, u_ref, tol_p, tol_u):
    star = riemann_star(GasState(*left), GasState(*right), GAMMA)
    assert abs(star.p - p_ref) <= tol_p, (star.p, p_ref)
    assert abs(star.u - u_ref) <= tol_u, (star.u, u_ref)


def test_star_state_of_toro_test_5_within_the_rounding_of_its_data():
    """Test 5's data are tests 3 and 4's star states printed to 6 digits; p* is sensitive to
    that rounding (strong shocks: δp* ≈ ρW δu), so Table 4.2's p* must lie in the range of our
    p* over the corners of the box of ± half a unit in each printed input digit (widened by half
    a unit of the table's last digit)."""
    left, right, p_ref, u_ref, tol_p, tol_u = TORO_TESTS[4]
    half = (0.5e-5, 0.5e-4, 0.5e-3, 0.5e-5, 0.5e-5, 0.5e-4)  # half units of Table 4.1's digits
    base = left + right
    corners = []
    for signs in itertools.product((-1.0, 1.0), repeat=6):
        v = [b + s * h for b, s, h in zip(base, signs, half)]
        star = riemann_star(GasState(*v[:3]), GasState(*v[3:]), GAMMA)
        corners.append((star.p, star.u))
    corners = np.array(corners)
    lo, hi = corners.min(axis=0), corners.max(axis=0)
    assert lo[0] - tol_p <= p_ref <= hi[0] + tol_p, (lo[0], hi[0], p_ref)
    assert lo[1] - tol_u <= u_ref <= hi[1] + tol_u, (lo[1], hi[1], u_ref)
    # the box is narrow: the rounding explains at most ~1e-5 relative in p*
    assert hi[0] - lo[0] < 1e-5 * p_ref


def test_star_densities_of_sod():
    # Toro Table 4.2, test 1: ρ*L = 0.42632, ρ*R = 0.26557 (5 printed digits)
    star = riemann_star(GasState(1.0, 0.0, 1.0), GasState(0.125, 0.0, 0.1), GAMMA)
    assert abs(star.rho_left - 0.42632) <= 5e-6
    assert abs(star.rho_right - 0.26557) <= 5e-6
    assert (star.left_wave, star.right_wave) == ("rarefaction", "shock")


def test_vacuum_generating_data_raise_a_clear_error():
    # u_R − u_L = 8 exceeds 2(c_L + c_R)/(γ − 1) = 2·2·sqrt(1.4·0.4)/0.4 ≈ 7.48 (Toro Eq. 4.40)
    with pytest.raises(VacuumError, match="vacuum") as info:
        riemann_star(GasState(1.0, -4.0, 0.4), GasState(1.0, 4.0, 0.4), GAMMA)
    assert isinstance(info.value, SceneError)
    # just below the critical jump the solver still answers, with a tiny positive p*
    c = math.sqrt(GAMMA * 0.4)
    du = 0.999 * 2 * 2 * c / (GAMMA - 1)
    star = riemann_star(GasState(1.0, -du / 2, 0.4), GasState(1.0, du / 2, 0.4), GAMMA)
    assert 0 < star.p < 1e-6


@pytest.mark.parametrize("bad, path", [
    (dict(left=GasState(-1.0, 0.0, 1.0)), "riemann.left.rho"),
    (dict(right=GasState(1.0, 0.0, 0.0)), "riemann.right.p"),
    (dict(gamma=1.0), "riemann.gamma"),
])
def test_bad_input_names_the_field(bad, path):
    args = dict(left=GasState(1.0, 0.0, 1.0), right=GasState(0.125, 0.0, 0.1), gamma=GAMMA)
    args.update(bad)
    with pytest.raises(SceneError) as info:
        riemann_star(**args)
    assert info.value.path == path


def _conserved(rho, u, p):
    return np.array([rho, rho * u, p / (GAMMA - 1) + 0.5 * rho * u * u])


def _flux(rho, u, p):
    e = p / (GAMMA - 1) + 0.5 * rho * u * u
    return np.array([rho * u, rho * u * u + p, u * (e + p)])


@settings(max_examples=60, deadline=None)
@given(rl=st.floats(0.1, 10), ul=st.floats(-3, 3), pl=st.floats(0.05, 100),
       rr=st.floats(0.1, 10), ur=st.floats(-3, 3), pr=st.floats(0.05, 100))
# near vacuum (p* ≈ 1.5e-9): Newton's relative Δp could not reach 1e-14 (found by hypothesis)
@example(rl=5.0, ul=-1.125, pl=0.0625, rr=5.0, ur=0.05, pr=0.0546875)
def test_solution_satisfies_the_integral_conservation_law(rl, ul, pl, rr, ur, pr):
    """∫ U(x, 1) dx over [−L, L] = ∫ U(x, 0) dx − [F(U_R) − F(U_L)] for waves inside the box.

    The integral form of the conservation law (an identity the sampler does not use): it checks
    every shock speed (Rankine–Hugoniot) and every fan profile at once.
    """
    left, right = GasState(rl, ul, pl), GasState(rr, ur, pr)
    try:
        sol = RiemannSolution.solve(left, right, GAMMA)
    except VacuumError:
        return
    speeds = sol.wave_speeds()
    half = 1.2 * max(abs(speeds["left_outer"]), abs(speeds["right_outer"])) + 1.0
    n = 400_000
    x = (np.arange(n) + 0.5) / n * 2 * half - half
    rho, u, p = sol(x, 1.0)
    integral = _conserved(rho, u, p).sum(axis=1) * (2 * half / n)
    initial = half * (_conserved(rl, ul, pl) + _conserved(rr, ur, pr))
    expected = initial - (_flux(rr, ur, pr) - _flux(rl, ul, pl))
    # midpoint rule: each of the ≤ 3 discontinuities costs at most one sample width times its
    # jump (≤ 2 max|U|); the fans' smooth part is O(dx²): bound 8·dx·max|U| per component
    dx = 2 * half / n
    bound = 8.0 * dx * np.max(np.abs(_conserved(rho, u, p)), axis=1)
    assert np.all(np.abs(integral - expected) <= bound + 1e-12), (integral, expected, bound)


@settings(max_examples=60, deadline=None)
@given(rho=st.floats(0.1, 10), u=st.floats(-3, 3), p=st.floats(0.05, 100))
def test_equal_states_give_no_waves(rho, u, p):
    s = GasState(rho, u, p)
    star = riemann_star(s, s, GAMMA)
    assert star.p == pytest.approx(p, rel=1e-12)
    assert star.u == pytest.approx(u, rel=1e-12, abs=1e-12)


def test_sampled_profile_of_sod_at_known_points():
    sol = RiemannSolution.solve(GasState(1.0, 0.0, 1.0), GasState(0.125, 0.0, 0.1), GAMMA)
    sp = sol.wave_speeds()
    # rarefaction head travels at −c_L = −sqrt(1.4) (Toro Eq. 4.55)
    assert sp["left_outer"] == pytest.approx(-math.sqrt(1.4), rel=1e-14)
    # shock speed from mass conservation across it: S = (ρ*R u*) / (ρ*R − ρ_R)
    st_ = sol.star
    assert sp["right_outer"] == pytest.approx(st_.rho_right * st_.u / (st_.rho_right - 0.125),
                                              rel=1e-12)
    rho, u, p = sol.sample(np.array([-2.0, 0.5 * (sp["left_inner"] + st_.u), 1.0, 2.0]))
    np.testing.assert_allclose(rho, [1.0, st_.rho_left, st_.rho_right, 0.125], rtol=1e-14)
    np.testing.assert_allclose(p[1:3], [st_.p, st_.p], rtol=1e-14)
    # inside the fan the left Riemann invariant u + 2c/(γ − 1) equals its value in the left state
    s_fan = np.linspace(sp["left_outer"], sp["left_inner"], 7)[1:-1]
    rho, u, p = sol.sample(s_fan)
    c = np.sqrt(GAMMA * p / rho)
    np.testing.assert_allclose(u + 2 * c / (GAMMA - 1), 2 * math.sqrt(1.4) / 0.4, rtol=1e-13)
    # and the fan is isentropic: p/ρ^γ = p_L/ρ_L^γ = 1
    np.testing.assert_allclose(p / rho**GAMMA, 1.0, rtol=1e-13)
    # the fan is the characteristic u − c = s
    np.testing.assert_allclose(u - c, s_fan, rtol=1e-13, atol=1e-13)
