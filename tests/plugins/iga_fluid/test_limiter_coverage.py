"""The bound-preserving limiter where issue 15 asks it to hold beyond the plain p = 2 runs: every
degree 1–4, every boundary type (slip, outflow, inflow, farfield), inside the generalized-α
passes (any pass count, the α relations kept), with a strongly- or penalty-coupled body in a
blast that stops the fluid at step 1 without the limiter (the penalty's source points left to
the drag), and a step too large for it stops the run."""

import sys
from pathlib import Path

import numpy as np
import pytest

from blastfsi.core.errors import InstabilityError
from blastfsi.core.integrator import GeneralizedAlpha, NonFiniteIncrement
from blastfsi.core.simulation import Simulation, build_background
from blastfsi.core.system import UncoupledSystem
from blastfsi.plugins.iga_fluid.config import (
    Boundaries,
    GasState,
    IGAFluidConfig,
    Region,
    Stabilization,
)
from blastfsi.tools.scenes import blast_plate_scene, plate_scene

sys.path.insert(0, str(Path(__file__).resolve().parents[3] / "benchmarks"))
import fluid_problems as fp  # noqa: E402

FAILS = (InstabilityError, NonFiniteIncrement)


def _positive(fluid):
    y = fluid.block.q[0]
    return y[:, 0].min() > 0 and y[:, 3].min() > 0


@pytest.mark.parametrize("degree", [1, 2, 3, 4])
def test_point_blast_stays_positive_at_every_degree(degree):
    """Sedov at 12² (ambient 1e-6 of the disc): stops within 12 steps without the limiter at
    every degree (measured: step 9 at p = 1, step 1 at p = 2–4), stays positive for 12 steps
    with it, and the limiter acts."""
    with pytest.raises(FAILS):
        fp.run(fp.sedov_config(12, limiter=False, degree=degree), 1.0, max_steps=12)
    out = fp.run(fp.sedov_config(12, limiter=True, degree=degree), 1.0, max_steps=12)
    assert out.steps == 12 and out.fluid.limited_points > 0 and _positive(out.fluid)


def _open_box(limiter):
    """A 1e5:1 disc (pressure and temperature ratio 1e5, radius 0.45: 0.6 elements from each
    side) in a 12² box whose sides are one of each type: inflow (left, the ambient state moving
    in at 1e-3), farfield (right), slip (bottom), outflow (top)."""
    amb = GasState(p=1e-5, T=1e-5)
    return IGAFluidConfig(
        lower=(0.0, 0.0), upper=(1.0, 1.0), elements=(12, 12), degree=2, gas=fp.GAS,
        ambient=amb, inflow=GasState(p=1e-5, T=1e-5, u=(1e-3, 0.0)), farfield=amb,
        regions=(Region(shape="disc", center=(0.5, 0.5), radius=0.45, p=1.0, T=1.0),),
        boundaries=Boundaries(left="inflow", right="farfield", bottom="slip", top="outflow"),
        stabilization=Stabilization(limiter=limiter))


def test_every_boundary_type_keeps_the_bound_and_its_imposed_values():
    """The blast against all four side types, 14 steps: positive, the limiter acts on the
    farfield, outflow and slip sides' control points, and the rows the sides impose keep their
    values bit for bit (inflow: p, u, T; slip: u·n = 0)."""
    levels = GeneralizedAlpha().levels
    f = build_background("iga_fluid", _open_box(True), levels)
    imposed = f.block.q[0][f.block.fixed].copy()
    x = f.control_points
    sides = {"inflow": x[:, 0] == 0.0, "farfield": x[:, 0] == 1.0, "slip": x[:, 1] == 0.0,
             "outflow": x[:, 1] == 1.0}
    changed = dict.fromkeys(sides, 0)
    limit = f._limit_iterate

    def recorded(dt):
        before = f.block.q[0].copy()
        limit(dt)
        moved = np.any(before != f.block.q[0], axis=1)
        for side, on in sides.items():
            changed[side] += int((moved & on).sum())

    f._limit_iterate = recorded
    fp.advance_steps(f, GeneralizedAlpha(), 14)
    assert _positive(f)
    # measured: 63, 67 and 158 changes on the farfield, outflow and slip sides; none on the
    # inflow side, whose p, u, T are all imposed (admissible by construction)
    assert min(changed["farfield"], changed["outflow"], changed["slip"]) > 0, changed
    assert changed["inflow"] == 0, changed
    np.testing.assert_array_equal(f.block.q[0][f.block.fixed], imposed)


