"""A run directory belongs to one run (issue #13 items 2 and 4): a second run is refused, an
overwrite removes only a run's outputs, a restart may not change the scene, stale temporary
files go, and a full disk or a read-only directory ends in one line with the records written."""

import errno
import json
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from blastfsi.core.config import holds_default
from blastfsi.core.errors import CheckpointError, OutputError, RunDirectoryError
from blastfsi.core.outputs import SeriesWriter, read_series
from blastfsi.core.rundir import RESERVE_BYTES, restart_differences
from blastfsi.core.scene import OutputConfig, Scene, TimeConfig
from blastfsi.core.simulation import Simulation
from blastfsi.tools.cli import main

from .runs import BOX_TOML, fluid_box, oscillator, scene

OUT = OutputConfig(fields=False, checkpoint_every=10)


def ode_run(run_dir, steps, **kw):
    return Simulation.for_system(oscillator(), TimeConfig(end=1.0, dt=0.01, max_steps=steps),
                                 OUT, run_dir=run_dir, **kw)


def test_a_second_run_into_a_run_directory_is_refused(tmp_path, capsys):
    ode_run(tmp_path, 20).run()
    before = read_series(tmp_path)
    with pytest.raises(RunDirectoryError, match="--restart.*--overwrite"):
        ode_run(tmp_path, 5).run()
    assert np.array_equal(read_series(tmp_path)["step"], before["step"])  # untouched
    toml = tmp_path.parent / "box.toml"
    toml.write_text(BOX_TOML)
    assert main(["run", str(toml), "-o", str(tmp_path), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "already holds a run" in err


def test_overwrite_removes_a_run_and_nothing_else(tmp_path):
    ode_run(tmp_path, 20).run()
    ode_run(tmp_path, 5, overwrite=True).run()
    assert sorted(p.name for p in (tmp_path / "checkpoints").iterdir()) == ["ckpt_00000005.h5"]
    assert np.array_equal(read_series(tmp_path)["step"], np.arange(6))
    (tmp_path / "thesis.tex").write_text("not a run's")
    with pytest.raises(RunDirectoryError, match="thesis.tex"):
        ode_run(tmp_path, 5, overwrite=True).run()
    assert (tmp_path / "thesis.tex").exists() and (tmp_path / "run.json").exists()


def test_an_old_checkpoint_never_reaches_a_new_run(tmp_path):
    """The old code kept run A's step-20 checkpoint beside run B's: --restart took A's."""
    ode_run(tmp_path, 20).run()
    ode_run(tmp_path, 5, overwrite=True).run()
    resumed = ode_run(tmp_path, 8)
    resumed.resume()
    assert resumed.step_index == 5


def test_a_restart_that_changes_the_physics_is_refused_naming_the_keys(tmp_path):
    data = fluid_box(max_steps=3)
    data["output"]["checkpoint_every"] = 3
    Simulation(scene(data), run_dir=tmp_path).run()
    changed = scene(data, "background.ambient.p=2e5", "time.safety=0.4", "time.max_steps=5")
    with pytest.raises(RunDirectoryError) as err:
        Simulation(changed, run_dir=tmp_path).resume()
    assert "background.ambient.p, time.safety" in str(err.value)
    # output settings, how far to run and the limits it is checked against may change
    fine = scene(data, "output.series_every=2", "time.end=2e-4", "time.max_steps=5",
                 "limits.memory_fraction=0.4", "limits.max_steps=100")
    sim = Simulation(fine, run_dir=tmp_path)
    assert sim.resume() and sim.step_index == 3
    # time.check_every only with the explicit flag (it decides no number: rundir.SAFE_CHANGES)
    checks = scene(data, "time.check_every=2")
    with pytest.raises(RunDirectoryError, match="time.check_every"):
        Simulation(checks, run_dir=tmp_path).resume()
    assert Simulation(checks, run_dir=tmp_path).resume(allow_safe_changes=True)


def test_restart_differences_name_bodies_by_name():
    stored = {"bodies": [{"name": "bar", "material": {"density": 2700.0}}],
              "coupling": {"beta": 1.0}, "output": {"series_every": 1}}
    current = {"bodies": [{"name": "bar", "material": {"density": 27.0}}],
               "coupling": {"beta": 9.0}, "output": {"series_every": 5}}
    assert restart_differences(stored, current) == ["bodies.bar.material.density",
                                                    "coupling.beta"]


def test_a_run_stored_before_a_setting_existed_resumes_while_it_holds_its_default(tmp_path):
    """time.solid_substeps came after runs had been stored: their resolved scenes lack it, and
    a restart counted the missing key as a change (found when the setting was added)."""
    data = fluid_box(max_steps=3)
    Simulation(scene(data), run_dir=tmp_path).run()
    shutil.rmtree(tmp_path / "checkpoints")  # so the resume reads resolved.json
    stored = json.loads((tmp_path / "resolved.json").read_text())
    del stored["time"]["solid_substeps"], stored["time"]["passes"]
    (tmp_path / "resolved.json").write_text(json.dumps(stored))
    assert Simulation(scene(data), run_dir=tmp_path).resume() is False
    # a missing key the current scene sets away from its default is still a change
    changed = scene(data, "time.passes=4")
    with pytest.raises(RunDirectoryError, match=r"in time\.passes; only"):
        Simulation(changed, run_dir=tmp_path).resume()


def test_a_setting_whose_default_changed_counts_its_earlier_value_as_the_missing_key():
    """damaged_family_ratio was added with 0 (off) and its default became 0.01 later: a run
    stored before the key existed ran at 0, so only a scene at 0 holds what it ran with (with
    the default alone it resumed at 0.01 without a word, found when the default changed)."""
    toml = Path(__file__).resolve().parents[2] / "examples" / "fracture" / "kalthoff_winkler.toml"
    key = "bodies.plate.solid.damaged_family_ratio"
    assert not holds_default(Scene.from_toml(toml), key)
    assert holds_default(Scene.from_toml(toml, [f"{key}=0.0"]), key)
    assert holds_default(Scene.from_toml(toml), "bodies.plate.solid.free_point_fraction")


def test_restart_without_a_checkpoint_starts_again(tmp_path):
    """A run killed before its first checkpoint: --restart runs it from step 0 in the same
    directory (the old code had only a rerun, which appended to the old series)."""
    sim = ode_run(tmp_path, 30)
    sim.claim_run_dir()
    (tmp_path / "series.csv").write_text("step\n0.0\n5.0\n")  # what the killed run left
    sim = ode_run(tmp_path, 30)
    assert sim.resume() is False
    sim.run()
    assert np.array_equal(read_series(tmp_path)["step"], np.arange(31))


def test_stale_temporaries_are_removed_on_restart(tmp_path):
    ode_run(tmp_path, 20).run()
    stale = [tmp_path / "checkpoints" / "ckpt_00000030.h5.tmp", tmp_path / "series.h5.tmp"]
    for path in stale:
        path.write_bytes(b"half written")
    sim = ode_run(tmp_path, 25)
    sim.resume()
    sim.run()
    assert not any(p.exists() for p in stale)
    assert not list(tmp_path.rglob("*.tmp"))


def _records(run_dir):
    record = json.loads((run_dir / "run.json").read_text())
    return record, (run_dir / "failure.txt").read_text()


def _flush_full_beyond(rows):
    """SeriesWriter.flush as on a disk that fills once the table holds more than ``rows``."""
    flush = SeriesWriter.flush

    def full(self):
        if self.table.rows > rows:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        flush(self)
    return full


def test_a_full_disk_ends_with_the_records_written(tmp_path, monkeypatch):
    """ENOSPC from the series file at step 7: one-line OutputError, run.json and failure.txt
    written, no temporary file left."""
    monkeypatch.setattr(SeriesWriter, "flush", _flush_full_beyond(8))
    monkeypatch.setattr("blastfsi.core.outputs.SERIES_FLUSH_SECONDS", 0.0)  # every row
    with pytest.raises(OutputError, match="No space left on device") as err:
        ode_run(tmp_path, 30).run()
    assert "\n" not in str(err.value)
    record, failure = _records(tmp_path)
    assert record["status"] == "error" and "No space left" in record["message"]
    assert failure.startswith("OutputError: ") and "No space left" in failure
    assert not list(tmp_path.rglob("*.tmp"))


def test_a_checkpoint_that_does_not_fit_leaves_no_temporary(tmp_path, monkeypatch):
    class FullDisk:  # a state array whose writing fails as on a full disk
        def __array__(self, *args, **kw):
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    sim = ode_run(tmp_path, 30)
    monkeypatch.setattr(sim, "state_dict", lambda: {"q0": FullDisk()})
    with pytest.raises(CheckpointError, match="No space left"):
        sim.run()
    assert json.loads((tmp_path / "run.json").read_text())["status"] == "error"
    assert not list(tmp_path.rglob("*.tmp"))


@pytest.fixture
def small_disk(tmp_path):
    """A 3 MiB tmpfs (needs root and mount; skipped where there is neither)."""
    mount = tmp_path / "disk"
    mount.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=3m", "tmpfs", str(mount)],
                      capture_output=True).returncode != 0:
        pytest.skip("cannot mount a tmpfs here")
    yield mount
    subprocess.run(["umount", "-l", str(mount)], check=False)


def test_a_really_full_disk(small_disk):
    """The disk fills while the run writes (a filler leaves the reserve and 400 KiB): the run
    stops with one line and still writes run.json and failure.txt."""
    run_dir = small_disk / "run"
    # max_steps: more rows than the disk holds, within limits.max_steps (a run is refused past it)
    sim = Simulation.for_system(oscillator(), TimeConfig(end=1e9, dt=0.01, max_steps=10**8),
                                OutputConfig(fields=False, checkpoint_every=200),
                                run_dir=run_dir)
    free = os.statvfs(small_disk).f_bavail * os.statvfs(small_disk).f_frsize
    (small_disk / "filler").write_bytes(bytes(free - RESERVE_BYTES - (400 << 10)))
    with pytest.raises((OutputError, CheckpointError), match="No space left") as err:
        sim.run()
    assert "\n" not in str(err.value) and sim.step_index > 0
    record, failure = _records(run_dir)
    assert record["status"] == "error" and "No space left" in failure
    assert not list(run_dir.rglob("*.tmp"))


def test_a_read_only_directory_is_one_line(small_disk, capsys):
    subprocess.run(["mount", "-o", "remount,ro", str(small_disk)], check=True)
    toml = Path(small_disk).parent / "box.toml"
    toml.write_text(BOX_TOML)
    assert main(["run", str(toml), "-o", str(small_disk / "run"), "--no-progress"]) == 4
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Read-only file system" in err


def test_a_series_that_cannot_be_closed_is_no_finished_run(tmp_path, monkeypatch):
    """The last flush (at the end: a short run flushes only then) fails: the run is an error,
    not done with a short file."""
    monkeypatch.setattr(SeriesWriter, "flush", _flush_full_beyond(1))
    with pytest.raises(OutputError, match="No space left"):
        ode_run(tmp_path, 5).run()
    assert json.loads((tmp_path / "run.json").read_text())["status"] == "error"
