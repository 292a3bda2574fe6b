"""The integrator's fast path for a lone explicit background (``System.explicit_background``).

A background that declares ``explicit_update`` and that nothing couples to has its block set to
its own explicit target instead of going through the corrector passes. Reference: the general
path of the same integrator on the same background (``explicit_background = None``), which
reaches that target through the secant-mass solve, so the two agree to round-off only: the
general path lands on Y_n + γΔt Δ with Δ from a 4 × 4 LU solve, the fast path on Y* itself.
Problems: Sod (Toro test 1 on a strip) and Toro's cylindrical explosion, dimensionless gas.
"""

import numpy as np
import pytest

from blastfsi.core import integrator
from blastfsi.core.integrator import GeneralizedAlpha
from blastfsi.core.simulation import build_background
from blastfsi.core.system import UncoupledSystem
from blastfsi.plugins.fv_fluid.config import Boundaries, FVFluidConfig, GasState, Region

UNIT_GAS = {"type": "ideal", "gamma": 1.4, "R": 1.0}      # dimensionless: T = p/ρ
SLIP = Boundaries("slip", "slip", "slip", "slip")
#: Toro's test-1 states: (ρ, p) = (1, 1) and (0.125, 0.1), so T = 1 and 0.8
INNER, OUTER = {"p": 1.0, "T": 1.0}, GasState(p=0.1, T=0.8)
#: column scales of Y = (p, u, v, T): the inner state's p and T, its sound speed √1.4
SCALE = np.array([1.0, 1.2, 1.2, 1.0])


def sod(n=200):
    return FVFluidConfig(lower=(0.0, 0.0), upper=(1.0, 1.0 / n), cells=(n, 1), gas=UNIT_GAS,
                         ambient=OUTER, boundaries=SLIP,
                         regions=(Region(shape="rectangle", lower=(-1.0, -1.0), upper=(0.5, 2.0),
                                         **INNER),))


def explosion(n=25):
    return FVFluidConfig(lower=(0.0, 0.0), upper=(1.0, 1.0), cells=(n, n), gas=UNIT_GAS,
                         ambient=OUTER, boundaries=SLIP, cfl=0.9, limiter="superbee",
                         regions=(Region(shape="disc", center=(0.0, 0.0), radius=0.4, **INNER),))


def run(cfg, t_end, fast, passes=1, rho_inf=0.5):
    integ = GeneralizedAlpha(rho_inf=rho_inf, passes=passes)
    fluid = build_background("fv_fluid", cfg, integ.levels)
    system = UncoupledSystem(integ.levels, background=fluid)
    assert system.explicit_background is fluid
    if not fast:
        system.explicit_background = None          # every step through the passes
    t, k = 0.0, 0
    while t < t_end * (1 - 1e-12):
        h = min(fluid.stable_dt().dt, t_end - t)
        integ.step(system, t, h)
        t += h
        k += 1
        fluid.check(k, t, h)
    return fluid, system, k


@pytest.mark.parametrize("problem, t_end", [(sod, 0.2), (explosion, 0.25)])   # Toro's end times
@pytest.mark.parametrize("passes, rho_inf", [(1, 0.5), (3, 0.5), (2, 0.0)])
def test_fast_path_gives_the_passes_answer(problem, t_end, passes, rho_inf):
    fast, fast_sys, k_fast = run(problem(), t_end, True, passes, rho_inf)
    slow, slow_sys, k_slow = run(problem(), t_end, False, passes, rho_inf)
    assert k_fast == k_slow
    # measured: Y within 5.5e-14 of the scale after Sod's 175 steps, Ẏ within 7.6e-13 (Ẏ is
    # the step's difference over Δt ~ 1e-3: the round-off of Y divided by Δt); 20× margin
    assert np.abs(fast.block.q[0] - slow.block.q[0]).max(axis=0) @ (1 / SCALE) < 1e-12
    rate_scale = np.abs(slow.block.q[1]).max()
    assert np.abs(fast.block.q[1] - slow.block.q[1]).max() < 2e-11 * rate_scale
    # the waves moved (the comparison is not of two initial states)
    assert np.abs(fast.block.q[0][:, 1]).max() > 0.5
    # the budget is still booked: the same boundary impulse, imbalance at round-off
    a, b = fast_sys.integrals(), slow_sys.integrals()
    for q in ("mass", "energy"):
        assert a[f"budget_{q}_boundary"] == pytest.approx(b[f"budget_{q}_boundary"],
                                                          rel=1e-12, abs=1e-14)
        assert abs(a[f"budget_{q}_imbalance"]) < 1e-13 * a[f"budget_{q}_total"]


def test_one_fast_step_lands_on_the_explicit_target_and_skips_the_solve(monkeypatch):
    def no_solve(*args, **kw):
        raise AssertionError("the fast path must not solve the passes")

    monkeypatch.setattr(integrator, "solve_lumped_into", no_solve)
    integ = GeneralizedAlpha(rho_inf=0.5, passes=3)
    fluid = build_background("fv_fluid", explosion(), integ.levels)
    system = UncoupledSystem(integ.levels, background=fluid)
    y0, rate0 = fluid.block.q[0].copy(), fluid.block.q[1].copy()
    dt = fluid.stable_dt().dt
    target = np.empty_like(y0)
    fluid.explicit_state_into(0.0, dt, target)
    fluid.accept_step(dt, dt)                      # the probe call's step, taken back
    fluid.block.q[0][...] = y0
    integ.step(system, 0.0, dt)
    assert np.array_equal(fluid.block.q[0], target)
    # Ẏ_{n+1} from the rate rule Y_{n+1} = Y_n + Δt((1 − γ)Ẏ_n + γẎ_{n+1})
    g = integ.levels.gamma
    expected = ((target - y0) / dt - (1.0 - g) * rate0) / g
    assert np.allclose(fluid.block.q[1], expected, rtol=1e-12, atol=0)
    assert not np.array_equal(target, y0)


def test_a_coupled_explicit_background_goes_through_the_passes():
    # the blast-loaded free plate of tests/coupling/test_momentum_budget.py on the FV fluid
    import attrs

    from blastfsi.core.scene import ComponentSpec
    from blastfsi.core.simulation import Simulation
    from blastfsi.plugins.fv_fluid.config import FVFluidConfig as FV
    from blastfsi.tools.scenes import blast_plate_scene

    scene = blast_plate_scene({"type": "penalty"}, dt=4e-8, steps=2, passes=3)
    iga = scene.background.config
    fv = FV(lower=iga.lower, upper=iga.upper, cells=tuple(iga.elements), gas=iga.gas,
            ambient=GasState(p=iga.ambient.p, T=iga.ambient.T),
            regions=tuple(Region(**attrs.asdict(r, recurse=False)) for r in iga.regions),
            boundaries=Boundaries(**iga.boundaries.sides()))
    sim = Simulation(attrs.evolve(scene, background=ComponentSpec("fv_fluid", fv)), write=False)
    assert sim.system.background.explicit_update
    assert sim.system.explicit_background is None     # a coupling's system: the passes
    levels = sim.system.levels
    alone = build_background("fv_fluid", explosion(), levels)
    assert UncoupledSystem(levels, background=alone).explicit_background is alone