@pytest.mark.parametrize("passes", [1, 2, 4])
def test_limiting_inside_the_passes_keeps_the_generalized_alpha_relations(passes):
    """With 1, 2 and 4 corrector passes the limiter acts inside them and on the accepted step,
    the run stays positive, and the limited step still satisfies the integrator's update
    Y_{n+1} − Y_n = Δt((1 − γ)Ẏ_n + γẎ_{n+1}) to round-off (so the next step's predictor and
    α-levels see a consistent rate)."""
    integ = GeneralizedAlpha(rho_inf=0.5, passes=passes)
    f = build_background("iga_fluid", fp.sedov_config(12, limiter=True), integ.levels)
    system = fp.UncoupledSystem(integ.levels, background=f)
    g = integ.levels.gamma
    t, worst = 0.0, 0.0
    for n in range(8):
        y0, yd0 = f.block.q[0].copy(), f.block.q[1].copy()
        dt = f.stable_dt().dt
        integ.step(system, t, dt)
        t += dt
        f.check(n + 1, t, dt)
        y1, yd1 = f.block.q
        err = y1 - y0 - dt * ((1 - g) * yd0 + g * yd1)
        scale = np.abs(y1).max(axis=0) + np.abs(y0).max(axis=0)   # per component
        worst = max(worst, float((np.abs(err) / scale).max()))
    assert f.limited_points > 0 and _positive(f)
    assert worst < 1e-12


#: a 1e6:1 charge (pressure and temperature ratio; air at 101325 Pa, 300 K around it) 4 mm from
#: the plate of tools.scenes.blast_plate_scene: the fluid stops at step 1 without the limiter
STRONG_CHARGE = {"regions": [{"shape": "disc", "center": [0.012, 0.02], "radius": 0.004,
                              "p": 1e11, "T": 3e8}]}


def _coupled(coupling, limiter, steps):
    scene = blast_plate_scene({"type": coupling}, dt=1e-9, steps=steps,
                              fluid_extra={**STRONG_CHARGE,
                                           "stabilization": {"limiter": limiter}})
    return Simulation(scene, write=False)


@pytest.mark.parametrize("coupling", ["strong", "penalty"])
def test_a_coupled_plate_in_a_strong_blast_stays_positive(coupling):
    """A strongly- or penalty-coupled PD plate in a 1e6:1 blast: without the limiter the fluid
    stops at step 1; with it, 30 steps (the shock crosses the 4 mm gap in about 10) stay
    positive at every control point, the limiter acts (penalty: measured 10 points in a pass,
    the drag's 30 source points left to it), and the blast has pushed the plate (+x momentum).
    Strong: the limiter changes control points the plate is slaved to (measured: 24 changes
    in 30 steps) but keeps their velocity, so after every step the plate's velocity is the
    interpolated fluid velocity bit for bit (measured 0; without ``hold_velocities`` 7.7e-10
    of the largest speed)."""
    with pytest.raises(FAILS):
        sim = _coupled(coupling, False, 2)
        while not sim.done():
            sim.advance()
    sim = _coupled(coupling, True, 30)
    fluid, system = sim.background, sim.system
    held = [0]

    def recorded(write):       # the limiter's two writes into Y: the pair limiting's, the totals'
        def run(rows, *args):
            before = fluid.block.q[0][rows].copy()
            out = write(rows, *args)
            slaved = fluid._lim["vel_kept"][rows].all(axis=1) & ~fluid.block.fixed[rows, 1]
            held[0] += int((slaved & np.any(before != fluid.block.q[0][rows], axis=1)).sum())
            return out
        return run

    fluid._set_rows = recorded(fluid._set_rows)
    fluid._restore_totals = recorded(fluid._restore_totals)
    while not sim.done():
        sim.advance()
        if coupling == "strong":
            for solid, tr in zip(system.solids, system.transfers):
                v = tr.interpolate(fluid.block.q[0][:, system.vel])
                np.testing.assert_array_equal(v[tr.inside], solid.block.q[1][tr.inside])
    assert sim.step_index == 30
    assert _positive(fluid) and fluid.limited_points > 0
    assert held[0] > 0 or coupling == "penalty"
    assert system.integrals()["plate_momentum_x"] > 0.0


