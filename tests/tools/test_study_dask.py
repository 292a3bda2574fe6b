"""A study on a Dask cluster of worker processes, one of them killed while it runs a study run:
every run must still finish exactly once (Dask redoes the task; the run resumes in place)."""

import os
import signal
import subprocess
import sys

import pytest
from distributed import Client

from .test_study_runs import (
    TINY_SCENE,
    a_run_past_its_first_checkpoint,
    assert_each_run_finished_once,
    start,
    wait_for,
    write_study,
)

# s: for a run to start, and for the study; ~30 s on a loaded 2-core machine, far more with a
# cold numba cache, which the warm-up below fills first so that workers only load it
DEADLINE = 240.0


@pytest.fixture
def warm_numba_cache(tmp_path):
    """Compile (or load) the kernels of a run once, in one process, not in each worker at once."""
    (tmp_path / "warm.toml").write_text(TINY_SCENE)
    subprocess.run([sys.executable, "-m", "blastfsi.tools.cli", "run", str(tmp_path / "warm.toml"),
                    "--set", "time.max_steps=2", "-o", str(tmp_path / "warm")], check=True,
                   capture_output=True, env={**os.environ, "NUMBA_NUM_THREADS": "1"})


def test_a_worker_killed_mid_study_loses_and_duplicates_no_run(tmp_path, warm_numba_cache):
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
        study = start(["blastfsi.tools.cli", "study", str(path), "--scheduler", address,
                       "-o", str(out)], tmp_path / "study.log", env)
        killed_slug, killed_pid = wait_for(lambda: a_run_past_its_first_checkpoint(out),
                                           "a run in progress", timeout=DEADLINE)
        os.kill(killed_pid, signal.SIGKILL)
        assert study.wait(timeout=DEADLINE) == 0, (tmp_path / "study.log").read_text()
    finally:
        for proc in [*cluster[1:], cluster[0]]:  # workers first, then the scheduler
            proc.terminate()
            proc.wait(timeout=30)

    assert len(assert_each_run_finished_once(out, killed_slug, killed_pid)) == 4
