"""The floor the limiter holds a coupling's source points to (plugins/iga_fluid/
limiter_sources.py): none in the passes, the lower bounds only at the accepted step, the state
left to the check where a source point is not finite; conservative where it acts."""

import sys
from pathlib import Path

import numpy as np
import pytest

from blastfsi.core.errors import InstabilityError
from blastfsi.core.integrator import GeneralizedAlpha
from blastfsi.core.simulation import Simulation, build_background
from blastfsi.core.system import UncoupledSystem
from blastfsi.plugins.iga_fluid.config import (
    Boundaries,
    GasState,
    IGAFluidConfig,
    Region,
    Stabilization,
)

sys.path.insert(0, str(Path(__file__).resolve().parents[3] / "benchmarks"))
import fluid_problems as fp  # noqa: E402

LEVELS = GeneralizedAlpha().levels   # the scene defaults (ρ∞ = 0.5, 3 passes)
SLIP = Boundaries(left="slip", right="slip", bottom="slip", top="slip")


def _blast_box():
    """A 1e5:1 disc in a 12² slip box (test_limiter.py's closed-box blast: nothing crosses its
    sides), p = 2, the limiter on."""
    cfg = IGAFluidConfig(lower=(0.0, 0.0), upper=(1.0, 1.0), elements=(12, 12), degree=2,
                         gas=fp.GAS, ambient=GasState(p=1e-5, T=1e-5), boundaries=SLIP,
                         regions=(Region(shape="disc", center=(0.4, 0.45), radius=0.25, p=1.0,
                                         T=1.0),),
                         stabilization=Stabilization(limiter=True))
    return build_background("iga_fluid", cfg, LEVELS)


def _rho_e(u):
    return u[:, 3] - 0.5 * (u[:, 1] ** 2 + u[:, 2] ** 2) / u[:, 0]


def test_source_points_are_held_to_a_floor_at_the_accepted_step_only():
    """Every control point marked a source point: the passes leave every point unlimited, and
    at the accepted steps those whose ρ or ρe fell below κ × their start's are moved towards
    their low-order state's ρ and ρe (at their own velocity) just enough to hold κ × those; the
    state then keeps the lower bounds of every point (κ × the neighbours' smallest, of U^n and
    of the low-order update). The blast, which the unlimited passes take below those bounds,
    runs 8 CFL steps with every accepted state positive (measured: left unlimited at the
    accepted step too, it stops at step 1, p < 0); the floor acts (measured: in step 1, 162
    points changed, the restoration's included) and keeps the quadrature totals ∫U(Y_h) of
    mass, momentum and energy the step gave (1e-12 of the mass and energy, the restoration's
    tolerance; measured 3.0e-14): it moves them between points only."""
    f = _blast_box()
    f.mark_source_points(np.ones(f.n_ctrl, dtype=bool))
    lim = f._lim
    system = UncoupledSystem(LEVELS, background=f)
    integ = GeneralizedAlpha(rho_inf=0.5, passes=3)
    changed_in_pass, floored, worst = [0], [], []
    limit, floor = f._limit_iterate, f._floor_sources

    def in_pass(dt):
        before = f.block.q[0].copy()
        limit(dt)
        changed_in_pass[0] += int(np.any(before != f.block.q[0]))

    def at_accept(dt):
        before = f.block.q[0].copy()
        start = f._quadrature_totals(before).copy()
        floor(dt)
        moved = np.any(before != f.block.q[0], axis=1)
        if not moved.any():
            return
        floored.append(int(moved.sum()))
        end = f._quadrature_totals(f.block.q[0])
        scale = np.abs(start[[0, 0, 0, 3]])    # the momenta against the mass (× 1 m/s)
        worst.append(np.max(np.abs(end - start) / scale))
        u = np.empty_like(lim["u_high"])
        f._conservative_into(f.block.q[0], u)
        lower = lim["bounds"][:, :2]                     # U^n's and the low-order update's
        assert np.all(u[:, 0] >= lower[:, 0] * (1 - 1e-12))
        assert np.all(_rho_e(u) >= lower[:, 1] * (1 - 1e-12))

    f._limit_iterate, f._floor_sources = in_pass, at_accept
    t = 0.0
    for n in range(8):
        dt = f.stable_dt().dt
        integ.step(system, t, dt)
        t += dt
        f.check(n + 1, t, dt)            # every accepted state admissible
    assert changed_in_pass[0] == 0
    assert floored and np.max(worst) < 1e-12


