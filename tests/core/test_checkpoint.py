"""Checkpoint/restart gives the bit-identical state of an uninterrupted run."""

import json

import numpy as np
import pytest

from blastfsi.core.errors import CheckpointError
from blastfsi.core.odes import FirstOrderODE, SecondOrderODE
from blastfsi.core.outputs import read_checkpoint, read_series
from blastfsi.core.scene import OutputConfig, TimeConfig
from blastfsi.core.simulation import Simulation

SYSTEMS = {
    "first_order": lambda: FirstOrderODE([[0.0, -3.0], [3.0, -0.1]], [1.0, 0.5]),
    "second_order": lambda: SecondOrderODE([1.0, 2.0], [0.1, 0.0], [4.0, 9.0], [1.0, -1.0],
                                           [0.0, 0.3]),
}


@pytest.mark.parametrize("kind", sorted(SYSTEMS))
def test_restart_is_bit_identical(tmp_path, kind):
    time = TimeConfig(end=1.0, dt=0.01)
    straight = Simulation.for_system(SYSTEMS[kind](), time, write=False).run()

    out = OutputConfig(checkpoint_every=37, fields=False)
    first = Simulation.for_system(SYSTEMS[kind](), TimeConfig(end=1.0, dt=0.01, max_steps=60),
                                  out, run_dir=tmp_path / "run")
    first.run()
    resumed = Simulation.for_system(SYSTEMS[kind](), time, out, run_dir=tmp_path / "run")
    resumed.restore()  # newest checkpoint: step 60 (written at the max_steps stop)
    assert resumed.step_index == 60
    resumed.run()
    for a, b in zip(straight.system.blocks[0].q, resumed.system.blocks[0].q):
        assert np.array_equal(a, b)  # bit-identical, not merely close
    series = read_series(tmp_path / "run")
    assert np.array_equal(series["step"], np.arange(101))  # no row lost or duplicated


def test_checkpoint_is_atomic_and_checked(tmp_path):
    sim = Simulation.for_system(SYSTEMS["first_order"](), TimeConfig(end=0.1, dt=0.01),
                                OutputConfig(fields=False), run_dir=tmp_path)
    path = sim.checkpoint()
    assert not list(path.parent.glob("*.tmp"))
    state, step, t, _ = read_checkpoint(path)
    assert step == 0 and t == 0.0 and np.array_equal(state["q0"], [[1.0, 0.5]])
    bad = tmp_path / "bad.h5"
    bad.write_bytes(b"not hdf5")
    with pytest.raises(CheckpointError, match="bad.h5"):
        read_checkpoint(bad)


def test_a_snapshot_due_at_the_end_is_written_once(tmp_path):
    import meshio

    from blastfsi.core.scene import Scene

    dt = 1e-5
    scene = Scene.from_dict({"name": "box", "background": {"type": "iga_fluid", "upper": [1, 1],
                                                          "elements": [4, 4]},
                             "time": {"end": 3 * dt, "dt": dt},
                             "output": {"fields_at": [3 * dt]}})
    Simulation(scene, run_dir=tmp_path / "run").run()
    with meshio.xdmf.TimeSeriesReader(str(tmp_path / "run" / "fields" / "background.xdmf")) as r:
        r.read_points_cells()
        times = [r.read_data(k)[0] for k in range(r.num_steps)]
    assert times == pytest.approx([0.0, 3 * dt])  # the start and the end, the end once
    record = json.loads((tmp_path / "run" / "run.json").read_text())
    assert record["status"] == "done" and record["steps"] == 3
    assert 50 < record["peak_rss_mib"] < 4096     # an interpreter with numpy, numba and scipy


