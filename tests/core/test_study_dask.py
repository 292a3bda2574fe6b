"""A study on a Dask cluster of worker processes, one of them killed while it runs a study run:
every run must still finish exactly once (Dask redoes the task; the run resumes in place)."""

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from distributed import Client

from blastfsi.core.outputs import read_series

from .test_study_runs import read_summary, write_study

DEADLINE = 150.0  # s: the whole study, generous for a loaded 2-core machine (~20 s when idle)


def start(command, log_path, env):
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


def test_a_worker_killed_mid_study_loses_and_duplicates_no_run(tmp_path):
    # 4 runs of 1000 steps (end 1e-4 s, dt 1e-7 s), checkpoints every 200 steps
    path = write_study(tmp_path, '[set]\n"time.end" = 1e-4\n"output.checkpoint_every" = 200\n'
                       '[matrix.set]\n"background.elements" = [[6, 6], [7, 7]]\n'
                       '"output.series_every" = [1, 2]\n')
    out = tmp_path / "out"
    env = {**os.environ, "NUMBA_NUM_THREADS": "1"}
    scheduler_file = tmp_path / "scheduler.json"
    cluster = [start(["distributed.cli.dask_scheduler", "--scheduler-file", str(scheduler_file),
                      "--port", "0", "--no-dashboard"], tmp_path / "scheduler.log", env)]
    try:
        wait_for(scheduler_file.exists, "the scheduler")
        for i in range(2):
            cluster.append(start(["distributed.cli.dask_worker", "--scheduler-file",
                                  str(scheduler_file), "--nthreads", "1", "--no-dashboard"],
                                 tmp_path / f"worker{i}.log", env))
        with Client(scheduler_file=str(scheduler_file), timeout="60s") as client:
            client.wait_for_workers(2, timeout=60)
            address = client.scheduler.address
        study = start(["blastfsi.core.cli", "study", str(path), "--scheduler", address,
                       "-o", str(out)], tmp_path / "study.log", env)
        killed_slug, killed_pid = wait_for(lambda: a_run_past_its_first_checkpoint(out),
                                           "a run in progress", timeout=DEADLINE)
        os.kill(killed_pid, signal.SIGKILL)
        assert study.wait(timeout=DEADLINE) == 0, (tmp_path / "study.log").read_text()
    finally:
        for proc in [*cluster[1:], cluster[0]]:  # workers first, then the scheduler
            proc.terminate()
            proc.wait(timeout=30)

    rows = read_summary(out)
    assert sorted(r["run"] for r in rows) == sorted(p.name for p in out.iterdir() if p.is_dir())
    assert len(rows) == 4 and {r["status"] for r in rows} == {"done"}
    for row in rows:
        done = json.loads((out / row["run"] / "done.json").read_text())
        every = 1 if row["output.series_every"] == "1" else 2
        steps = read_series(out / row["run"])["step"]
        # one complete run: every series row once, in order, from step 0 to the end
        assert np.array_equal(steps, np.arange(0, 1001, every)), row["run"]
        assert done["steps"] == 1000 and done["t_end"] == pytest.approx(1e-4, rel=1e-12)
        if row["run"] == killed_slug:  # redone by another worker process, from a checkpoint
            assert done["pid"] != killed_pid and done["resumed_from_step"] > 0
