"""The README demo (examples/chamber_detonation.toml, penalty, the limiter "auto") in a
near-vacuum ambient (issue #15, session 8): the bound holds at the penalty's source points. On
main before this change both scenes stopped at step 1 at a source point beside the bar (1000 Pa:
point 187, T < 0, after the pair limiting's flux went back into it; 1 Pa: point 185, ρ < 0)."""

from pathlib import Path

import numpy as np
import pytest

from blastfsi.core.scene import Scene
from blastfsi.core.simulation import Simulation
from blastfsi.plugins.iga_fluid import limiter_sources as LF

DEMO = Path(__file__).resolve().parents[2] / "examples" / "chamber_detonation.toml"


@pytest.mark.parametrize("ambient", [1.0, 1000.0])
def test_the_demo_in_a_near_vacuum_stays_positive_and_keeps_its_budget(ambient):
    """Six steps (step 1 stopped before): p, T > 0 at every control point after every step,
    hence ρ > 0 and, by the convex hull, everywhere in the field. The budget: the mass and the
    momentum of gas and bar as the sides' impulse leaves them, within 1e-4 of the mass and 1e-3
    of the momentum scale ∫ρ|u| (the corrector's defect; measured 3.5e-5 and 1.0e-5 at 1000 Pa,
    3e-15 and 3.8e-4 at 1 Pa); the energy's imbalance is the drag's work on the bar, which
    energy_exchange = "none" makes from nothing (coupling/penalty.py): the two within 1e-4 of
    the energy (measured 1.3e-5 at 1000 Pa, 9e-8 at 1 Pa)."""
    scene = Scene.from_toml(DEMO, overrides=(f"background.ambient={{p={ambient},T=288.15}}",
                                              "time.max_steps=6"))
    sim = Simulation(scene, write=False)
    fluid = sim.background
    assert fluid._lim is not None                  # "auto": on under penalty
    while not sim.done():
        sim.advance()
        y = fluid.block.q[0]
        assert (y[:, 0] > 0.0).all() and (y[:, 3] > 0.0).all(), sim.step_index
    assert sim.step_index == 6
    row = sim.series_row()
    assert abs(row["budget_mass_imbalance"]) <= 1e-4 * row["budget_mass_total"]
    for q in ("momentum_x", "momentum_y"):
        assert abs(row[f"budget_{q}_imbalance"]) <= 1e-3 * row["budget_momentum_scale"]
    assert (abs(row["budget_energy_imbalance"] - row["bar_fsi_work"])
            <= 1e-4 * row["budget_energy_total"])


def test_inadmissible_and_drained_states():
    """The tests behind the source points limited by their own part, on hand-made states
    (ρ, ρu1, ρu2, ρE): ρe = E − |ρu|²/(2ρ) = 1 − 0.5 = 0.5 > 0, = 1 − 2 < 0, ρ = 0, and a NaN;
    drained: below the smaller of the unlimited state's and the lower bound (0.1 each)."""
    u = np.array([[1.0, 1.0, 0.0, 1.0], [1.0, 2.0, 0.0, 1.0], [0.0, 0.0, 0.0, 1.0],
                  [np.nan, 0.0, 0.0, 1.0]])
    assert LF.inadmissible(u).tolist() == [False, True, True, True]
    high = np.array([[1.0, 0.0, 0.0, 1.0]] * 3)
    lim = np.array([[0.5, 0.0, 0.0, 0.5], [0.05, 0.0, 0.0, 1.0], [1.0, 0.0, 0.0, 0.01]])
    bounds = np.array([[0.1, 0.1, 2.0, 2.0]] * 3)
    assert LF.drained(high, lim, bounds).tolist() == [False, True, True]
