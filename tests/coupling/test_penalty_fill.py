"""The penalty's ``fictitious_state = "extend"`` (coupling/penalty_fill.py): after each pass the
control points whose basis function lies mostly in a body get the p, T of the gas outside it
(strong's target, coupling/fictitious_fill.py) instead of the gas the drag holds, and what that
adds to mass and energy is booked, so the budget closes (docs/verification/free_piston.md §11).
``"evolve"`` (the default) is the paper's."""

from pathlib import Path

import attrs
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from blastfsi.core.errors import SceneError
from blastfsi.core.simulation import Simulation
from blastfsi.coupling import penalty_fill as K
from blastfsi.coupling import reference as R
from blastfsi.tools.cli import main
from blastfsi.tools.scenes import plate_scene

# a 10 × 10 mm plate at rest, [0.015, 0.025]² (knots of the 16 × 16 elements of 2.5 mm over the
# 40 mm box), painted with a gas of its own (3 bar, 400 K) in the box's ambient air
P_AMBIENT, T_AMBIENT = 101325.0, 288.15  # the box's ambient state (tools/scenes.py)
P_HELD, T_HELD = 3e5, 400.0
HELD = {"regions": [{"shape": "rectangle", "lower": [0.015, 0.015], "upper": [0.025, 0.025],
                     "p": P_HELD, "T": T_HELD}]}
GAS = np.array([0, 3])  # the IGA fluid's gas columns, Y = (p, u, v, T)


@settings(max_examples=40, deadline=None)
@given(n=st.integers(1, 12), n_sub=st.sampled_from([1, 9]), nloc=st.sampled_from([4, 9]),
       seed=st.integers(0, 2**31 - 1))
def test_the_fill_kernels_equal_their_twins(n, n_sub, nloc, seed):
    rng = np.random.default_rng(seed)
    n_ctrl, m = 30, n * n_sub
    idx = rng.integers(0, n_ctrl, (m, nloc))                 # repeats allowed, as at a corner
    val, inside = rng.random((m, nloc)), rng.random(m) < 0.8
    volumes, fractions = rng.random(n), rng.random(n_sub)
    got, want = np.zeros(n_ctrl), np.zeros(n_ctrl)
    K.cover_add_into(idx, val, inside, volumes, fractions, got)
    R.cover_add_into(idx, val, inside, volumes, fractions, want)
    assert np.array_equal(got, want)  # both add in (q, a) order from 0: the same values
    rows = np.flatnonzero(rng.random(n_ctrl) < 0.5)
    target = rng.random((len(rows), 2)) + 0.5
    y, fixed = rng.random((n_ctrl, 4)) + 0.5, rng.random((n_ctrl, 4)) < 0.1
    lhs, res = rng.normal(size=(n_ctrl, 4, 4)), rng.normal(size=(n_ctrl, 4))
    got_d, want_d = rng.normal(size=(n_ctrl, 4)), np.zeros((n_ctrl, 4))
    want_d[...] = got_d
    got_r, want_r = np.zeros(2), np.zeros(2)
    got_s, want_s = np.zeros((n_ctrl, 2)), np.zeros((n_ctrl, 2))
    K.replace_gas_into(rows, GAS, target, y, fixed, 1e-7, lhs, res, got_d, got_s, got_r)
    R.replace_gas_into(rows, GAS, target, y, fixed, 1e-7, lhs, res, want_d, want_s, want_r)
    assert np.array_equal(got_d, want_d)
    # the sums' order differs (the twin sums each row's products as einsum does)
    scale = 1e-12 * (np.abs(lhs).max() * np.abs(want_d).max() + np.abs(res).max())
    np.testing.assert_allclose(got_s, want_s, rtol=1e-12, atol=scale)
    np.testing.assert_allclose(got_r, want_r, rtol=1e-12, atol=len(rows) * scale)
    got_z, want_z = res.copy(), res.copy()
    K.subtract_source_into(rows, GAS, want_s, got_z)
    R.subtract_source_into(rows, GAS, want_s, want_z)
    assert np.array_equal(got_z, want_z)


def _plate(state: str, steps: int, dt: float, **extra) -> Simulation:
    sim = Simulation(plate_scene({"type": "penalty", "initial_projection": "gas_only",
                                  "fictitious_state": state, **extra}, elements=(16, 16),
                                 dt=dt, end=steps * dt, fluid_extra=HELD), write=False)
    return sim


def _inside(fluid) -> np.ndarray:
    """The control points whose Greville abscissae lie inside the plate: the 4 × 4 whose
    quadratic basis lies mostly in it (the outermost have 5/6 of theirs inside per axis)."""
    c = fluid.control_points
    return np.flatnonzero(np.all((c > 0.015) & (c < 0.025), axis=1))


