"""Study runs on a tiny fluid-only scene: summary contents, parallel workers, resumability,
failure recording, restart of an interrupted run, and a run done twice at once."""

import csv
import json
import os
import signal
import subprocess
import sys
import threading
import time

import h5py
import numpy as np
import pytest

from blastfsi.core.outputs import latest_checkpoint, read_series
from blastfsi.core.scene import Scene
from blastfsi.core.simulation import Simulation
from blastfsi.tools.cli import main
from blastfsi.tools.study import load_study, run_study
from blastfsi.tools.study.driver import tasks
from blastfsi.tools.study.runner import run_task

# A 6x6-element air box with a 1 MPa disc (a weak blast): 200 steps of 1e-7 s run in about a
# second (numba cache warm); the fixed dt is below the CFL limit of 6.9e-6 s (blastfsi check).
TINY_SCENE = """
name = "tiny"
[background]
type = "iga_fluid"
lower = [0.0, 0.0]
upper = [0.04, 0.04]
elements = [6, 6]
ambient = { p = 101325.0, T = 288.15 }
regions = [{ shape = "disc", center = [0.02, 0.02], radius = 0.008, p = 1.0e6, T = 600.0 }]
boundaries = { left = "slip", right = "slip", bottom = "slip", top = "slip" }
[time]
end = 2e-5
dt = 1e-7
[output]
probes = [{ name = "p_centre", field = "p", point = [0.02, 0.02] }]
"""
T_AT = 1.025e-5  # between two series rows (dt = 1e-7), so "at" interpolates


def write_study(directory, body: str):
    directory.mkdir(parents=True, exist_ok=True)
    (directory / "tiny.toml").write_text(TINY_SCENE)
    path = directory / "study.toml"
    path.write_text('scene = "tiny.toml"\n' + body + f"""
[qoi.p_max]
column = "p_centre"
stat = "max"
[qoi.mass_change]
column = "fluid_mass"
minus_initial = true
[qoi.p_at]
column = "p_centre"
stat = "at"
time = {T_AT!r}
""")
    return path


def start(command, log_path, env=None):
    """``python -m COMMAND...`` in the background, its output to ``log_path``."""
    with open(log_path, "w") as log:
        return subprocess.Popen([sys.executable, "-m", *command], stdout=log,
                                stderr=subprocess.STDOUT, env=env)


