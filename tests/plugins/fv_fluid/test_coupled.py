"""The FV fluid under the couplings: the momentum budget of the blast-loaded free plate (the
scene of tests/coupling/test_momentum_budget.py, its IGA background swapped for the FV fluid on
the same box, one cell per element)."""

import pathlib
import sys

import attrs
import numpy as np
import pytest

from blastfsi.core.scene import ComponentSpec
from blastfsi.core.simulation import Simulation
from blastfsi.tools.scenes import blast_plate_scene

ROOT = pathlib.Path(__file__).resolve().parents[3]
sys.path.insert(0, str(ROOT / "benchmarks"))
import fluid_problems as fp  # noqa: E402

STEPS, DT = 300, 4e-8          # 12 µs: the blast reaches the left wall (test_momentum_budget)


def fv_blast_scene(coupling: dict, passes: int = 3):
    scene = blast_plate_scene(coupling, dt=DT, steps=STEPS, passes=passes)
    return attrs.evolve(scene, background=ComponentSpec("fv_fluid",
                                                        fp.as_fv(scene.background.config)))


@pytest.fixture(scope="module", params=[
    pytest.param({"type": "penalty"}, id="penalty"),
    # measured 3.8e-11 per step (docs/verification/fv_fluid.md §3); slow to keep the default
    # run short
    pytest.param({"type": "strong", "subtract_fluid": True}, id="strong",
                 marks=pytest.mark.slow)])
def history(request):
    sim = Simulation(fv_blast_scene(request.param), write=False)
    rows = []
    while not sim.done():
        sim.advance()
        rows.append(sim.system.integrals())
    return request.param["type"], {k: np.array([r[k] for r in rows]) for k in rows[-1]}


def test_momentum_budget_to_1e6_per_step(history):
    name, h = history
    assert h["plate_momentum_x"][-1] > 1e-4          # the blast has pushed the plate
    boundary = h["budget_momentum_x_boundary"][-1]
    assert abs(boundary) > 1e-3 * h["budget_momentum_scale"][-1]   # the walls' impulse matters
    per_step = np.abs(h["budget_momentum_x_step_imbalance"]) / h["budget_momentum_scale"]
    # issue #18 (as issue #5 for the IGA fluid): within 1e-6 relative per step
    assert per_step.max() <= 1e-6, f"{name}: largest per-step imbalance {per_step.max():.2e}"


def test_mass_budget_is_closed_to_round_off(history):
    name, h = history
    # finite volumes conserve mass exactly and nothing crosses a slip wall or the coupling
    per_step = np.abs(h["budget_mass_step_imbalance"]) / h["budget_mass_total"][0]
    assert per_step.max() <= 1e-13, f"{name}: {per_step.max():.2e}"
