"""Checkpoint/restart of coupled runs (fluid + PD solid + coupling) is bit-identical."""

import attrs
import numpy as np
import pytest

from blastfsi.core.simulation import Simulation
from blastfsi.tools.scenes import plate_scene


@pytest.mark.parametrize("coupling", [{"type": "strong"}, {"type": "penalty"}],
                         ids=["strong", "penalty"])
def test_coupled_restart_is_bit_identical(tmp_path, coupling):
    scene = plate_scene(coupling, velocity=(5.0, 1.0), dt=5e-8, end=20 * 5e-8)
    straight = Simulation(scene, write=False).run()
    out = attrs.evolve(scene.output, fields=False, checkpoint_every=7)
    first = attrs.evolve(scene, output=out, time=attrs.evolve(scene.time, max_steps=9))
    Simulation(first, run_dir=tmp_path).run()
    resumed = Simulation(attrs.evolve(scene, output=out), run_dir=tmp_path)
    resumed.restore()
    assert resumed.step_index == 9
    resumed.run()
    a, b = straight.state_dict(), resumed.state_dict()
    assert a.keys() == b.keys()
    for key in a:
        assert np.array_equal(np.asarray(a[key]), np.asarray(b[key])), key
