"""The penalty's energy exchange: the fluid's total energy receives exactly the drag's power.

A steel plate moving at 40 m/s through air at rest, 100 steps (5 µs): the drag slows it, and
W = Σ Δt f·v^s (``plate_fsi_work``, about −1.09 J/m here; the plate's kinetic + strain energy
changes by −1.093) is the work the gas does on it. The walls are slip walls, so the gas's total
energy can change only through the coupling: by −W with ``conservative`` up to what the last
corrector pass leaves (its update changes the stiff drag, and so the plate's momentum, but the
energy row saw the evaluated drag: 16 % of W with 3 passes, 1.1 % with 6), not at all in the
paper's momentum-only form (the solid's loss then vanishes from the system's budget).
Numbers: docs/verification/coupling.md §7. The fluid's bound-preserving limiter is on ("auto")
and leaves the drag's points to it (docs/verification/fluid.md §5).
"""

import attrs
import pytest

from blastfsi.core.errors import SceneError
from blastfsi.core.integrator import GeneralizedAlpha
from blastfsi.core.simulation import Simulation
from blastfsi.tools.scenes import plate_scene


def _energy_change_and_work(exchange: str, passes: int = 3, limiter="auto",
                            dissipated: list | None = None) -> tuple[float, float, float]:
    scene = plate_scene({"type": "penalty", "energy_exchange": exchange},
                        velocity=(40.0, 0.0), end=100 * 5e-8,
                        fluid_extra={"stabilization": {"limiter": limiter}})
    scene = attrs.evolve(scene, time=attrs.evolve(scene.time, passes=passes))
    sim = Simulation(scene, write=False)
    assert (sim.background._lim is not None) == (limiter is not False)
    start = sim.series_row()["fluid_energy"]
    sim.run()
    row = sim.series_row()
    if dissipated is not None:
        dissipated.append(sim.system.dissipated.total[0])
    return row["fluid_energy"] - start, row["plate_fsi_work"], row["budget_energy_imbalance"]


def test_with_the_exchange_the_gas_gets_the_work_the_plate_loses():
    change, work, imbalance = _energy_change_and_work("conservative")
    assert work < -0.5                               # the drag did slow the plate
    # 3 passes: measured 0.924 against 1.098 (the last pass's drag change is not in the energy)
    assert change == pytest.approx(-work, rel=0.2)
    _, _, paper_imbalance = _energy_change_and_work("none")
    assert abs(imbalance) < 0.25 * abs(paper_imbalance)  # measured 0.175 against 1.094 J/m


@pytest.mark.slow
def test_the_conservative_exchange_closes_with_the_corrector():
    """What ``conservative`` leaves is the corrector's: 6 passes, measured 1.045 against 1.056
    J/m (1.1 %; 16 % with 3)."""
    change, work, _ = _energy_change_and_work("conservative", passes=6)
    assert change == pytest.approx(-work, rel=0.03)


@pytest.mark.slow
@pytest.mark.parametrize("exchange", ["conservative", "kinetic"])
def test_the_limiter_leaves_the_exchange_alone(exchange):
    """Limited at the drag's points, the corrector's transient turned the drag work from −1.098
    into +3971 J/m (conservative) and −518 (kinetic); left to the source, limiter on and off
    agree (measured: bit for bit, the limiter never acts; the issue asks for 1 %)."""
    on = _energy_change_and_work(exchange, limiter=True)
    off = _energy_change_and_work(exchange, limiter=False)
    assert on == pytest.approx(off, rel=0.01)


def test_the_papers_form_leaves_the_gas_energy_unchanged():
    change, work, imbalance = _energy_change_and_work("none")
    assert abs(change) < 0.002 * abs(work)           # measured 0.0007 against 1.09 J/m
    assert imbalance == pytest.approx(work, rel=0.2)  # the missing work is the imbalance


def test_exchange_with_a_background_without_an_energy_equation_is_refused():
    from blastfsi.coupling.config import PenaltyConfig
    from blastfsi.coupling.penalty import PenaltySystem

    with pytest.raises(SceneError, match="no energy equation"):
        PenaltySystem.__init__(PenaltySystem.__new__(PenaltySystem),
                               PenaltyConfig(energy_exchange="conservative"), _Stub(), [],
                               _Stub.levels)


class _Stub:
    """The least of a background that ``CoupledSystem`` needs before the energy check."""

    energy_row = None
    velocity_components = (1, 2)
    momentum_rows = (1, 2)
    dim = 2
    levels = GeneralizedAlpha().levels


def test_the_kinetic_form_gives_the_gas_its_kinetic_energy_but_not_the_dissipation():
    """``kinetic`` adds −Σ Δt f·v^f, ``conservative`` −Σ Δt f·v^s: they differ by the drag's
    dissipation Σ Δt C|v^f − v^s|² V > 0, and the gas, set moving by the plate, gains energy."""
    kinetic, _, _ = _energy_change_and_work("kinetic")
    conservative, _, _ = _energy_change_and_work("conservative")
    assert 0.0 < kinetic < conservative


def test_the_lumped_kinetic_form_books_the_dissipation_and_closes_the_budget():
    """``kinetic_lumped`` gives each control point the kinetic energy of the momentum the drag
    gives it (its implicit change included), so the gas gets the plate's loss less the drag's
    dissipation D = Σ Δt C|v^f − v^s|² V, which leaves the system and is booked back into the
    budget's energy total. Measured (3 passes): the gas gains 1.0495 J/m of the plate's 1.0874,
    D = 0.0432, the budget's imbalance 0.0045 J/m (0.4 % of the work; ``kinetic``, which books
    the same exchange at the plate's points without the tangent: −0.185, 17 %)."""
    booked = []
    change, work, imbalance = _energy_change_and_work("kinetic_lumped", dissipated=booked)
    assert work < -0.5                                # the drag did slow the plate
    # D > 0 and the gas's gain is the plate's loss less D: the two books agree to 15 % of D
    assert booked[0] > 0.0
    assert change == pytest.approx(-work - booked[0], abs=0.15 * booked[0])
    assert abs(imbalance) < 0.01 * abs(work)
    _, _, kinetic_imbalance = _energy_change_and_work("kinetic")
    assert abs(imbalance) < 0.1 * abs(kinetic_imbalance)


def test_the_lumped_kinetic_form_is_refused_with_body_sub_steps():
    """Its dissipation is booked at the fluid's step; multi-rate bodies would escape it."""
    scene = plate_scene({"type": "penalty", "energy_exchange": "kinetic_lumped"},
                        end=4 * 5e-8)
    # the scene refuses it (so ``blastfsi check`` does: tests/core/test_scene_checks.py), and
    # the penalty system by the same rule when it is built
    with pytest.raises(SceneError, match="coupling.energy_exchange.*kinetic_lumped"):
        attrs.evolve(scene, time=attrs.evolve(scene.time, solid_substeps=2))
    with pytest.raises(SceneError, match="coupling.energy_exchange.*kinetic_lumped"):
        scene.coupling.config.check_substeps(2)
    scene.coupling.config.check_substeps(1)
