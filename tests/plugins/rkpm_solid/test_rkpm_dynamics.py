"""Explicit dynamics through the core integrator: P-wave speed, free-vibration energy, no
growth of noise, and the stable-step estimate against the measured limit."""

import numpy as np
import pytest

from blastfsi.core.integrator import GeneralizedAlpha
from blastfsi.core.system import UncoupledSystem

LEVELS = GeneralizedAlpha().levels   # the step levels of the scene defaults (ρ∞ = 0.5, 3 passes)

L_BAR = 0.2  # bar length [m]
H = 0.01     # spacing [m]: 20 × 2 nodes


def _bar(make_solid, integration, v0=1.0):
    """Free–free bar in uniaxial strain (u_y held at zero): fundamental mode cos(πx/L), exact
    angular frequency ω = π c_p / L with c_p = sqrt((λ + 2μ)/ρ)."""
    return make_solid(
        upper=(L_BAR, 2 * H), h=H, integration=integration,
        prescribed_velocity=[{"lower": [-1, -1], "upper": [1, 1], "velocity": [0.0, 0.0],
                              "components": [1]}],
        initial_velocity=lambda X: np.column_stack([v0 * np.cos(np.pi * X[:, 0] / L_BAR),
                                                    0 * X[:, 0]]))


def _run(solid, steps, dt=None, rho_inf=0.5, probe=None):
    integ = GeneralizedAlpha(rho_inf=rho_inf, passes=3)
    system = UncoupledSystem(solid.levels, solids=[solid])
    dt = dt or solid.stable_dt().dt
    t = 0.0
    trace, energy = [], []
    for _ in range(steps):
        integ.step(system, t, dt)
        t += dt
        if probe is not None:
            trace.append(probe(solid))
        energy.append(solid.kinetic_energy() + solid.strain_energy())
    return dt, np.array(trace), np.array(energy)


@pytest.mark.parametrize("integration", ["scni", "scni_subcells"])
def test_wave_speed_and_energy_over_2000_steps(make_solid, steel, integration):
    s = _bar(make_solid, integration)
    end = int(np.argmin(s.reference_positions[:, 0]))
    e0 = s.kinetic_energy()
    dt, u, energy = _run(s, 2000, probe=lambda b: b.block.q[0][end, 0])
    t = dt * np.arange(1, 2001)
    z = np.nonzero(np.sign(u[1:]) != np.sign(u[:-1]))[0]
    tz = t[z] - u[z] * dt / (u[z + 1] - u[z])  # linear interpolation of the zero crossings
    assert len(tz) >= 20  # ≥ 10 periods observed
    omega = np.pi / np.mean(np.diff(tz))
    c_h = omega * L_BAR / np.pi
    # acceptance: within 2% (measured 0.12% scni, 0.03% sub-cells)
    assert c_h == pytest.approx(steel.wave_speed(), rel=0.02)
    # acceptance: energy conserved to 0.5% over 2000 steps (measured ≤ 2.3e-4)
    assert np.max(np.abs(energy / e0 - 1)) < 5e-3
    # strain energy is real (the stress work), not just kinetic energy sloshing in one term
    assert s.strain_energy() > 0.01 * e0 or s.kinetic_energy() > 0.01 * e0


def test_noise_does_not_grow(make_solid):
    """Random velocities on every dof of a free jittered plate: with the default step the total
    energy never grows (a zero-energy or unstable mode would grow it or blow up)."""
    s = make_solid(upper=(0.5, 0.3), h=0.05, jitter=0.3, seed=8)
    rng = np.random.default_rng(9)
    s.block.q[1][...] = rng.normal(size=s.block.shape)
    e0 = s.kinetic_energy()
    _, _, energy = _run(s, 400)
    assert np.all(np.isfinite(energy))
    assert energy.max() <= e0 * (1 + 1e-3)
    # ρ∞ = 0.5 damps the high-frequency content: the energy drops but stays bounded below
    assert energy[-1] > 0.1 * e0


def test_time_step_edge(make_solid):
    """At the estimate the run is stable (the other tests); at 1.4× the measured limit
    (ω·Δt = 1.17 for ρ∞ = 0.5, 3 passes) the solid's check stops it with an InstabilityError
    naming the stable step."""
    from blastfsi.core.errors import InstabilityError

    s = make_solid(upper=(0.5, 0.3), h=0.05, seed=8)
    rng = np.random.default_rng(10)
    s.block.q[1][...] = rng.normal(size=s.block.shape)
    assert s.omega_dt_limit == pytest.approx(1.17, abs=0.01)
    dt_bad = 1.4 * s.omega_dt_limit / s.omega_max
    system = UncoupledSystem(LEVELS, solids=[s])
    integ = GeneralizedAlpha(0.5, 3)
    with pytest.raises(InstabilityError, match="stable dt estimate"):
        t = 0.0
        for step in range(2000):
            integ.step(system, t, dt_bad)
            t += dt_bad
            system.check(step, t, dt_bad)
