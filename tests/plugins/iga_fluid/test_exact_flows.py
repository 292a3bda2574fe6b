"""Isentropic vortex, radial reference solver and shock reflection (plugins/iga_fluid/exact.py),
each checked against something it does not compute itself."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from blastfsi.core.errors import SceneError
from blastfsi.plugins.iga_fluid.exact import (
    GasState,
    IsentropicVortex,
    RiemannSolution,
    normal_shock_state,
    reflected_shock,
    solve_radial,
    step_initial_state,
    toro_cylindrical_explosion,
)

GAMMA = 1.4  # air


# ---------------------------------------------------------------------------------- vortex

def _euler_residual(vortex, h):
    """max |U_t + F_x + G_y| of the vortex by central differences of step h in x, y and t."""
    g = vortex.gamma
    xs = np.linspace(-3.0, 3.0, 41)
    pts = np.stack(np.meshgrid(xs, xs, indexing="ij"), axis=-1).reshape(-1, 2)

    def cons_flux(points, t):
        s = vortex.state(points, t)
        rho, (u, v), p = s["rho"], np.moveaxis(s["u"], -1, 0), s["p"]
        e = p / (g - 1) + 0.5 * rho * (u * u + v * v)
        cons = np.array([rho, rho * u, rho * v, e])
        fx = np.array([rho * u, rho * u * u + p, rho * u * v, u * (e + p)])
        fy = np.array([rho * v, rho * u * v, rho * v * v + p, v * (e + p)])
        return cons, fx, fy

    dx, dy = np.array([h, 0.0]), np.array([0.0, h])
    u_t = (cons_flux(pts, h)[0] - cons_flux(pts, -h)[0]) / (2 * h)
    f_x = (cons_flux(pts + dx, 0.0)[1] - cons_flux(pts - dx, 0.0)[1]) / (2 * h)
    g_y = (cons_flux(pts + dy, 0.0)[2] - cons_flux(pts - dy, 0.0)[2]) / (2 * h)
    return float(np.max(np.abs(u_t + f_x + g_y)))


@pytest.mark.parametrize("velocity", [(1.0, 1.0), (0.0, 0.0), (-0.5, 2.0)])
def test_vortex_satisfies_the_euler_equations(velocity):
    """The finite-difference residual of the conservation laws shrinks as h² (it is truncation
    error only): a wrong amplitude, sign or exponent leaves an O(1) residual that does not."""
    vortex = IsentropicVortex(velocity=velocity, strength=5.0)
    r1 = _euler_residual(vortex, 1e-2)
    r2 = _euler_residual(vortex, 5e-3)
    # O(h²) truncation: ~h²(1 + |V|)³·(third derivatives ~ 0.1); measured 7e-5 (V = 0) to
    # 1.3e-3 (V = (−0.5, 2)) at h = 1e-2
    assert r1 < 5e-4 * (1 + np.hypot(*velocity)) ** 2, r1
    assert 3.5 < r1 / r2 < 4.5, (r1, r2)  # second-order central differences: ratio 4


def test_vortex_is_isentropic_and_tends_to_the_free_stream():
    vortex = IsentropicVortex(velocity=(1.0, 1.0), strength=5.0, rho_inf=1.2, p_inf=1e5,
                              gas_constant=287.0)
    pts = np.random.default_rng(0).uniform(-5, 5, size=(200, 2))
    s = vortex.state(pts, 0.3)
    np.testing.assert_allclose(s["p"] / s["rho"] ** GAMMA, 1e5 / 1.2**GAMMA, rtol=1e-12)
    np.testing.assert_allclose(s["T"], s["p"] / (287.0 * s["rho"]), rtol=1e-14)
    far = vortex.state(np.array([[40.0, -40.0]]), 0.0)
    assert far["rho"][0] == pytest.approx(1.2, rel=1e-12)
    np.testing.assert_allclose(far["u"][0], [1.0, 1.0], rtol=1e-12)
    # centre temperature of Shu's vortex: T/T∞ = 1 − (γ−1)β²e/(8γπ²) (β = 5)
    c = vortex.state(np.array([[0.0, 0.0]]), 0.0)
    t_inf = 1e5 / (1.2 * 287.0)
    assert c["T"][0] / t_inf == pytest.approx(1 - 0.4 * 25 * math.e / (8 * 1.4 * math.pi**2),
                                              rel=1e-14)


def test_vortex_translates_and_wraps_periodically():
    vortex = IsentropicVortex(center=(5.0, 5.0), velocity=(1.0, 0.5), period=(10.0, 10.0))
    pts = np.random.default_rng(1).uniform(0, 10, size=(100, 2))
    # after one period in x (t = 10) and in y (t = 20) the field returns: t = 20 is both
    np.testing.assert_allclose(vortex.primitive(pts, 20.0), vortex.primitive(pts, 0.0),
                               rtol=1e-12, atol=1e-12)


def test_vortex_rejects_a_too_strong_core():
    # (γ−1)β²e/(8γπ²) ≥ 1 needs β ≥ sqrt(8·1.4·π²/(0.4·e)) ≈ 10.1
    with pytest.raises(SceneError, match="strength"):
        IsentropicVortex(strength=11.0)


# ------------------------------------------------------------------------- radial reference

SOD_L, SOD_R = GasState(1.0, 0.0, 1.0), GasState(0.125, 0.0, 0.1)  # Sod (Toro Table 4.1, test 1)


def _l1_vs_exact(n):
    init = step_initial_state(0.5, SOD_L, SOD_R)
    run = solve_radial(n, 1.0, 0.2, init, geometry=0)
    ref, _, _ = RiemannSolution.solve(SOD_L, SOD_R, GAMMA).cell_averages(run.edges, 0.2, 0.5)
    return float(np.mean(np.abs(run.rho - ref)))


def test_planar_mode_reproduces_the_exact_riemann_solution():
    """With the geometric source off (geometry = 0) the scheme solves Sod; its L¹ density error
    against the exact solution falls at the rate of a second-order shock-capturing scheme on a
    solution with a shock and a contact (between 2/3 and 1)."""
    e = [_l1_vs_exact(n) for n in (200, 400, 800)]
    rates = np.log2(np.array(e[:-1]) / np.array(e[1:]))
    # MUSCL–HLLC on Sod at 800 cells: ~7e-4 (Toro ch. 14 reports errors of this order); a
    # first-order scheme gives ~3e-3 there, so 1.2e-3 separates the two
    assert e[-1] < 1.2e-3, e
    assert np.all((rates > 0.6) & (rates < 1.3)), rates


def test_radial_solver_keeps_a_gas_at_rest():
    """Uniform gas at rest in cylindrical geometry: the pressure source balances the area
    change exactly, so nothing moves (a wrong source term drives a radial flow)."""
    init = step_initial_state(0.3, GasState(1.0, 0.0, 1.0), GasState(1.0, 0.0, 1.0))
    run = solve_radial(100, 1.0, 0.2, init, geometry=1)
    assert np.max(np.abs(run.u)) < 1e-12
    np.testing.assert_allclose(run.p, 1.0, rtol=1e-12)


def test_radial_solver_conserves_mass_and_energy():
    """∫ρ r dr and ∫E r dr are conserved while the waves stay inside (t = 0.25 of Toro's
    explosion; the shock is near r = 0.8 < r_max = 1.5)."""
    run = toro_cylindrical_explosion(750)
    vol = run.volumes()
    r0 = 0.4  # inner radius (Toro, 3rd ed., ch. 17); exact initial integrals of the two states
    mass0 = 1.0 * r0**2 / 2 + 0.125 * (1.5**2 - r0**2) / 2
    energy0 = (1.0 / 0.4) * r0**2 / 2 + (0.1 / 0.4) * (1.5**2 - r0**2) / 2
    mass = np.sum(run.rho * vol)
    energy = np.sum((run.p / 0.4 + 0.5 * run.rho * run.u**2) * vol)
    assert mass == pytest.approx(mass0, rel=1e-12)
    assert energy == pytest.approx(energy0, rel=1e-12)


def test_radial_reference_converges_under_its_own_refinement():
    """Successive differences (fine restricted to coarse by volume averaging) fall at a rate
    between 2/3 and 1 (a shock and a contact, second-order scheme)."""
    runs = [toro_cylindrical_explosion(n) for n in (375, 750, 1500)]
    diffs = []
    for coarse, fine in zip(runs[:-1], runs[1:]):
        v = fine.volumes()
        restricted = (fine.rho * v).reshape(-1, 2).sum(axis=1) / v.reshape(-1, 2).sum(axis=1)
        diffs.append(float(np.mean(np.abs(restricted - coarse.rho))))
    rate = math.log2(diffs[0] / diffs[1])
    assert 0.6 < rate < 1.3, (diffs, rate)
    assert diffs[1] < 5e-4, diffs  # measured 3.39e-4 (docs/verification/fluid.md §1)


def test_cylindrical_explosion_is_weaker_than_the_planar_one():
    """The shock of the cylindrical explosion runs behind the planar Sod shock (area growth
    weakens it; Toro 3rd ed. ch. 17), and the gas near the centre is untouched while the rarefaction
    head (speed c = sqrt(1.4)) has not reached it: 0.4 − 0.25·sqrt(1.4) = 0.104 > 0."""
    run = toro_cylindrical_explosion(1500)
    shock_r = run.r[np.argmax(np.abs(np.diff(run.p))) + 1]
    planar = RiemannSolution.solve(GasState(1, 0, 1), GasState(0.125, 0, 0.1), GAMMA)
    planar_shock = 0.4 + 0.25 * planar.wave_speeds()["right_outer"]
    # a shock outruns sound in the gas ahead: r > 0.4 + 0.25·c_R, c_R = sqrt(1.4·0.1/0.125)
    acoustic = 0.4 + 0.25 * math.sqrt(1.4 * 0.1 / 0.125)
    # the 0.01 margin is 7 cells of this run (Δr = 1.5/1500): the measured gap is 0.024
    assert acoustic < shock_r < planar_shock - 0.01, (acoustic, shock_r, planar_shock)
    inner = run.r < 0.09
    np.testing.assert_allclose(run.rho[inner], 1.0, rtol=1e-10)


def test_radial_solution_evaluates_at_2d_points():
    run = toro_cylindrical_explosion(375)
    pts = np.array([[0.3, 0.4], [0.0, 0.7], [-0.6, 0.0]])
    f = run.at(pts)
    r = np.hypot(pts[:, 0], pts[:, 1])
    np.testing.assert_allclose(f["rho"], np.interp(r, run.r, run.rho))
    np.testing.assert_allclose(np.hypot(*f["u"].T), np.abs(f["ur"]), rtol=1e-14)
    with pytest.raises(SceneError, match="beyond"):
        run.at(np.array([[2.0, 0.0]]))


# ------------------------------------------------------------------------- shock reflection

@settings(max_examples=50, deadline=None)
@given(mach=st.floats(1.01, 20.0), gamma=st.sampled_from([1.2, 1.4, 5.0 / 3.0]))
def test_reflected_shock_pressure_two_routes_one_answer(mach, gamma):
    """Route 1: the Rankine–Hugoniot reflected-Mach relation. Route 2: the exact Riemann
    problem between gas 2 and its mirror image (the rigid wall), whose star state is gas 5."""
    refl = reflected_shock(mach, gamma=gamma)
    s2 = refl.incident.state2
    mirror = GasState(s2.rho, -s2.u, s2.p)
    sol = RiemannSolution.solve(s2, mirror, gamma)
    assert sol.star.u == pytest.approx(0.0, abs=1e-12 * s2.u)
    assert sol.star.p == pytest.approx(refl.state5.p, rel=1e-10)
    assert sol.star.rho_left == pytest.approx(refl.state5.rho, rel=1e-10)
    # the Riemann problem's left shock is the reflected shock, moving away from the wall
    assert -sol.wave_speeds()["left_outer"] == pytest.approx(refl.speed, rel=1e-10)
    # third route: closed form p5/p2 = ((3γ−1)p21 − (γ−1)) / ((γ−1)p21 + γ + 1)
    p21 = s2.p / refl.incident.state1.p
    closed = ((3 * gamma - 1) * p21 - (gamma - 1)) / ((gamma - 1) * p21 + gamma + 1)
    assert refl.p5_over_p2 == pytest.approx(closed, rel=1e-10)


def test_normal_shock_satisfies_rankine_hugoniot():
    """Mass, momentum and energy fluxes in the shock frame agree on both sides (M = 2.5)."""
    sh = normal_shock_state(2.5, rho1=1.2, p1=1e5, gamma=GAMMA)
    w = sh.speed

    def fluxes(s):
        v = s.u - w  # velocity relative to the shock
        h = GAMMA / (GAMMA - 1) * s.p / s.rho
        return np.array([s.rho * v, s.rho * v * v + s.p, h + 0.5 * v * v])

    np.testing.assert_allclose(fluxes(sh.state1), fluxes(sh.state2), rtol=1e-12)
    # strong-shock limit of the reflection: p5/p2 → (3γ−1)/(γ−1) = 8 for γ = 1.4
    assert reflected_shock(1e4).p5_over_p2 == pytest.approx(8.0, rel=1e-6)
    # the incident shock is a Riemann problem's lone right shock: gas 2 driving gas 1
    sol = RiemannSolution.solve(sh.state2, sh.state1, GAMMA)
    assert sol.star.p == pytest.approx(sh.state2.p, rel=1e-12)
    assert sol.star.u == pytest.approx(sh.state2.u, rel=1e-12)
    assert sol.wave_speeds()["right_outer"] == pytest.approx(w, rel=1e-12)


def test_shock_relations_reject_subsonic_mach():
    with pytest.raises(SceneError, match="Mach"):
        reflected_shock(0.9)
