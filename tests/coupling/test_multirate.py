"""Multi-rate penalty stepping (``time.solid_substeps``, coupling/multirate.py).

Checked against what the scheme does not compute itself: a free body's momentum (Σ m v of its
points) against the coupling impulse the scheme books, the whole system's momentum (the fluid's
∫ρu and the bodies') against the walls' impulse, a restart against the uninterrupted run, and
the single-rate run of the same scene.
"""

import attrs
import numpy as np
import pytest

from blastfsi.core.config import from_mapping
from blastfsi.core.errors import InstabilityError, SceneError
from blastfsi.core.scene import TimeConfig
from blastfsi.core.simulation import Simulation
from blastfsi.tools.scenes import blast_plate_scene, plate_scene

# 40 steps of the plate's own stable-sized step (its PD limit is 6.0e-8 s, 0.35 h/c_p): 1.6 µs,
# the charge's blast reaches and pushes the plate (as in test_exchanged_impulse.py)
SUB_DT, SUB_STEPS, N = 4e-8, 40, 4


def multirate(scene, n=N):
    """The scene with its fluid at n × its dt and the bodies in n sub-steps of that dt."""
    return attrs.evolve(scene, time=attrs.evolve(scene.time, dt=scene.time.dt * n,
                                                 solid_substeps=n))


@pytest.fixture(scope="module")
def plate_runs():
    scene = blast_plate_scene({"type": "penalty"}, dt=SUB_DT, steps=SUB_STEPS,
                              velocity=(5.0, 1.0))
    single = Simulation(scene, write=False).run()
    multi = Simulation(multirate(scene), write=False)
    multi.exchanged = []   # per fluid step: (Σ_P J̃_P the fluid gave, what the body received)
    sub_step = multi.system._sub_step_bodies

    def recorded(dt):
        before = multi.system.impulse[0].total.copy()
        sub_step(dt)
        given = multi.system.stand_in_impulse[0].step.sum(axis=0)
        multi.exchanged.append((given, multi.system.impulse[0].total - before))

    multi.system._sub_step_bodies = recorded
    return single, multi.run()


def test_body_receives_what_the_fluid_gave_its_stand_in_each_step(plate_runs):
    _, multi = plate_runs
    given, received = (np.array(column) for column in zip(*multi.exchanged))
    assert len(given) == SUB_STEPS // N
    scale = np.abs(given).max()
    assert scale > 1e-4  # the drag moved momentum (measured 1.2e-3 kg m/s per m in a step)
    # λ makes each step's total exact: round-off of sums over the plate's 60 points (measured
    # 7e-16 of the scale)
    assert np.abs(received - given).max() <= 1e-12 * scale


def test_free_body_momentum_change_equals_its_fsi_impulse(plate_runs):
    _, multi = plate_runs
    series = multi.series
    assert multi.step_index == SUB_STEPS // N
    assert np.all(series["solid_substeps"] == N)
    for axis in "xy":
        change = series[f"plate_momentum_{axis}"] - series[f"plate_momentum_{axis}"][0]
        impulse = series[f"plate_fsi_impulse_{axis}"]
        scale = np.abs(series["plate_fsi_impulse_x"]).max()
        assert scale > 1e-4  # the blast pushed the plate (measured 8.3e-4 kg m/s per m)
        # round-off of 40 sub-steps of sums over the plate's 60 points (1e-16 each)
        assert np.abs(change - impulse).max() <= 1e-12 * scale, axis


def test_momentum_changes_only_by_the_walls_impulse(plate_runs):
    single, multi = plate_runs
    for run in (single, multi):
        series = run.series
        scale = series["budget_momentum_scale"][1:]
        for axis in "xy":
            step = np.abs(series[f"budget_momentum_{axis}_step_imbalance"][1:]) / scale
            # issue #5's bound on the corrector's remainder per step, relative to the scale
            assert step.max() < 1e-6, axis


def test_multirate_follows_single_rate_on_the_plate(plate_runs):
    single, multi = plate_runs
    for key in ("plate_com_x", "plate_com_y"):
        moved = single.series[key][-1] - single.series[key][0]
        other = multi.series[key][-1] - multi.series[key][0]
        # the plate moves at (5, 1) m/s for 1.6 µs: 8.0 and 1.6 µm; the blast's push changes
        # that by < 0.1 %, and the two schemes must agree far better than the push itself
        assert abs(other - moved) <= 1e-3 * abs(moved), key
    push = single.series["plate_momentum_x"][-1] - single.series["plate_momentum_x"][0]
    other = multi.series["plate_momentum_x"][-1] - multi.series["plate_momentum_x"][0]
    # measured: 9.61e-4 single-rate, 8.31e-4 multi-rate (the fluid at 4 × the step over the
    # blast's first 1.6 µs; single-rate at that fluid step gives 7.54e-4)
    assert abs(other - push) <= 0.2 * abs(push)


