"""Kill ``blastfsi run`` with SIGKILL, SIGINT or SIGTERM at random (seeded) moments, mid-write
included, and resume it with ``--restart``: the final state and series are those of the run
never killed, to the bit, also after a kill before the first checkpoint (issue #13).

Each shipped scene runs in a tiny variant (its coarse level, a few steps, a checkpoint every
few, a series row every step). The killed segments run on one numba thread, the runs never
killed and the last segments on two: a run resumed on another thread count must continue to
the bit too (a reduction split over threads once made the resumed PD stress work differ in its
last bits). One kill of the demo is in the default suite; the demo chain (three kills) and the
sweep over every scene and signal are ``-m slow``.
"""

import json
import os
import random
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from blastfsi.core.outputs import latest_checkpoint, read_checkpoint, read_series

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
#: every shipped example (examples/*.toml, examples/fracture/*.toml) and its steps: a few seconds
#: of stepping each on 2 cores (the PMB plates step faster: more steps)
TINY = {"chamber_detonation": 16, "brittle_cylinder": 12, "ductile_block": 12,
        "rkpm_plate_impact": 12, "fracture/kalthoff_winkler": 24,
        "fracture/kalthoff_winkler_pmb": 60, "fracture/branching_plate": 24,
        "fracture/branching_plate_pmb": 60}
TIMEOUT = 300.0  # s for one segment, numba's cache loaded (a loaded 2-core machine)
CHECKPOINT_EVERY = 3  # steps: several checkpoints in every tiny run
KILLED_THREADS, FINISHING_THREADS = 1, 2  # numba threads: any two different counts would do


def _blastfsi():
    script = Path(sys.executable).with_name("blastfsi")
    return [str(script)] if script.exists() else [sys.executable, "-m", "blastfsi.tools.cli"]


def command(name, run_dir):
    return [*_blastfsi(), "run", str(EXAMPLES / f"{name}.toml"), "--no-progress",
            "--set", f"time.max_steps={TINY[name]}",
            "--set", f"output.checkpoint_every={CHECKPOINT_EVERY}",
            "--set", "output.series_every=1", "-o", str(run_dir)]


def _env(threads):
    return {**os.environ, "NUMBA_NUM_THREADS": str(threads)}


def start(cmd, log):
    return subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env=_env(KILLED_THREADS))


def _status(run_dir):
    try:
        return json.loads((run_dir / "run.json").read_text())["status"]
    except (OSError, ValueError, KeyError):
        return None


def _mtime(path):
    try:
        return path.stat().st_mtime_ns
    except OSError:
        return None


MID_WRITE = "mid-write"  # a kill aimed at the moment a checkpoint is half written


def _writing(run_dir):
    try:
        return any(e.name.endswith(".tmp") for e in os.scandir(run_dir / "checkpoints"))
    except OSError:
        return False


def kill_during(cmd, run_dir, sig, delay, log):
    """Start ``cmd``, wait until it steps (run.json says running), wait ``delay`` s (or, for
    :data:`MID_WRITE`, until a checkpoint's temporary file appears), send ``sig``; returns
    (exit status, temporary files found: a kill mid-write)."""
    before = _mtime(run_dir / "run.json")  # an earlier segment's run.json may say running
    proc = start(cmd, log)
    end = time.monotonic() + TIMEOUT
    while not (_mtime(run_dir / "run.json") != before and _status(run_dir) == "running") \
            and proc.poll() is None and time.monotonic() < end:
        time.sleep(0.002)
    if delay == MID_WRITE:
        while not _writing(run_dir) and proc.poll() is None and time.monotonic() < end:
            pass  # a checkpoint of a tiny scene is written in milliseconds: no sleep
    else:
        time.sleep(delay)
    proc.send_signal(sig)
    rc = proc.wait(timeout=TIMEOUT)
    return rc, [p.name for p in run_dir.rglob("*.tmp")]