def test_extend_gives_the_covered_points_the_outside_gas():
    sim = _plate("extend", 1, 2e-7)
    sim.run()
    fluid = sim.background
    y = fluid.block.q[0][_inside(fluid)]
    assert len(y) == 16
    # the gas around the plate is the ambient air, compressed in the step's first pass by the
    # held gas its support still read (measured: the covered points at 102.4–105.5 kPa,
    # 288.8–290.9 K, the outside neighbours' state); the control below keeps 3 bar, 400 K
    np.testing.assert_allclose(y[:, 0], P_AMBIENT, rtol=0.1)
    np.testing.assert_allclose(y[:, 3], T_AMBIENT, rtol=0.02)


def test_evolve_keeps_the_held_gas():
    """The control: the paper's rows keep the painted gas at the 2 × 2 points with no gas in
    their support (``gas_only`` projects the others onto the ambient air)."""
    sim = _plate("evolve", 1, 2e-7)
    sim.run()
    fluid = sim.background
    c = fluid.control_points
    deep = np.flatnonzero(np.all((c > 0.0175) & (c < 0.0225), axis=1))
    assert len(deep) == 4
    # measured 297.4 kPa, 398.8 K
    np.testing.assert_allclose(fluid.block.q[0][deep, 0], P_HELD, rtol=0.02)
    np.testing.assert_allclose(fluid.block.q[0][deep, 3], T_HELD, rtol=0.02)


@pytest.mark.parametrize("exchange", ["none", "kinetic_lumped"])
def test_the_budget_closes_with_the_fill_booked(exchange):
    """The box's slip walls let nothing through, so the fluid's mass and energy change only by
    the condition's booked source (``extension``). 20 steps of 50 ns: the fill takes the held
    gas out (measured with kinetic_lumped: −3.24e-5 kg/m, 1.6 % of the fluid's mass, and
    −10.4 J/m); the budget's imbalance is what the last pass's linearised source misses of
    the first step's jump from 3 bar to 1 (measured 2.5e-7 kg/m, 0.8 % of the source; the
    energy 8e-6 J/m, 1e-6 of it). Unbooked, the imbalance would be the source itself."""
    sim = _plate("extend", 20, 5e-8, energy_exchange=exchange)
    start = sim.series_row()
    sim.run()
    row = sim.series_row()
    source = sim.system._fill.extension.total
    assert source[0] < -0.01 * start["fluid_mass"]            # the fill did take gas out
    assert row["fluid_mass"] - start["fluid_mass"] == pytest.approx(source[0], rel=0.02)
    assert abs(row["budget_mass_imbalance"]) < 0.02 * abs(source[0])
    assert abs(row["budget_energy_imbalance"]) < 1e-4 * abs(source[1])


def test_the_fill_is_checkpointed():
    sim = _plate("extend", 3, 5e-8)
    sim.run()
    fill = sim.system._fill
    state = sim.system.state_dict()
    total = fill.extension.total.copy()
    fill.extension.total[...] = 0.0
    sim.system.load_state_dict(state)
    assert np.array_equal(fill.extension.total, total) and np.all(total != 0.0)


def _substepped():
    scene = plate_scene({"type": "penalty", "fictitious_state": "extend"}, elements=(16, 16),
                        dt=2e-7, end=2e-7)
    return attrs.evolve(scene, time=attrs.evolve(scene.time, solid_substeps=2))


def _explicit():
    return plate_scene({"type": "penalty", "fictitious_state": "extend",
                        "implicit_drag": False}, elements=(16, 16), dt=2e-7, end=2e-7)


@pytest.mark.parametrize("scene, hint", [(_substepped, "solid_substeps"),
                                         (_explicit, "implicit_drag")])
def test_extend_is_refused_where_the_joint_solve_does_not_run(scene, hint):
    with pytest.raises(SceneError, match="fictitious_state") as err:
        Simulation(scene(), write=False)
    assert hint in str(err.value)


def test_check_refuses_extend_with_body_substeps_or_the_explicit_drag(capsys):
    """``blastfsi check`` refuses both, as a run does (PenaltyConfig.check_substeps and the
    config's own rule)."""
    chamber = Path(__file__).resolve().parents[2] / "examples" / "chamber_detonation.toml"
    extend = "coupling.fictitious_state='extend'"
    assert main(["check", str(chamber), "--set", extend, "--set", "time.solid_substeps=4"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("blastfsi: coupling.fictitious_state") and "solid_substeps" in err
    assert main(["check", str(chamber), "--set", extend]) == 0
    # and with the explicit drag, a rule of the coupling's table alone
    assert main(["check", str(chamber), "--set", extend, "--set",
                 "coupling.implicit_drag=false"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("blastfsi: coupling.fictitious_state") and "implicit_drag" in err
