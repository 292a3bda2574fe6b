"""FVFluid as a whole: free stream, conservation, positivity fallback, the time loop's exactness,
budget, checks, outputs, restart, refusals."""

import math

import meshio
import numpy as np
import pytest

from blastfsi.core.errors import CheckpointError, InstabilityError, SceneError
from blastfsi.core.integrator import GeneralizedAlpha
from blastfsi.core.simulation import build_background
from blastfsi.core.system import UncoupledSystem
from blastfsi.plugins.fv_fluid.config import Boundaries, FVFluidConfig, GasState, Region
from blastfsi.plugins.fv_fluid.model import FVFluid

LEVELS = GeneralizedAlpha().levels   # the step levels of the scene defaults (ρ∞ = 0.5, 3 passes)

SLIP = Boundaries("slip", "slip", "slip", "slip")
UNIT_GAS = {"type": "ideal", "gamma": 1.4, "R": 1.0}      # dimensionless: T = p/ρ
AIR_R = 287.05                                              # the default gas (SCENES.md)


def blast(boundaries=SLIP, cells=(16, 12), **kw):
    return FVFluidConfig(lower=(0.0, 0.0), upper=(0.08, 0.06), cells=cells,
                         regions=(Region(shape="disc", center=(0.03, 0.025), radius=0.012,
                                         p=2e6, T=1500.0),),
                         boundaries=boundaries, **kw)


def advance(fluid, steps, passes=1, rho_inf=0.5, dt=None, fast=True):
    """``fast`` False: every step through the corrector passes, not the integrator's fast path
    for a lone explicit background."""
    integ = GeneralizedAlpha(rho_inf=rho_inf, passes=passes)
    system = UncoupledSystem(fluid.levels, background=fluid)
    if not fast:
        system.explicit_background = None
    t = 0.0
    for k in range(steps):
        h = dt if dt is not None else fluid.stable_dt().dt
        integ.step(system, t, h)
        t += h
        fluid.check(k + 1, t, h)
    return system, t


@pytest.mark.parametrize("bnd, u", [(Boundaries("farfield", "farfield", "farfield", "farfield"),
                                     (170.0, -95.0)),
                                    (Boundaries(), (170.0, -95.0)),
                                    (Boundaries("slip", "slip", "farfield", "outflow"),
                                     (0.0, 120.0))])
def test_free_stream_stays_uniform(bnd, u):
    cfg = FVFluidConfig(lower=(0.0, 0.0), upper=(0.06, 0.05), cells=(12, 10), boundaries=bnd,
                        ambient=GasState(p=101325.0, T=288.15, u=u))
    fluid = build_background("fv_fluid", cfg, LEVELS)
    y0 = fluid.block.q[0].copy()
    advance(fluid, 200)
    scale = np.array([101325.0, 340.0, 340.0, 288.15])   # p, sound speed, T of the stream
    # round-off: U → Y conversions each step, ~1e-16 relative per step
    assert np.abs(fluid.block.q[0] - y0).max(axis=0) @ (1 / scale) < 1e-13


def test_closed_box_conserves_to_round_off():
    fluid = build_background("fv_fluid", blast(), LEVELS)
    before = fluid.integrals()
    _, t = advance(fluid, 150)
    after = fluid.integrals()
    # slip walls pass no mass or energy (their flux holds only p*), so the sums telescope;
    # 150 steps of round-off (1e-16 relative each) stay below 1e-13
    for key in ("mass", "energy"):
        assert after[key] == pytest.approx(before[key], rel=1e-13, abs=0)
    # a disc off-centre in the box: the waves reached the walls (the state changed)
    assert t * 700.0 > 0.03