def finish(cmd, run_dir, log):
    """Resume with --restart until done (it may have finished before the kill)."""
    rc = subprocess.run([*cmd, "--restart"], stdout=log, stderr=subprocess.STDOUT,
                        timeout=TIMEOUT, env=_env(FINISHING_THREADS)).returncode
    assert rc == 0 and _status(run_dir) == "done"


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The run of each tiny scene that nobody killed (and its stepping time, to aim kills)."""
    made = {}

    def get(name):
        if name not in made:
            run_dir = tmp_path_factory.mktemp("ref") / Path(name).name
            subprocess.run(command(name, run_dir), check=True, capture_output=True,
                           timeout=TIMEOUT, env=_env(FINISHING_THREADS))
            made[name] = run_dir, json.loads((run_dir / "run.json").read_text())["wall_time_s"]
        return made[name]
    return get


def assert_identical(run_dir, ref_dir):
    state, step, t, _ = read_checkpoint(latest_checkpoint(run_dir))
    ref_state, ref_step, ref_t, _ = read_checkpoint(latest_checkpoint(ref_dir))
    assert (step, t) == (ref_step, ref_t)
    assert state.keys() == ref_state.keys()
    for key in state:
        assert np.array_equal(state[key], ref_state[key]), key
    series, ref = read_series(run_dir), read_series(ref_dir)
    assert list(series) == list(ref)
    for name in ref:
        assert np.array_equal(series[name], ref[name], equal_nan=True), name
    assert (run_dir / "series.csv").read_text() == (ref_dir / "series.csv").read_text()


EXIT = {signal.SIGINT: 130, signal.SIGTERM: 143, signal.SIGKILL: -signal.SIGKILL}


def test_killed_on_one_thread_the_demo_resumes_on_two_to_the_bit(tmp_path, reference):
    """SIGKILL once the checkpoint at step 12 of 16 is on disk, resume on another thread count.

    Before the PD stress power was summed on one thread, the 12 steps summed on one thread left
    ``bar/stress_work`` a few ulps from the run summed on two (the merged-suite failure: the
    run never killed inherited the suite's thread count, the killed segments ran on one)."""
    name = "chamber_detonation"
    ref_dir, _ = reference(name)
    run_dir = tmp_path / name
    cmd = command(name, run_dir)
    written = run_dir / "checkpoints" / "ckpt_00000012.h5"  # 12: late in the 16 steps
    with open(tmp_path / "log.txt", "w") as log:
        proc = start(cmd, log)
        end = time.monotonic() + TIMEOUT
        while not written.exists() and proc.poll() is None and time.monotonic() < end:
            time.sleep(0.002)
        proc.send_signal(signal.SIGKILL)
        assert proc.wait(timeout=TIMEOUT) in (EXIT[signal.SIGKILL], 0)
        finish(cmd, run_dir, log)
    assert_identical(run_dir, ref_dir)


@pytest.mark.slow
def test_killed_three_times_the_demo_resumes_to_the_bit(tmp_path, reference):
    """SIGKILL before the first checkpoint, then SIGTERM and SIGKILL at random moments."""
    name = "chamber_detonation"
    ref_dir, stepping = reference(name)
    rng = random.Random(13)  # the number: any seed would do
    run_dir = tmp_path / name
    cmd = command(name, run_dir)
    with open(tmp_path / "log.txt", "w") as log:
        rc, _ = kill_during(cmd, run_dir, signal.SIGKILL, 0.0, log)
        assert rc == EXIT[signal.SIGKILL] and latest_checkpoint(run_dir) is None
        for sig in (signal.SIGTERM, signal.SIGKILL):
            rc, _ = kill_during([*cmd, "--restart"], run_dir, sig,
                                rng.uniform(0, stepping), log)
            assert rc in (EXIT[sig], 0)
            if rc == 143:
                text = (tmp_path / "log.txt").read_text()
                options = [w for w in cmd[cmd.index("run"):] if w != "--no-progress"]
                assert f"resume it with: blastfsi {' '.join(options)} --restart" in text
                assert _status(run_dir) == "interrupted"
        finish(cmd, run_dir, log)
    assert_identical(run_dir, ref_dir)


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(TINY))
@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGINT, signal.SIGTERM],
                         ids=["SIGKILL", "SIGINT", "SIGTERM"])
def test_every_scene_killed_at_random_resumes_to_the_bit(tmp_path, reference, name, sig):
    """Four kills of one run, each resumed: as soon as it steps (before its first checkpoint),
    at two random moments, and while a checkpoint is being written."""
    ref_dir, stepping = reference(name)
    rng = random.Random(f"{name}-{sig}")
    run_dir = tmp_path / Path(name).name
    cmd = command(name, run_dir)
    moments = [0.0, rng.uniform(0, stepping), rng.uniform(0, stepping), MID_WRITE]
    mid_write, kills, before_first = [], 0, None
    with open(tmp_path / "log.txt", "w") as log:
        for trial, delay in enumerate(moments):
            rc, tmp = kill_during([*cmd, "--restart"] if trial else cmd, run_dir, sig, delay,
                                  log)
            assert rc in (EXIT[sig], 0), (tmp_path / "log.txt").read_text()
            kills += rc == EXIT[sig]
            mid_write += tmp
            if trial == 0:  # before the first periodic checkpoint: none, or only
                first = latest_checkpoint(run_dir)  # the one a graceful stop writes
                before_first = first is None or int(first.stem.split("_")[1]) < CHECKPOINT_EVERY
        finish(cmd, run_dir, log)
    assert_identical(run_dir, ref_dir)
    print(f"KILL-SWEEP {name} {signal.Signals(sig).name}: {kills} kills of {len(moments)} "
          f"segments, {len(moments)} resumes, killed before the first checkpoint: "
          f"{before_first}, temporary files at the kills: {mid_write}, bitwise: yes")
    shutil.rmtree(run_dir)
