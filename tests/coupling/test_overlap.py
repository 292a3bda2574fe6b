"""Overlapping the fluid's residual with the solids' forces changes no number.

The two sides read only their own unknowns, so a run with ``coupling.overlap`` gives the
bit-identical state of one without: a race (a side reading what the other writes) or a changed
order of summation would show here as a difference in the last bits.
"""

import numba
import numpy as np
import pytest

from blastfsi.core.overlap import Overlap
from blastfsi.core.simulation import Simulation
from blastfsi.tools.scenes import plate_scene

needs_two_threads = pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2,
                                       reason="overlap needs 2 numba threads")


@needs_two_threads
@pytest.mark.parametrize("coupling", [{"type": "strong"}, {"type": "penalty"},
                                      {"type": "damaged_penalty"}],
                         ids=["strong", "penalty", "damaged_penalty"])
def test_overlapped_run_is_bit_identical_to_the_serial_one(coupling):
    damage = {"type": "brittle", "sigma_cr": 1e6} if "damaged" in coupling["type"] else None
    states = []
    for overlap in (False, True):
        scene = plate_scene({**coupling, "overlap": overlap}, velocity=(40.0, 5.0),
                            end=30 * 5e-8, damage=damage)
        sim = Simulation(scene, write=False)
        assert sim.system.overlap.enabled == overlap
        states.append(sim.run().state_dict())
        if damage is not None:  # the damaged weights are exercised: most points broke
            assert np.mean(sim.solids["plate"].damage() > 0) > 0.5
    serial, overlapped = states
    assert serial.keys() == overlapped.keys()
    for key in serial:
        assert np.array_equal(np.asarray(serial[key]), np.asarray(overlapped[key])), key


@needs_two_threads
def test_overlap_shares_the_threads_and_gives_them_back():
    numba.set_num_threads(2)
    overlap = Overlap()
    pending = overlap.submit(numba.get_num_threads)
    assert numba.get_num_threads() == 1     # the caller's half while the worker runs
    assert overlap.finish(pending) == 1     # the worker's half
    assert numba.get_num_threads() == 2     # restored
    overlap.close()


@needs_two_threads
def test_a_failure_on_the_worker_is_raised_in_the_caller():
    overlap = Overlap()

    def fail():
        raise ValueError("fluid kernel failed")

    pending = overlap.submit(fail)
    with pytest.raises(ValueError, match="fluid kernel failed"):
        overlap.finish(pending)
    assert numba.get_num_threads() == overlap.threads
    overlap.close()


def test_disabled_overlap_runs_in_the_caller():
    import threading

    overlap = Overlap(enabled=False)
    assert not overlap.enabled
    assert overlap.finish(overlap.submit(threading.get_ident)) == threading.get_ident()