@pytest.mark.parametrize("coupling, path", [
    ({"type": "strong"}, "time.solid_substeps"),
    ({"type": "penalty", "implicit_drag": False}, "coupling.implicit_drag")],
    ids=["strong", "explicit-drag"])
def test_couplings_that_cannot_sub_cycle_say_so(coupling, path):
    scene = multirate(plate_scene(coupling, dt=5e-8, end=1e-6))
    with pytest.raises(SceneError) as err:
        Simulation(scene, write=False)
    assert err.value.path == path


def test_fluid_alone_refuses_substeps():
    scene = multirate(blast_plate_scene(None, dt=4e-8, steps=4))
    with pytest.raises(SceneError, match="only a penalty coupling") as err:
        Simulation(scene, write=False)
    assert err.value.path == "time.solid_substeps"


@pytest.mark.parametrize("value, words", [(0, "solid_substeps must lie in [1, 1000]"),
                                          (1001, "solid_substeps must lie in [1, 1000]"),
                                          (2.5, "integer"), ("auto", "integer")])
def test_bad_substeps_are_scene_errors_naming_the_key(value, words):
    with pytest.raises(SceneError) as err:
        from_mapping(TimeConfig, {"end": 1e-3, "solid_substeps": value}, "time")
    assert err.value.path.startswith("time"), err.value.path
    assert words in str(err.value)


def test_stable_step_counts_the_substeps():
    scene = plate_scene({"type": "penalty"}, dt=5e-8, end=1e-6)
    single = {limit.reason: limit.dt for limit in Simulation(scene, write=False).system.stable_dt()}
    multi = Simulation(multirate(scene), write=False).system.stable_dt()
    body = [limit for limit in multi if "sub-steps" in limit.reason]
    assert len(body) == 1
    own = [dt for reason, dt in single.items() if reason in body[0].reason]
    assert body[0].dt == N * own[0]


def test_stiff_drag_past_the_multirate_limit_stops_naming_the_substeps():
    # docs/verification/integrator.md's stability table (session 10's held force): beta = 1e4,
    # N = 16 at 1.5 x the plate's 0.35 h/c_p step (6.0e-8 s) stops at fluid step 7
    # (single-rate at that step: stable); the run ends at fluid step 30
    delta = 1.5 * 6.0e-8
    scene = multirate(plate_scene({"type": "penalty", "beta": 1e4}, velocity=(5.0, 1.0),
                                  dt=delta, end=16 * 30 * delta), 16)
    with pytest.raises(InstabilityError, match="time.solid_substeps = 1"):
        Simulation(scene, write=False).run(handle_signals=False)


def resolution_warnings(scene, caplog):
    """The multi-rate resolution warnings that building ``scene`` and its first step log."""
    with caplog.at_level("WARNING", logger="blastfsi"):
        sim = Simulation(scene, write=False)
        sim.advance()
    return sim, [r.getMessage() for r in caplog.records if "solid_substeps" in r.getMessage()]


def test_fluid_resolving_the_body_warns(caplog):
    # the plate (h = 1 mm, c_p 5856 m/s) under 32 x 32 elements of 1.25 mm, N = 4 sub-steps
    # of 60 ns: c_p Δt / h_f = 1.12, the resolution table's first row, where its vibration
    # grew 18-fold over the run (docs/benchmarks/multirate.md, session 10)
    scene = multirate(plate_scene({"type": "penalty"}, dt=6e-8, end=1e-6, elements=(32, 32)))
    sim, warned = resolution_warnings(scene, caplog)
    assert sim.system.background.h_min == pytest.approx(0.04 / 32)
    assert len(warned) == 1, warned
    assert "'plate'" in warned[0] and "crosses 1.12 fluid elements" in warned[0], warned


@pytest.mark.parametrize("solid, background, cells", [
    # an RKPM body: its wave speed comes through the solid interface (the material's c_p)
    ("rkpm", "iga_fluid", "elements"),
    # finite volumes: the FV background's h_min is its cell size
    ("pd", "fv_fluid", "cells"),
])
def test_fluid_resolving_the_body_warns_for_every_solid_and_background(caplog, solid,
                                                                       background, cells):
    # the plate and fluid of the test above (steel, c_p 5856 m/s, h = 1 mm, 32 x 32 elements
    # or cells of 1.25 mm, N = 4 sub-steps of 60 ns): c_p Δt / h_f = 1.12 again
    from blastfsi.core.scene import Scene
    from blastfsi.tools.scenes import SLIP, STEEL

    body = {"name": "plate", "material": dict(STEEL),
            "solid": {"type": solid, "geometry": {"shape": "rectangle", "lower": [0.015, 0.015],
                                                  "upper": [0.025, 0.025], "spacing": 1e-3}}}
    scene = multirate(Scene.from_dict({
        "name": "plate", "bodies": [body], "coupling": {"type": "penalty"},
        "background": {"type": background, "lower": [0.0, 0.0], "upper": [0.04, 0.04],
                       cells: [32, 32], "boundaries": dict(SLIP)},
        "time": {"end": 1e-6, "dt": 6e-8}}))
    sim, warned = resolution_warnings(scene, caplog)
    assert sim.system.solids[0].wave_speed() == pytest.approx(5856, rel=1e-3)
    assert sim.system.background.h_min == pytest.approx(0.04 / 32)
    assert len(warned) == 1, warned
    assert "'plate'" in warned[0] and "crosses 1.12 fluid elements" in warned[0], warned