@pytest.mark.parametrize("coupling", ["penalty", "damaged_penalty"])
def test_the_limiter_leaves_a_penalty_s_source_points_to_it(coupling, caplog):
    """"auto" keeps the limiter on with a penalty coupling (no warning), and the points the
    limiter leaves to the drag's sources are the control points whose basis functions reach
    the plate's points (its transfer's nonzero weights): limiting the stiff drag's transient
    there spoiled the exchange (drag work +3971 J/m instead of −1.098; docs/verification/
    fluid.md §5). A bad state there is the coupling's, and the advice says so."""
    damaged = coupling == "damaged_penalty"
    # SCENES.md §2's ductile damage and J2 steel, which the damaged penalty needs
    damage = {"type": "ductile", "eps_th": 0.18, "eps_cr": 0.2}
    j2 = {"type": "j2", "density": 7850.0, "youngs_modulus": 200e9, "poisson_ratio": 0.3,
          "yield_stress": 400e6, "hardening_modulus": 1e9}
    scene = plate_scene({"type": coupling}, velocity=(40.0, 0.0), end=2 * 5e-8,
                        damage=damage if damaged else None, material=j2 if damaged else None)
    with caplog.at_level("WARNING", logger="blastfsi"):
        sim = Simulation(scene, write=False).run()
    assert "limiter" not in caplog.text
    fluid, tr = sim.background, sim.system.transfers[0]
    reached = np.zeros(fluid.n_ctrl, bool)
    reached[tr.idx[tr.inside][tr.val[tr.inside] != 0.0]] = True
    assert fluid._lim is not None and reached.any()
    np.testing.assert_array_equal(fluid._lim["sourced"], reached)
    i = int(np.nonzero(reached)[0][0])
    assert "a coupling's source acts on" in fluid._remedy(i)
    assert "most likely came from outside" in fluid._remedy(int(np.nonzero(~reached)[0][0]))
    # the source rows the limiter's loops use follow every marking (found once per marking)
    np.testing.assert_array_equal(fluid._lim["source_rows"], np.flatnonzero(reached))
    for mask in (~reached, np.zeros_like(reached)):
        fluid.mark_source_points(mask)
        np.testing.assert_array_equal(fluid._lim["source_rows"], np.flatnonzero(mask))
        assert fluid._lim["any_sourced"] == mask.any()


@pytest.mark.parametrize("cfl", [2.0, 8.0])
def test_a_step_too_large_for_the_limiter_stops_the_run(cfl):
    """Its guarantee is for a CFL-type step: at Courant 2 and 8 the 100:1 blast ran on
    positive but lopsided (momentum_x −0.82 and 1.10 against 0 by symmetry, 200 steps, ρ∞ =
    0.5) before this check; now the first step it has to act in stops, naming the step bound
    (as Simulation.advance: a non-finite increment is reported by the check)."""
    f = build_background("iga_fluid", IGAFluidConfig(
        upper=(0.2, 0.2), elements=(8, 8), cfl=cfl, boundaries=Boundaries(
            left="slip", right="slip", bottom="slip", top="slip"),
        regions=(Region(shape="disc", center=(0.1, 0.1), radius=0.03, p=1e7, T=2000.0),)),
        GeneralizedAlpha().levels)
    integ = GeneralizedAlpha()
    system = UncoupledSystem(integ.levels, background=f)
    with pytest.raises(InstabilityError, match=f"Courant number {cfl:g} > 1") as err:
        t = 0.0
        for n in range(5):
            dt = f.stable_dt().dt
            try:
                integ.step(system, t, dt)
            finally:
                f.check(n + 1, t + dt, dt)
            t += dt
    assert err.value.step == 1 and "control point" in err.value.where