def wait_for(condition, what, timeout=60.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        value = condition()
        if value:
            return value
        time.sleep(0.05)
    raise AssertionError(f"timed out waiting for {what}")


def a_run_past_its_first_checkpoint(out):
    """(slug, worker pid) of a run that is stepping and has written a checkpoint, if any."""
    for marker in out.glob("*/running.json"):
        try:
            pid = json.loads(marker.read_text())["pid"]
        except (OSError, ValueError):
            continue  # finished (removed) or being written just now
        if any((marker.parent / "checkpoints").glob("ckpt_*.h5")):
            return marker.parent.name, pid
    return None


def assert_each_run_finished_once(out, killed_slug, killed_pid, steps=1000):
    """One summary row and one complete series per run; the killed one finished elsewhere."""
    rows = read_summary(out)
    assert sorted(r["run"] for r in rows) == sorted(p.name for p in out.iterdir() if p.is_dir())
    assert {r["status"] for r in rows} == {"done"}
    for row in rows:
        done = json.loads((out / row["run"] / "done.json").read_text())
        every = int(row.get("output.series_every", 1))
        # every series row once, in order, from step 0 to the end
        assert np.array_equal(read_series(out / row["run"])["step"],
                              np.arange(0, steps + 1, every)), row["run"]
        assert done["steps"] == steps
        if row["run"] == killed_slug:  # redone by another worker process, from a checkpoint
            assert done["pid"] != killed_pid and done["resumed_from_step"] > 0
    return rows


def read_summary(directory):
    with open(directory / "summary.csv", newline="") as fh:
        return list(csv.DictReader(fh))


@pytest.fixture(scope="module")
def parallel_study(tmp_path_factory):
    root = tmp_path_factory.mktemp("study")
    study = load_study(write_study(root, '[matrix.set]\n"time.dt" = [1e-7, 2e-7]\n'
                                   '"background.elements" = [[6, 6], [8, 8]]\n'))
    records = []
    run_study(study, root / "out", workers=2, on_result=lambda r, k, n: records.append(r))
    return study, root / "out", records


@pytest.fixture
def one_numba_thread():
    """In-process runs with one numba thread, as in a study worker (run_task sets it too);
    this process's thread count is given back afterwards."""
    import numba

    before = numba.get_num_threads()
    numba.set_num_threads(1)
    yield
    numba.set_num_threads(before)


def test_summary_holds_the_qois_read_back_from_each_series(parallel_study):
    study, out, _ = parallel_study
    rows = read_summary(out)
    assert [r["run"] for r in rows] == [p.slug for p in study.points]
    with h5py.File(out / "summary.h5") as f:
        h5 = {name: f[name][()] for name in f}
    for j, row in enumerate(rows):
        s = read_series(out / row["run"])
        assert row["status"] == "done" and row["message"] == ""
        expected_steps = round(2e-5 / float(row["time.dt"]))  # end / dt of the run
        assert int(row["steps"]) == expected_steps and len(s["step"]) == expected_steps + 1
        # the QoIs, recomputed here from the series with plain numpy
        i = np.searchsorted(s["time"], T_AT) - 1
        w = (T_AT - s["time"][i]) / (s["time"][i + 1] - s["time"][i])
        expected = {"p_max": s["p_centre"].max(),
                    "mass_change": s["fluid_mass"][-1] - s["fluid_mass"][0],
                    "p_at": (1 - w) * s["p_centre"][i] + w * s["p_centre"][i + 1]}
        for name, value in expected.items():
            assert float(row[name]) == pytest.approx(value, rel=1e-12, abs=0)
            assert h5[name][j] == float(row[name])  # HDF5 and CSV hold the same numbers
        assert 0 < float(row["wall_time_s"]) and 0 < float(row["peak_rss_mib"])
        assert h5["status"][j].decode() == "done" and h5["run"][j].decode() == row["run"]


def test_runs_went_to_single_threaded_worker_processes(parallel_study):
    study, out, records = parallel_study
    assert len(records) == 4 and all(r["status"] == "done" for r in records)
    assert {r["numba_threads"] for r in records} == {1}
    pids = {r["pid"] for r in records}
    assert len(pids) <= 2 and os.getpid() not in pids  # at most 2 workers, none of them us
    for point in study.points:  # the layout of a `blastfsi run` directory, plus done.json
        names = {p.name for p in (out / point.slug).iterdir()}
        assert {"scene.toml", "resolved.json", "series.csv", "series.h5", "fields",
                "done.json"} <= names and "running.json" not in names


def test_a_second_invocation_recomputes_nothing(parallel_study):
    study, out, _ = parallel_study
    before = {p: p.stat().st_mtime_ns for p in out.rglob("*") if p.is_file()
              and p.parent != out}
    records = []
    run_study(study, out, workers=2, on_result=lambda r, k, n: records.append(r))
    assert len(records) == 4 and all(r.get("skipped") for r in records)
    after = {p: p.stat().st_mtime_ns for p in out.rglob("*") if p.is_file() and p.parent != out}
    assert after == before  # no run file was touched


def test_dry_run_lists_every_run_and_its_state(parallel_study, capsys):
    study, out, _ = parallel_study
    assert main(["study", str(study.path), "--dry-run", "-o", str(out)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 1 + 4 and all("[done]" in line for line in lines[1:])
    assert "--set time.dt=1e-07 --set 'background.elements=[6, 6]'" in lines[1]


def test_failures_are_recorded_and_the_study_goes_on(tmp_path, capsys):
    # dt = 1e-4 s is 14x the CFL limit (6.9e-6 s): the gas goes negative at the first step;
    # dt = -1 is bad input (time.dt must be positive)
    path = write_study(tmp_path, '[set]\n"time.end" = 2e-4\n'
                       '[matrix.set]\n"time.dt" = [2e-7, 1e-4, -1.0]\n')
    assert main(["study", str(path), "--workers", "2", "-o", str(tmp_path / "out")]) == 1
    progress = capsys.readouterr().out.splitlines()
    assert len(progress) == 3 + 1 and progress[-1].startswith("3 runs, 2 failed")
    rows = {r["time.dt"]: r for r in read_summary(tmp_path / "out")}
    assert rows["2e-07"]["status"] == "done"
    assert rows["0.0001"]["status"] == "unstable"
    assert rows["0.0001"]["message"].startswith("unstable at step 1,")
    assert rows["0.0001"]["p_max"] == "" and rows["0.0001"]["wall_time_s"] != ""
    assert (tmp_path / "out" / rows["0.0001"]["run"] / "failure.txt").exists()
    assert rows["-1.0"]["status"] == "bad_input"
    assert rows["-1.0"]["message"] == "time: dt must be a positive finite number"


def crash_at(monkeypatch, step):
    """Make the next runs in this process die (like a killed worker) before ``step``."""
    advance = Simulation.advance

    def crashing(sim):
        if sim.step_index == step:
            raise RuntimeError("simulated crash")
        return advance(sim)

    monkeypatch.setattr(Simulation, "advance", crashing)


def test_interrupted_runs_resume_from_a_checkpoint_or_start_clean(tmp_path, monkeypatch,
                                                                   one_numba_thread):
    study = load_study(write_study(tmp_path, '[set]\n"output.checkpoint_every" = 20\n'))
    (task,) = tasks(study, tmp_path / "out")
    reference = Simulation(Scene.from_toml(tmp_path / "tiny.toml"), run_dir=tmp_path / "ref")
    reference.run()
    expected = read_series(tmp_path / "ref")

    crash_at(monkeypatch, 57)  # after the checkpoint of step 40
    record = run_task(task)
    assert (record["status"], record["message"]) == ("error", "RuntimeError: simulated crash")
    assert latest_checkpoint(task.run_dir).name == "ckpt_00000040.h5"
    monkeypatch.undo()
    record = run_task(task)
    assert record["status"] == "done" and record["resumed_from_step"] == 40
    series = read_series(task.run_dir)
    for name, values in expected.items():  # every row once, bit-identical to a straight run
        assert np.array_equal(series[name], values, equal_nan=True), name

    (tmp_path / "out" / task.slug / "done.json").unlink()
    for ckpt in (tmp_path / "out" / task.slug / "checkpoints").iterdir():
        ckpt.unlink()
    crash_at(monkeypatch, 10)  # before any checkpoint: the rerun must start over, cleanly
    run_task(task)
    (tmp_path / "out" / task.slug / "stray.txt").write_text("left by the crashed run")
    monkeypatch.undo()
    record = run_task(task)
    assert record["status"] == "done" and record["resumed_from_step"] == 0
    assert not (tmp_path / "out" / task.slug / "stray.txt").exists()
    assert np.array_equal(read_series(task.run_dir)["step"], expected["step"])


def test_a_run_started_twice_at_once_runs_once(tmp_path, one_numba_thread):
    study = load_study(write_study(tmp_path, ""))
    (task,) = tasks(study, tmp_path / "out")
    records = []
    threads = [threading.Thread(target=lambda: records.append(run_task(task)))
               for _ in range(2)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert sorted(bool(r.get("skipped")) for r in records) == [False, True]
    assert np.array_equal(read_series(task.run_dir)["step"], np.arange(201))  # 2e-5 / 1e-7


def test_a_missing_dask_or_bad_worker_count_is_one_clear_line(tmp_path, capsys, monkeypatch):
    path = write_study(tmp_path, "")
    monkeypatch.setitem(sys.modules, "distributed", None)  # as if the extra were not installed
    assert main(["study", str(path), "--scheduler", "tcp://127.0.0.1:8786"]) == 2
    assert capsys.readouterr().err.strip() == (
        "blastfsi: --scheduler: needs Dask, an optional extra of blastfsi; "
        "pip install 'blastfsi[dask]'")
    assert main(["study", str(path), "--workers", "0", "-o", str(tmp_path / "out")]) == 2
    assert "--workers: must be at least 1 (got 0)" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()  # nothing written before the input was checked


def test_a_local_worker_killed_mid_run_breaks_no_run(tmp_path):
    # 3 runs of 600 steps (end 6e-5 s, dt 1e-7 s) with checkpoints every 100 steps on 2
    # workers; killing one breaks the process pool, and the unfinished runs go to a new one
    path = write_study(tmp_path, '[set]\n"time.end" = 6e-5\n"output.checkpoint_every" = 100\n'
                       '[matrix.set]\n"background.elements" = [[6, 6], [7, 7], [8, 8]]\n')
    out = tmp_path / "out"
    study = start(["blastfsi.tools.cli", "study", str(path), "--workers", "2", "-o", str(out)],
                  tmp_path / "study.log")
    slug, pid = wait_for(lambda: a_run_past_its_first_checkpoint(out), "a run in progress", 120)
    os.kill(pid, signal.SIGKILL)
    assert study.wait(timeout=150) == 0, (tmp_path / "study.log").read_text()
    assert len(assert_each_run_finished_once(out, slug, pid, steps=600)) == 3


def test_qois_are_checked_before_a_step_and_retaken_from_finished_runs(tmp_path,
                                                                      one_numba_thread):
    path = write_study(tmp_path, "")
    text = path.read_text()
    (task,) = tasks(load_study(path), tmp_path / "out")
    first = run_task(task)
    assert first["status"] == "done"
    # a QoI added to the study file later is read from the stored series; nothing is rerun
    path.write_text(text + '[qoi.p_min]\ncolumn = "p_centre"\nstat = "min"\n')
    records = []
    run_study(load_study(path), tmp_path / "out", workers=1,
              on_result=lambda r, k, n: records.append(r))
    assert records[0].get("skipped") and records[0]["wall_time_s"] == first["wall_time_s"]
    assert records[0]["qois"]["p_min"] == read_series(task.run_dir)["p_centre"].min()

    # a misspelt column: bad input for the finished run, and for a new run before its first step
    path.write_text(text + '[qoi.typo]\ncolumn = "p_centr"\n')
    for out in ("out", "fresh"):
        (task,) = tasks(load_study(path), tmp_path / out)
        record = run_task(task)
        assert record["status"] == "bad_input", out
        assert "qoi.typo.column" in record["message"] and "did you mean 'p_centre'" in \
            record["message"]
    assert not (tmp_path / "fresh" / task.slug / "series.csv").exists()  # no step was taken
    assert (tmp_path / "out" / task.slug / "done.json").exists()  # the finished run is kept


def test_a_finished_run_whose_scene_changed_runs_again_from_scratch(tmp_path, one_numba_thread):
    (task,) = tasks(load_study(write_study(tmp_path, "")), tmp_path / "out")
    assert run_task(task)["steps"] == 200  # 2e-5 / 1e-7
    edited = write_study(tmp_path, '[set]\n"time.end" = 1.5e-5\n')  # same run name, new scene
    (task,) = tasks(load_study(edited), tmp_path / "out")
    record = run_task(task)
    assert not record.get("skipped") and record["steps"] == 150  # 1.5e-5 / 1e-7
    assert np.array_equal(read_series(task.run_dir)["step"], np.arange(151))


def test_a_variant_added_to_the_scene_file_leaves_its_finished_runs_finished(tmp_path,
                                                                              one_numba_thread):
    """resolved.json lists the variants the scene file offers; a new one changes no run."""
    (task,) = tasks(load_study(write_study(tmp_path, "")), tmp_path / "out")
    first = run_task(task)
    with open(tmp_path / "tiny.toml", "a") as fh:
        fh.write('[variants.finer]\n"background.elements" = [12, 12]\n')
    (task,) = tasks(load_study(tmp_path / "study.toml"), tmp_path / "out")
    again = run_task(task)
    assert again.get("skipped") and again["wall_time_s"] == first["wall_time_s"]
