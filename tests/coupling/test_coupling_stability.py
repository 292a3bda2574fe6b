"""Stability at the extremes: the penalty's stiff drag, β over six decades, gas at rest."""

import numpy as np
import pytest

from blastfsi.core.errors import InstabilityError
from blastfsi.core.simulation import Simulation
from blastfsi.tools.scenes import plate_scene

COUPLINGS = [{"type": "strong"}, {"type": "strong", "subtract_fluid": False},
             {"type": "penalty"}, {"type": "damaged_penalty"}]
DUCTILE = {"type": "ductile", "eps_th": 0.18, "eps_cr": 0.2}  # SCENES.md §2 values
J2_STEEL = {"type": "j2", "density": 7850.0, "youngs_modulus": 200e9, "poisson_ratio": 0.3,
            "yield_stress": 400e6, "hardening_modulus": 1e9}  # SCENES.md §2 values


@pytest.mark.parametrize("dt", [5e-8, 1e-8])
def test_explicit_drag_diverges_semi_implicit_does_not(dt):
    # METHOD.md "Stability trap": steel (E = 200 GPa) in air, h = 1 mm, β = 1, 3 passes: the
    # explicit drag diverges at Δt = 50 ns and 10 ns (Δt C_pen/ρ_f = 417 and 17, limit ≈ 1.9).
    moving = dict(velocity=(5.0, 0.0), dt=dt, end=40 * dt)
    explicit = Simulation(plate_scene({"type": "penalty", "implicit_drag": False}, **moving),
                          write=False)
    # the fluid's limiter is on ("auto") and leaves the drag's points to it: it does not hide
    # the divergence (limiting them, the plate reached 263 m/s on a positive, wrong gas)
    assert explicit.background._lim is not None
    with pytest.raises(InstabilityError) as info:
        explicit.run()
    # The error names the limit: h √(1.9 ρ_f/(β E)) = 1e-3 √(1.9·1.225/2e11) = 3.41e-9 s
    # (with the density of the last good state, which the growing mode has already moved ~1%).
    assert info.value.stable_dt == pytest.approx(1e-3 * np.sqrt(1.9 * RHO_AIR / 2e11), rel=0.01)
    assert "implicit_drag" in str(info.value) and "needs dt <=" in str(info.value)

    sim = Simulation(plate_scene({"type": "penalty"}, **moving), write=False).run()
    v = sim.solids["plate"].block.q[1]
    air = sim.background.block.q[0][:, 1:3]
    # Bounded: the explicit run reaches ~380 m/s in one step; here the plate keeps its 5 m/s
    # launch speed (to 1%) and the air stays within the overshoot of a C¹ quadratic spline
    # fitted to the velocity jump at the plate's edge (measured 5%; bound 20%).
    assert np.abs(v).max() < 5.05 and np.abs(air).max() < 6.0


RHO_AIR = 101325.0 / (287.05 * 288.15)  # ambient density p0/(R T0) of SCENES.md, 1.225 kg/m³
SLOW = pytest.mark.slow
BETAS = [1e-3, pytest.param(1e-1, marks=SLOW), 1.0, pytest.param(1e1, marks=SLOW),
         pytest.param(1e2, marks=SLOW), 1e3]


@pytest.mark.parametrize("beta", BETAS)
def test_beta_sweep_semi_implicit_runs_stably(beta):
    # The condensed semi-implicit drag has no step limit of its own: at Δt = 50 ns (the solid's
    # own limit is 68 ns) β = 1e-3…1e3 spans Δt C_pen/ρ_s = β (c_E Δt/h)² = 6e-5…64.
    sim = Simulation(plate_scene({"type": "penalty", "beta": beta}, velocity=(5.0, 0.0),
                                 dt=5e-8, end=1e-6), write=False)
    assert all("penalty" not in lim.reason for lim in sim.system.stable_dt())
    sim.run()
    v = sim.solids["plate"].block.q[1]
    assert np.all(np.isfinite(v)) and np.abs(v).max() < 5.05  # never faster than launched


@pytest.mark.parametrize("beta", BETAS)
def test_beta_sweep_explicit_runs_or_stops_naming_the_limit(beta):
    # Explicit limit (coupling/penalty.py, notes §f): h √(1.9 ρ_f/(β E)), ρ_f = 1.225 kg/m³.
    dt = 2e-8
    limit = 1e-3 * np.sqrt(1.9 * RHO_AIR / (beta * 200e9))
    scene = plate_scene({"type": "penalty", "beta": beta, "implicit_drag": False},
                        velocity=(5.0, 0.0), dt=dt, end=1e-6)
    sim = Simulation(scene, write=False)
    drag = [lim for lim in sim.system.stable_dt() if "explicit penalty drag" in lim.reason]
    assert drag[0].dt == pytest.approx(limit, rel=1e-6)
    if dt <= limit:
        sim.run()
        assert np.abs(sim.solids["plate"].block.q[1]).max() < 5.05
        return
    with pytest.raises(InstabilityError) as err:
        sim.run()
    # The error's limit uses the fluid density of the last good state, which the growing mode
    # has already moved by the time a check fails (measured: 7 % after 8 steps at β = 0.1).
    assert err.value.stable_dt == pytest.approx(limit, rel=0.1)
    assert f"needs dt <= {err.value.stable_dt:.3g} s" in str(err.value)


@pytest.mark.parametrize("coupling", COUPLINGS, ids=lambda c: "-".join(map(str, c.values())))
def test_quiescent_gas_with_solid_at_rest_stays_at_rest(coupling):
    damaged = coupling["type"] == "damaged_penalty"
    sim = Simulation(plate_scene(coupling, dt=5e-8, end=50 * 5e-8,
                                 damage=DUCTILE if damaged else None,
                                 material=J2_STEEL if damaged else None), write=False).run()
    c = np.sqrt(1.4 * 287.05 * 288.15)  # ambient sound speed, 340.3 m/s
    air = sim.background.block.q[0][:, 1:3]
    solid = sim.solids["plate"].block.q[1]
    assert np.abs(air).max() < 1e-8 * c
    assert np.abs(solid).max() < 1e-8 * c
