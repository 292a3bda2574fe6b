"""A free body's momentum change equals its integrated coupling force, read from the run's files.

``<body>_fsi_impulse_*`` is the coupling force the step applies (the last pass's evaluation
completed with that pass's update) integrated with the integrator's generalized-α weights
(``coupling/base.py``). A free PD body's internal forces sum to zero, so Σ m Δv must equal that
impulse to round-off. Before the fix the column was Σ Δt × the last evaluation's force: 20 %
above the plate's momentum in this scene (0.01154 against 0.00952 kg m/s per m after 100 steps,
penalty; strong alike), because the stiff drag's last update is O(1).
"""

import numpy as np
import pytest

from blastfsi.core.outputs import read_series
from blastfsi.core.simulation import Simulation
from blastfsi.tools.scenes import blast_plate_scene

STEPS, DT = 40, 4e-8   # 1.6 µs: the charge's blast reaches and pushes the plate


@pytest.mark.parametrize("coupling", [{"type": "strong"}, {"type": "penalty"},
                                      {"type": "penalty", "energy_exchange": "kinetic"}],
                         ids=["strong", "penalty", "penalty-kinetic"])
def test_free_body_momentum_change_equals_its_fsi_impulse_in_the_files(tmp_path, coupling):
    # launched at (5, 1) m/s, so the momentum change differs from the final momentum
    scene = blast_plate_scene(coupling, dt=DT, steps=STEPS, velocity=(5.0, 1.0))
    Simulation(scene, run_dir=tmp_path).run()
    series = read_series(tmp_path)
    for axis in "xy":
        change = series[f"plate_momentum_{axis}"] - series[f"plate_momentum_{axis}"][0]
        impulse = series[f"plate_fsi_impulse_{axis}"]
        scale = np.abs(series["plate_fsi_impulse_x"]).max()
        # the blast has pushed the plate: the x impulse is no round-off (measured 2.2e-3)
        assert scale > 1e-4
        # round-off of STEPS steps of sums over the plate's 60 points (1e-16 each)
        assert np.abs(change - impulse).max() <= 1e-12 * scale, axis
