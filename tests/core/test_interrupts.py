"""SIGINT and SIGTERM stop a run at the end of its step with a final checkpoint and
``status: interrupted`` (issue #13 item 3); the resumed run is the uninterrupted one to the bit."""

import json
import os
import signal
import subprocess
import sys

import numpy as np
import pytest

from blastfsi.core.errors import RunInterrupted
from blastfsi.core.scene import OutputConfig, TimeConfig
from blastfsi.core.simulation import Simulation

from .runs import BOX_TOML, oscillator

TIME = TimeConfig(end=0.3, dt=0.01)  # 30 steps
OUT = OutputConfig(fields=False, checkpoint_every=5)


def _signal_at(step, sig, times=1):
    def on_step(sim):
        if sim.step_index == step:
            for _ in range(times):
                os.kill(os.getpid(), sig)
    return on_step


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_stops_the_run_with_a_checkpoint_it_resumes_from(tmp_path, sig):
    straight = Simulation.for_system(oscillator(), TIME, write=False).run()
    previous = signal.getsignal(sig)
    sim = Simulation.for_system(oscillator(), TIME, OUT, run_dir=tmp_path,
                                on_step=_signal_at(7, sig))
    with pytest.raises(RunInterrupted) as err:
        sim.run()
    assert signal.getsignal(sig) is previous  # the run's handlers are gone
    assert err.value.signum == sig and sim.step_index == 7  # the step in progress finished
    assert (tmp_path / "checkpoints" / "ckpt_00000007.h5").exists()
    record = json.loads((tmp_path / "run.json").read_text())
    assert record["status"] == "interrupted" and "checkpoint written" in record["message"]
    assert sim.restart_hint in record["message"] and not (tmp_path / "failure.txt").exists()

    resumed = Simulation.for_system(oscillator(), TIME, OUT, run_dir=tmp_path)
    resumed.resume()
    assert resumed.step_index == 7
    resumed.run()
    assert np.array_equal(resumed.system.blocks[0].q[0], straight.system.blocks[0].q[0])
    for name, values in straight.series.items():
        assert np.array_equal(resumed.series[name], values, equal_nan=True), name


def test_a_second_signal_stops_at_once(tmp_path):
    sim = Simulation.for_system(oscillator(), TIME, OUT, run_dir=tmp_path,
                                on_step=_signal_at(7, signal.SIGINT, times=2))
    with pytest.raises(RunInterrupted, match="before a final checkpoint.*from step 5"):
        sim.run()
    assert not (tmp_path / "checkpoints" / "ckpt_00000007.h5").exists()
    assert json.loads((tmp_path / "run.json").read_text())["status"] == "interrupted"


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_as_the_finished_program_exits_leaves_it_done(tmp_path, sig):
    """The signal lands once ``blastfsi run`` has printed that it finished: the old CLI then
    exited killed (-15), by KeyboardInterrupt (-2) or with a traceback, its run.json done."""
    toml = tmp_path / "box.toml"
    toml.write_text(BOX_TOML)
    proc = subprocess.Popen([sys.executable, "-m", "blastfsi.tools.cli", "run", str(toml), "-o",
                             str(tmp_path / "run"), "--no-progress"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "NUMBA_NUM_THREADS": "1"})
    assert proc.stdout.readline().startswith("finished box")
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    # before the program's last line the signal is an interruption (one line), after it ignored
    assert proc.returncode in (0, 128 + sig) and "Traceback" not in err, err
    assert err.count("\n") <= 1 and "KeyboardInterrupt" not in err
    assert json.loads((tmp_path / "run" / "run.json").read_text())["status"] == "done"