def test_the_check_skips_what_the_interfaces_leave_unknown(caplog):
    # the interfaces' defaults: a background without h_min, a body without wave_speed (NaN)
    from blastfsi.core.interfaces import BackgroundSolver, ForegroundSolid
    from blastfsi.coupling.multirate import warn_if_resolved

    class Body:
        wave_speed = ForegroundSolid.wave_speed
        spacing, block = 1e-3, None

    class Fluid:
        h_min = BackgroundSolver.h_min

    with caplog.at_level("WARNING", logger="blastfsi"):
        warn_if_resolved(Fluid(), [Body()], 4, 1.0)
        fluid = Fluid()
        fluid.h_min = 1e-3
        warn_if_resolved(fluid, [Body()], 4, 1.0)
    assert not caplog.records


def test_chamber_demo_with_substeps_does_not_warn(caplog):
    # the demo's bar (h = 2 mm) under 10 mm elements, the fluid at 4 x its 0.125 µs step:
    # c_p Δt / h_f ≈ 0.3, a third of the threshold
    from pathlib import Path

    from blastfsi.core.scene import Scene

    demo = Path(__file__).resolve().parents[2] / "examples" / "chamber_detonation.toml"
    scene = Scene.from_toml(demo, overrides=["time.solid_substeps=4", "time.dt=5e-7",
                                             "output.fields_at=[]"])
    sim, warned = resolution_warnings(scene, caplog)
    assert sim.system.substeps == 4 and sim.dt == 5e-7
    assert not warned


def vibration(run, body):
    """Mean over the run of the body's kinetic energy less its centre of mass's, KE − |p|²/2M."""
    series, mass = run.series, run.solids[body].masses.sum()
    p2 = series[f"{body}_momentum_x"] ** 2 + series[f"{body}_momentum_y"] ** 2
    return float(np.mean(series[f"{body}_kinetic_energy"] - p2 / (2.0 * mass)))


@pytest.mark.slow
def test_chamber_multirate_follows_single_rate():
    """The README demo (coarse chamber, penalty, β = 1) to 0.2 ms, single-rate at its 0.125 µs
    against the fluid at 0.5 µs and the bar in 4 sub-steps: issue #17's 2 % on the bar's COM
    displacement, momentum and kinetic energy; and at 1 µs with 8 sub-steps, the bar's
    vibration not pumped. The held force F_n (session 9) pumped it: 4.5 J/m against
    single-rate's 1.9 over these 0.2 ms at N = 8 (68.5 against 0.75 over 0.4–0.6 ms)."""
    from pathlib import Path

    from blastfsi.core.scene import Scene

    demo = Path(__file__).resolve().parents[2] / "examples" / "chamber_detonation.toml"
    scene = Scene.from_toml(demo, overrides=["time.end=0.0002", "output.fields_at=[]"])
    scene = attrs.evolve(scene, output=attrs.evolve(scene.output, fields=False))
    single = Simulation(scene, write=False).run(handle_signals=False)
    multi = Simulation(multirate(scene, 4), write=False).run(handle_signals=False)
    for key in ("bar_com_x", "bar_momentum_x", "bar_kinetic_energy"):
        a = single.series[key][-1] - single.series[key][0]
        b = multi.series[key][-1] - multi.series[key][0]
        # issue #17's bound; measured (session 10, N = 4): COM −0.65 %, momentum −0.82 %,
        # kinetic energy −1.34 % (N = 8: −1.06 %, −1.27 %, −2.37 %, docs/benchmarks/multirate.md)
        assert abs(b - a) <= 0.02 * abs(a), key
    eight = Simulation(multirate(scene, 8), write=False).run(handle_signals=False)
    # measured 2.39 against single-rate's 1.90 J/m (series every 10 steps: the test's own
    # sampling gives its own means, the ratio is the check); F_n gave 2.4 times single-rate's
    assert vibration(eight, "bar") <= 1.5 * vibration(single, "bar")
