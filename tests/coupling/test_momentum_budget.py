"""Momentum budget of a blast-loaded free plate in a closed box (issue #5's acceptance point).

A 20-bar, 1000 K charge beside a free steel-like plate in a closed 80 × 40 mm box; in 12 µs the
blast pushes the plate and reaches the left wall (its load doubles). The total momentum of fluid
and plate must change in each step only by the boundary impulse: the walls' force
(``IGAFluid.boundary_rates``: the constrained rows' reaction, completed with the last pass's
update, less the flux through the side) integrated with the integrator's generalized-α weights
(``core/budget.py``). The scale of "relative" is Σ|ρu| dV + Σ m|v|, the gross momentum the blast
has created (the net x-momentum of a closed box is no scale: it starts at zero and the walls
take it back). Numbers and the study behind them: docs/verification/coupling.md §5.
"""

import attrs
import numpy as np
import pytest

from blastfsi.core.simulation import Simulation
from blastfsi.tools.scenes import blast_plate_scene

STEPS, DT = 300, 4e-8          # 12 µs: the blast reaches the left wall
AMBIENT_WALL_FORCE = 101325.0 * 0.04   # ambient pressure × the wall's height [N/m]
COLUMNS = ("budget_momentum_x_step_imbalance", "budget_momentum_x_step_corrector",
           "budget_momentum_x_imbalance", "budget_momentum_x_boundary",
           "budget_momentum_x_total", "budget_momentum_scale", "fluid_left_force_x",
           "plate_momentum_x", "budget_mass_step_imbalance", "budget_mass_total")


def budget_history(scene) -> dict[str, np.ndarray]:
    sim = Simulation(scene, write=False)
    rows = []
    while not sim.done():
        sim.advance()
        rows.append(sim.system.integrals())
    return {k: np.array([r.get(k, np.nan) for r in rows]) for k in COLUMNS}


def blast_scene(coupling):
    return blast_plate_scene(coupling, dt=DT, steps=STEPS)


@pytest.fixture(scope="module", params=["penalty", "strong"])
def coupled(request):
    return request.param, budget_history(blast_scene({"type": request.param}))


def test_total_momentum_changes_only_by_the_boundary_impulse(coupled):
    name, h = coupled
    assert h["plate_momentum_x"][-1] > 1e-4   # the blast has pushed the plate (+x) [kg m/s /m]
    # the blast has reached the left wall: its load rose above the ambient p L by half
    assert h["fluid_left_force_x"].max() > 1.5 * AMBIENT_WALL_FORCE
    boundary = h["budget_momentum_x_boundary"][-1]
    assert abs(boundary) > 1e-3 * h["budget_momentum_scale"][-1]  # the walls' impulse matters
    per_step = np.abs(h["budget_momentum_x_step_imbalance"]) / h["budget_momentum_scale"]
    # Issue #5: within 1e-6 relative per step. Measured (3 passes, docs/verification/coupling.md
    # §5): largest 3.0e-7 (penalty) and 4.1e-7 (strong), at the first step; 6.6e-8 after it.
    assert per_step.max() <= 1e-6, f"{name}: largest per-step imbalance {per_step.max():.2e}"
    # over the run: measured 2.0e-6 (penalty) and 1.8e-6 (strong) against a boundary impulse
    # of 9.5e-3 kg m/s per m; without the walls the budget would miss all of it
    assert abs(h["budget_momentum_x_imbalance"][-1]) < 1e-3 * abs(boundary)


def test_coupled_mass_budget_is_closed(coupled):
    name, h = coupled
    # no mass crosses a slip wall or the coupling; the fluid's continuity rows keep ∫ρ to the
    # corrector remainder and quadrature defect (measured 2.6e-10 per step, coupling.md §5)
    per_step = np.abs(h["budget_mass_step_imbalance"]) / h["budget_mass_total"][0]
    assert per_step.max() <= 1e-9, f"{name}: {per_step.max():.2e}"


def test_imbalance_is_the_corrector_remainder_and_falls_with_the_step():
    """Fluid alone: the imbalance less the quadrature defect (what the last pass's linearised
    update misses) falls like Δt² per step, over the second half of an 8 µs run."""
    late = {}
    for dt in (4e-8, 2e-8):
        scene = attrs.evolve(blast_scene(None), time=attrs.evolve(
            blast_scene(None).time, dt=dt, end=8e-6))
        h = budget_history(scene)
        tail = slice(len(h["budget_momentum_scale"]) // 2, None)
        late[dt] = np.max(np.abs(h["budget_momentum_x_step_corrector"][tail])
                          / h["budget_momentum_scale"][tail])
    # second order in the step (the update's linearisation error): measured 2.2e-8 and 5.6e-9,
    # ratio 4.0 (coupling.md §5); a first-order remainder would give 2
    assert late[4e-8] > 3.0 * late[2e-8], late