def test_a_restarted_run_reports_the_wall_time_and_memory_of_all_its_segments(tmp_path):
    """run.json of a resumed run sums the wall time of its segments and keeps the largest peak
    memory: the first segment's record is planted in its checkpoint (1000 s, 5000 MiB, values
    no real segment of this toy system reaches), so only a restart that reads it passes."""
    import h5py

    out = OutputConfig(checkpoint_every=10, fields=False)
    first = Simulation.for_system(SYSTEMS["first_order"](),
                                  TimeConfig(end=1.0, dt=0.01, max_steps=20), out,
                                  run_dir=tmp_path)
    first.run()
    path = tmp_path / "checkpoints" / "ckpt_00000020.h5"
    assert 0 < json.loads(h5py.File(path, "r").attrs["run_record"])["wall_time_s"]
    with h5py.File(path, "r+") as f:
        f.attrs["run_record"] = json.dumps({"wall_time_s": 1000.0, "peak_rss_mib": 5000.0,
                                            "segments": 1})
    resumed = Simulation.for_system(SYSTEMS["first_order"](), TimeConfig(end=1.0, dt=0.01),
                                    out, run_dir=tmp_path)
    resumed.restore()
    resumed.run()
    record = json.loads((tmp_path / "run.json").read_text())
    assert record["status"] == "done" and record["steps"] == 100 and record["segments"] == 2
    assert 1000.0 < record["wall_time_s"] < 1000.0 + 60.0  # 80 toy steps take well under 60 s
    assert record["peak_rss_mib"] == 5000.0


def test_resuming_a_finished_run_adds_no_segment(tmp_path):
    """A run resumed at its end (as a study does with a run that ``blastfsi run`` finished)
    takes no step, so its record keeps the segments it had; one more step makes a new one."""
    out = OutputConfig(checkpoint_every=10, fields=False)

    def segment(end_steps):
        sim = Simulation.for_system(SYSTEMS["first_order"](),
                                    TimeConfig(end=1.0, dt=0.01, max_steps=end_steps), out,
                                    run_dir=tmp_path)
        if (tmp_path / "checkpoints").exists():
            sim.restore()
        sim.run()
        return json.loads((tmp_path / "run.json").read_text())

    assert segment(20)["segments"] == 1
    adopted = segment(20)                  # resumed at step 20 with nothing left to do
    assert adopted["steps"] == 20 and adopted["segments"] == 1
    resumed = segment(30)
    assert resumed["steps"] == 30 and resumed["segments"] == 2


class _SingularInPassTwo(SecondOrderODE):
    """Three independent oscillators whose residual turns non-finite at node 1 in the second pass
    of step 5; its check names the first non-finite node, as a participant's does."""

    def __init__(self):
        super().__init__([1.0, 2.0, 3.0], [0.0] * 3, [4.0, 9.0, 16.0], [1.0] * 3, [0.0] * 3)
        self.steps = self.passes = 0
        self.spread = False

    def begin_step(self, t, dt):
        self.steps += 1
        self.passes = 0

    def evaluate(self, t, dt):
        tangents = super().evaluate(t, dt)
        self.passes += 1
        if self.steps == 5 and self.passes == 2:
            self.block.residual[1] = np.nan
        if self.spread:  # what a coupled pass does with a NaN: it reaches every unknown
            self.block.residual[...] = np.nan
        return tangents

    def after_pass(self, t, dt):
        self.spread = not np.isfinite(self.block.q[0]).all()

    def check(self, step, t, dt):
        from blastfsi.core.errors import InstabilityError

        bad = np.flatnonzero(~np.isfinite(self.block.q[0][:, 0]))
        if bad.size:
            raise InstabilityError("non-finite state", step=step, time=t, dt=dt,
                                   where=f"node {bad[0]}")


def test_a_non_finite_increment_stops_the_step_where_it_first_appears():
    """Without the per-pass check the third pass would spread the NaN to every node and the
    step's check would name node 0; with it the run stops in pass 2 at node 1."""
    from blastfsi.core.errors import InstabilityError

    sim = Simulation.for_system(_SingularInPassTwo(), TimeConfig(end=1.0, dt=0.01), write=False)
    with pytest.raises(InstabilityError) as err:
        sim.run()
    assert err.value.step == 5 and err.value.where == "node 1"
    assert "first in corrector pass 2" in str(err.value)
