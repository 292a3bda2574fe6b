"""Checkpoint/restart of coupled runs (fluid + PD solid + coupling) is bit-identical."""

import attrs
import numpy as np
import pytest

from blastfsi.core.simulation import Simulation
from blastfsi.tools.scenes import plate_scene


def _substeps(scene, n):
    """The scene with its fluid at n × its dt and the bodies in n sub-steps (multi-rate)."""
    return attrs.evolve(scene, time=attrs.evolve(scene.time, dt=scene.time.dt * n,
                                                 solid_substeps=n))


@pytest.mark.parametrize("coupling, substeps", [({"type": "strong"}, 1),
                                                ({"type": "penalty"}, 1),
                                                ({"type": "penalty"}, 2),
                                                ({"type": "penalty",
                                                  "energy_exchange": "kinetic_lumped"}, 1)],
                         ids=["strong", "penalty", "penalty-multirate",
                              "penalty-kinetic-lumped"])
def test_coupled_restart_is_bit_identical(tmp_path, coupling, substeps):
    scene = plate_scene(coupling, velocity=(5.0, 1.0), dt=5e-8, end=20 * 5e-8)
    if substeps > 1:
        scene = _substeps(scene, substeps)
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
    # the multi-rate system's own history is in the checkpoint (coupling/multirate.py)
    assert any(key.endswith("multirate/stand_in_rate") for key in a) == (substeps > 1)
    for key in a:
        assert np.array_equal(np.asarray(a[key]), np.asarray(b[key])), key
