"""The RKPM solid inside a scene run by the core driver (examples/rkpm_plate_impact.toml)."""

import pathlib

import numpy as np

from blastfsi.core.scene import Scene
from blastfsi.core.simulation import Simulation

EXAMPLE = pathlib.Path(__file__).resolve().parents[3] / "examples" / "rkpm_plate_impact.toml"


def test_plate_impact_scene_runs_and_the_wave_arrives_at_c_p():
    scene = Scene.from_toml(EXAMPLE)
    sim = Simulation(scene, write=False)
    sim.run()
    solid = sim.solids["plate"]
    v = solid.block.q[1][:, 0]
    X = solid.reference_positions
    # after t = 4 µs the front has travelled c_p t = 5875 m/s × 4e-6 s = 23.5 mm
    # (c_p² = E(1 − ν)/((1 + ν)(1 − 2ν))/ρ); behind it the particle velocity is near 5 m/s,
    # well ahead of it (x > 32 mm) the plate is at rest up to the dispersive precursor of the
    # discretisation (measured: max 0.13 m/s = 2.5% of the impact speed, column means ≤ 0.02)
    behind = (X[:, 0] > 0.004) & (X[:, 0] < 0.016)
    ahead = X[:, 0] > 0.032
    assert np.all(np.isfinite(v))
    assert np.mean(v[behind]) > 3.5
    assert np.max(np.abs(v[ahead])) < 0.05 * 5.0
    assert abs(np.mean(v[ahead])) < 0.01 * 5.0