def test_double_rarefaction_falls_back_to_first_order_and_stays_positive():
    # two streams at ±20 × the sound speed of ~0.75 leave a near vacuum: the second-order
    # update loses positivity in a few cells, the fallback recomputes them (measured 12 cells
    # over 200 steps at CFL 0.9)
    cfg = FVFluidConfig(lower=(0.0, 0.0), upper=(1.0, 0.02), cells=(100, 2), gas=UNIT_GAS,
                        ambient=GasState(p=0.4, T=1.0, u=(20.0, 0.0)),
                        regions=(Region(shape="rectangle", lower=(-1, -1), upper=(0.5, 1),
                                        p=0.4, T=1.0, u=(-20.0, 0.0)),),
                        boundaries=Boundaries("outflow", "outflow", "slip", "slip"), cfl=0.9)
    integ = GeneralizedAlpha(rho_inf=0.5, passes=1)
    fluid = build_background("fv_fluid", cfg, integ.levels)
    system = UncoupledSystem(integ.levels, background=fluid)
    t, fell_back = 0.0, 0
    for k in range(200):
        dt = fluid.stable_dt().dt
        integ.step(system, t, dt)
        t += dt
        fluid.check(k + 1, t, dt)        # InstabilityError at the first non-positive p or T
        fell_back += fluid.fallback_cells
    assert fell_back > 0
    assert fluid.block.q[0][:, 0].min() > 0 and fluid.block.q[0][:, 3].min() > 0


@pytest.mark.parametrize("passes, rho_inf", [(3, 0.5), (1, 0.0), (2, 1.0)])
def test_one_pass_is_the_explicit_update_whatever_the_integrator(passes, rho_inf):
    # the secant mass lands the first pass on the explicit target (the fast path's state);
    # further passes and other ρ∞ change nothing beyond round-off
    ref = build_background("fv_fluid", blast(), GeneralizedAlpha(0.5, 1).levels)
    advance(ref, 20, passes=1, rho_inf=0.5, dt=2e-7)
    other = build_background("fv_fluid", blast(), GeneralizedAlpha(rho_inf, passes).levels)
    advance(other, 20, passes=passes, rho_inf=rho_inf, dt=2e-7, fast=False)
    scale = np.abs(ref.block.q[0]).max(axis=0)
    assert np.all(np.abs(other.block.q[0] - ref.block.q[0]).max(axis=0) <= 1e-12 * scale)


def test_budget_of_an_open_blast_balances_each_step():
    cfg = blast(boundaries=Boundaries("slip", "outflow", "farfield", "outflow"))
    fluid = build_background("fv_fluid", cfg, LEVELS)
    system, _ = advance(fluid, 80)
    cols = system.integrals()
    totals = fluid.integrals()
    # the boundary impulse is the exact Δt × flux sum of the scheme: imbalance at round-off
    assert abs(cols["budget_mass_step_imbalance"]) <= 1e-12 * totals["mass"]
    assert abs(cols["budget_energy_step_imbalance"]) <= 1e-12 * totals["energy"]
    assert abs(cols["budget_momentum_x_imbalance"]) <= 1e-11 * totals["momentum_magnitude"]
    assert abs(cols["budget_mass_boundary"]) > 1e-6 * totals["mass"]   # gas did leave


def test_restart_is_bit_identical():
    a = build_background("fv_fluid", blast(), LEVELS)
    advance(a, 10)
    state = {k: np.array(v, copy=True) for k, v in a.state_dict().items()}
    b = build_background("fv_fluid", blast(), LEVELS)
    b.load_state_dict(state)
    advance(a, 10, dt=3e-7)
    advance(b, 10, dt=3e-7)
    assert np.array_equal(a.block.q[0], b.block.q[0])
    with pytest.raises(CheckpointError, match="shape"):
        build_background("fv_fluid", blast(cells=(8, 6)), LEVELS).load_state_dict(state)