def test_a_non_finite_source_point_is_left_to_the_check():
    """Two source points below their floor at the accepted step, one of them non-finite (an
    explicit drag past its step limit): the finite one is lifted to its floor, the other is
    left as it is (not replaced by the low-order state), and the check stops the run there,
    naming it a source point."""
    f = _blast_box()
    marked = np.zeros(f.n_ctrl, dtype=bool)
    marked[[40, 41]] = True                # two neighbours in the ambient gas, near x = 1
    f.mark_source_points(marked)
    f.block.q[0][41, 0] *= 1e-12           # p, so ρ and ρe, far below κ × the neighbours'
    f.block.q[0][40, 0] = np.nan
    before = f.block.q[0].copy()
    f.accept_step(1e-3, 1e-3)              # Courant ≈ 0.02
    # lifted to κ × its low-order state's (measured ×1e11, back to 0.1 of the ambient p); without
    # the floor it would stay at 1e-12 of it
    assert f.block.q[0][41, 0] > 1e3 * before[41, 0]
    assert np.isnan(f.block.q[0][40, 0])
    with pytest.raises(InstabilityError, match="control point 40 .*a coupling's source acts on"):
        f.check(1, 1e-3, 1e-3)


@pytest.mark.slow
def test_the_tight_wall_under_penalty_runs_past_the_step_it_stopped_at():
    """benchmarks/free_piston.py's tight wall under penalty at level 1 (SUPG and capturing off
    in the plate): the fluid's own update drains control point 566 inside the plate, and the
    run stopped at step 54 with p < 0 there (session 6). Now it runs 60 steps with every accepted
    state positive, and wherever the floor acts it keeps the fluid's quadrature totals of mass
    and energy as the step left them, to 1e-12 (the restoration's tolerance). When this test was
    written the floor acted at step 54 (p −767.6 → 19739 Pa at that point); on session 10's tree
    (5f946d8) the update no longer drains the point and the floor acts in none of the 60 steps,
    so the floor's own work is checked by the fast tests above."""
    import free_piston

    scene = free_piston.scene(free_piston.CASES["wall"], "penalty", 1, 0.1, "face",
                              {"supg_in_bodies": "none", "capturing_in_bodies": "none"})
    sim = Simulation(scene, write=False)
    fluid = sim.background
    floor, acted = fluid._floor_sources, []

    def recorded(dt):
        before = fluid.block.q[0].copy()
        start = fluid._quadrature_totals(before).copy()
        floor(dt)
        if np.any(before != fluid.block.q[0]):
            end = fluid._quadrature_totals(fluid.block.q[0])
            acted.append((sim.step_index + 1, before[566, 0], fluid.block.q[0][566, 0],
                          np.max(np.abs(end - start)[[0, 3]] / np.abs(start[[0, 3]]))))

    fluid._floor_sources = recorded
    while sim.step_index < 60:
        sim.advance()                # check() after every step: positive
    assert np.all(fluid.block.q[0][:, 0] > 0.0)
    assert all(a[2] > 0.0 and a[3] < 1e-12 for a in acted)


def test_an_exempt_point_the_limiting_floods_is_limited_by_its_own_part():
    """``drained`` flags a limited state whose ρ fell below, or rose above, what the unlimited
    state and the bounds allow (the free piston at level 2: a front-face source point from ρ
    0.0024 to 9.7 kg/m³ at T = 0.37 K in one limiting, docs/verification/free_piston.md §10);
    a state the limiting moved inside both is not flagged."""
    from blastfsi.plugins.iga_fluid import limiter_sources as LF

    def state(rho, u, rho_e):
        return [rho, rho * u, 0.0, rho_e + 0.5 * rho * u * u]

    # the point's unlimited state and bounds (ρ_min, ρe_min, ρ_max, E_max): the step's numbers
    high = np.array([state(0.0024, 170.0, 312.0)] * 3)
    bounds = np.array([[2e-4, 30.0, 0.07, 3e4]] * 3)
    limited = np.array([state(9.668, 170.0, 2547.0),     # flooded (measured)
                        state(1e-5, 170.0, 312.0),       # drained
                        state(0.03, 170.0, 400.0)])      # moved, inside
    assert LF.drained(high, limited, bounds).tolist() == [True, True, False]
