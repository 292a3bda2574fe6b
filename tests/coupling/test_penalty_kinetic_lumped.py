"""``coupling.energy_exchange = "kinetic_lumped"`` on the free piston (benchmarks/free_piston.py),
level 1, SUPG and capturing off in the slab, the initial state projected onto the gas
(docs/verification/free_piston.md §9–§10).

The paper's ``none`` heats the gas the drag holds in the slab 4–5 × by 250 µs and stops at
257 µs; ``kinetic`` (the exchange booked at the slab's points) stopped at step 87 until the
limiter's restoration judged kept velocities right (limiter_restore.py), and now runs, but
its energy budget does not close: it drops the dissipation and the last pass's drag change
(measured at 50 µs: an imbalance of −2.32 J/m). ``kinetic_lumped`` leaves each control
point's temperature to the fluid and books the dissipation: −3.3e-3 J/m, and the gas in the
slab, which only expands, cools (152 K on the slab's mid-line, from T0 = 288.15 K).
"""

import sys
from pathlib import Path

import numpy as np
import pytest

from blastfsi.core.simulation import Simulation

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))
import free_piston  # noqa: E402

#: the sets of docs/verification/free_piston.md §9.3 ("none/none", gas_only)
SETS = {"supg_in_bodies": "none", "capturing_in_bodies": "none",
        "initial_projection": "gas_only"}
STEPS = 100   # 50 µs at level 1 (Δt = 0.4 h_s / c_s = 5e-7 s)


def _piston(exchange: str) -> Simulation:
    case = free_piston.CASES["piston"]
    scene = free_piston.scene(case, "penalty", 1, 1e-4, "face",
                              {**SETS, "energy_exchange": exchange})
    return Simulation(scene, write=False)


def _mid_line_temperature(sim: Simulation) -> float:
    """The mean T on the slab's mid-line, between its faces (as the benchmark's series)."""
    slab = sim.solids["slab"]
    x = slab.positions()[:, 0]
    height = 8 * 0.0025                                   # the channel at level 1
    line = np.column_stack([np.linspace(x.min(), x.max(), 17)[1:-1], np.full(15, height / 2)])
    return float(np.mean(sim.background.probe("T", line)))


def _run(exchange: str) -> Simulation:
    sim = _piston(exchange)
    while sim.step_index < STEPS:
        sim.advance()                                      # check() after every step
    return sim


@pytest.mark.slow
def test_the_lumped_exchange_closes_the_budget_and_leaves_the_held_gas_unheated():
    lumped, kinetic = _run("kinetic_lumped"), _run("kinetic")
    imbalance = {name: sim.series_row()["budget_energy_imbalance"]
                 for name, sim in (("lumped", lumped), ("kinetic", kinetic))}
    assert abs(imbalance["kinetic"]) > 1.0                 # measured −2.32 J/m
    assert abs(imbalance["lumped"]) < 0.01 * abs(imbalance["kinetic"])  # measured −3.3e-3
    # not heated: below T0 (the held gas expands), and far from 0 K
    assert 100.0 < _mid_line_temperature(lumped) < free_piston.T0