def test_fields_and_probes_have_the_iga_names_and_units():
    fluid = build_background("fv_fluid", blast(), LEVELS)
    pts = np.array([[0.03, 0.025], [0.07, 0.05]])
    p, T, rho = (fluid.probe(f, pts) for f in ("p", "T", "rho"))
    np.testing.assert_allclose(rho, p / (AIR_R * T), rtol=1e-14)     # ideal gas, SI units
    assert p[0] > 1e6 and p[1] == pytest.approx(101325.0, rel=1e-12)  # charge and ambient
    assert fluid.probe("u", pts).shape == (2, 2)
    mach = fluid.probe("mach", pts)
    assert np.all(mach == 0.0)
    mesh = fluid.field_mesh(refinement=2)
    assert isinstance(mesh, meshio.Mesh)
    assert set(mesh.point_data) == {"p", "rho", "u", "T", "speed", "mach"}
    assert len(mesh.points) == (16 * 2 + 1) * (12 * 2 + 1)
    with pytest.raises(SceneError, match="allowed"):
        fluid.probe("pressure", pts)
    with pytest.raises(SceneError, match="outside"):
        fluid.probe("p", [[1.0, 1.0]])


def test_interpolation_reproduces_linear_fields_inside():
    fluid = build_background("fv_fluid", blast(), LEVELS)
    c = fluid.control_points
    field = 3.0 + 20.0 * c[:, :1] - 7.0 * c[:, 1:]
    rng = np.random.default_rng(1)
    lo, hi = c.min(axis=0), c.max(axis=0)          # inside the hull of the cell centres
    pts = lo + (hi - lo) * rng.random((50, 2))
    idx, val, grad, inside = fluid.basis_at(pts, gradients=True)
    assert inside.all()
    np.testing.assert_allclose(np.einsum("pa,pa->p", val, field[idx, 0]),
                               3.0 + 20.0 * pts[:, 0] - 7.0 * pts[:, 1], rtol=1e-13)
    np.testing.assert_allclose(np.einsum("pad,pa->pd", grad, field[idx, 0]),
                               np.tile([20.0, -7.0], (50, 1)), rtol=1e-10)


def test_check_reports_the_cell_and_the_limit():
    fluid = build_background("fv_fluid", blast(), LEVELS)
    fluid.block.q[0][37, 0] = -5.0
    with pytest.raises(InstabilityError, match="non-positive pressure") as err:
        fluid.check(3, 1e-6, 1e-7)
    assert "cell 37" in str(err.value)


class _StiffenedGas:
    """Not an ideal gas: p = (γ − 1)ρe − γ p∞, which the HLLC kernels do not model."""

    def density(self, p, T):
        return (np.asarray(p) + 1e8) / (287.0 * np.asarray(T))

    def internal_energy(self, p, T):
        return 718.0 * np.asarray(T) + 0.0 * np.asarray(p)

    def sound_speed(self, p, T):
        return np.sqrt(1.4 * 287.0 * np.asarray(T))

    def describe(self):
        return "stiffened gas"


def test_a_non_ideal_gas_is_refused():
    with pytest.raises(SceneError, match="calorically perfect"):
        FVFluid(blast(), LEVELS, gas=_StiffenedGas())


def test_bad_config_is_refused():
    with pytest.raises(ValueError, match="cells"):
        FVFluidConfig(cells=(0, 4))
    with pytest.raises(ValueError, match="inflow"):
        FVFluidConfig(boundaries=Boundaries(left="inflow"))
    with pytest.raises(SceneError, match="FVFluidConfig"):
        FVFluid({"cells": [4, 4]}, LEVELS, None)


def test_stable_dt_is_the_cfl_estimate():
    fluid = build_background("fv_fluid", blast(cfl=0.4), LEVELS)
    y = fluid.block.q[0]
    c = np.sqrt(1.4 * AIR_R * y[:, 3])                 # ideal-gas sound speed, at rest
    dx, dy = 0.08 / 16, 0.06 / 12
    expected = 0.4 / np.max(c / dx + c / dy)
    assert fluid.stable_dt().dt == pytest.approx(expected, rel=1e-12)
    assert math.isfinite(fluid.stable_dt().dt)
