"""``coupling.energy_exchange = "kinetic_lumped"`` on the free piston (benchmarks/free_piston.py),
where the other exchanges fail: level 1, SUPG and capturing off in the slab, the initial state
projected onto the gas (docs/verification/free_piston.md §9–§10).

``kinetic`` stopped at step 87 (43.5 µs: p < 0 at a source point inside the slab), and the
paper's ``none`` heats the gas the drag holds in the slab 4–5 × by 250 µs and stops at 257 µs.
With ``kinetic_lumped`` the drag leaves each control point's temperature to the fluid: the
run goes on, and the gas in the slab, which only expands, cools (measured at 50 µs: 156 K on
the slab's mid-line, from T0 = 288.15 K).
"""

import sys
from pathlib import Path

import numpy as np
import pytest

from blastfsi.core.errors import InstabilityError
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


@pytest.mark.slow
def test_the_kinetic_exchange_stops_where_the_lumped_one_runs():
    sim = _piston("kinetic")
    with pytest.raises(InstabilityError):
        while sim.step_index < STEPS:
            sim.advance()
    assert sim.step_index < STEPS                          # measured: step 87
    sim = _piston("kinetic_lumped")
    while sim.step_index < STEPS:
        sim.advance()                                      # check() after every step
    # not heated: below T0 (the held gas expands), and far from 0 K
    assert 100.0 < _mid_line_temperature(sim) < free_piston.T0
