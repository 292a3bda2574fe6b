"""The strong free piston (benchmarks/free_piston.py, ``fictitious_state = "extend"``): the slab's
velocity against the closed form, early, where the lean of the covered points decides how much of
the gas's push reaches it (docs/verification/free_piston.md §8.4). Slow: 160 steps at level 1."""

import pathlib
import sys

import numpy as np
import pytest

from blastfsi.core.simulation import Simulation

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "benchmarks"))
import free_piston as fp  # noqa: E402

STEPS = 160  # 80 µs at level 1 (Δt = 0.5 µs): past the first crossings of control points


@pytest.mark.slow
def test_the_slab_gets_the_closed_form_s_push_at_level_1():
    case = fp.CASES["piston"]
    options = {"capturing_in_bodies": "none", "fictitious_state": "extend"}
    sim = Simulation(fp.scene(case, "strong", 1, 1e-4, "face", options,
                              {"stabilization": {"limiter": True}}), write=False)
    while sim.step_index < STEPS:
        sim.advance()
    slab = sim.solids["slab"]
    u = float(slab.masses @ slab.block.q[1][:, 0] / slab.masses.sum())
    u_closed = fp.reference(case, [sim.t], 1e-4)[0][0]  # scipy's ODE of the simple waves
    # measured at 80 µs: −1.08 % with the lean that holds the face's supports in the gas state,
    # −2.02 % with session 9's (the face 3 % low as it neared each control point); 1.5 % lies
    # between them, so this fails on the latter
    assert abs(u / u_closed - 1.0) < 0.015, u / u_closed - 1.0
    assert np.isfinite(sim.background.block.q[0]).all()
