"""The series of record: series.h5 (resizable columns with units, flushed row by row), the
series.csv exported from it, Simulation.series in memory, the on_step callback, dt and
dt_stable, and the check of the last step (issue #13 items 1, 5, 11; issue #16's budget
columns; issue #20's in-memory series and callback)."""

import csv
import json

import h5py
import numpy as np
import pytest

from blastfsi.core.columns import describe
from blastfsi.core.errors import InstabilityError
from blastfsi.core.odes import FirstOrderODE
from blastfsi.core.outputs import read_series, series_units
from blastfsi.core.scene import OutputConfig, Scene, TimeConfig
from blastfsi.core.simulation import Simulation
from blastfsi.tools.cli import main

from .runs import fluid_box, oscillator

PENALTY_PLATE = {  # a PD plate in a 6×6-element air box under penalty coupling
    "name": "plate",
    "background": {"type": "iga_fluid", "upper": [0.04, 0.04], "elements": [6, 6]},
    "bodies": [{"name": "plate",
                "solid": {"type": "pd", "initial_velocity": [5.0, 1.0],
                          "geometry": {"shape": "rectangle", "lower": [0.015, 0.015],
                                       "upper": [0.025, 0.025], "spacing": 2e-3}},
                "material": {"type": "elastic", "density": 7850.0, "youngs_modulus": 200e9,
                             "poisson_ratio": 0.3}}],
    "coupling": {"type": "penalty"},
    "time": {"end": 3 * 5e-8, "dt": 5e-8},   # three steps
    "output": {"fields": False},
}


def _csv(run_dir):
    with open(run_dir / "series.csv", newline="") as fh:
        rows = list(csv.reader(fh))
    return rows[0], np.array(rows[1:], float)


def test_every_column_of_a_coupled_system_reaches_both_files(tmp_path):
    """Issue #16: the budget and force columns exist only once the coupling has stepped; the
    old writer fixed its header at row 0 and lost them. Every column ``integrals()`` gives at
    the end is in series.h5 and series.csv with its last value to the bit."""
    sim = Simulation(Scene.from_dict(PENALTY_PLATE), run_dir=tmp_path / "run").run()
    final = sim.system.integrals()
    assert any(name.startswith("budget_") for name in final)  # the columns at stake
    h5 = read_series(tmp_path / "run")
    header, rows = _csv(tmp_path / "run")
    for name, value in final.items():
        assert h5[name][-1] == value, name
        assert rows[-1, header.index(name)] == value, name  # repr() reads back exactly
    assert list(h5) == header
    assert np.array_equal(rows, np.column_stack(list(h5.values())), equal_nan=True)
    units = series_units(tmp_path / "run")
    assert all(units[name] == describe(name).unit for name in final)
    assert units["fluid_mass"] == "kg/m"  # per unit depth of a 2D run (core/columns.py)


class _LateColumn(FirstOrderODE):
    """An ODE whose integrals gain a column ``late`` from step 3 on."""

    def __init__(self):
        super().__init__([[0.0, -3.0], [3.0, -0.1]], [1.0, 0.5])
        self.steps = 0

    def accept_step(self, t_new, dt):
        super().accept_step(t_new, dt)
        self.steps += 1

    def integrals(self):
        return {"late": float(self.steps)} if self.steps >= 3 else {}


def test_a_column_that_appears_late_is_nan_before(tmp_path):
    sim = Simulation.for_system(_LateColumn(), TimeConfig(end=0.05, dt=0.01),
                                OutputConfig(fields=False), run_dir=tmp_path)
    sim.run()
    series = read_series(tmp_path)
    assert np.array_equal(series["late"], [np.nan] * 3 + [3.0, 4.0, 5.0], equal_nan=True)
    assert np.array_equal(sim.series["late"], series["late"], equal_nan=True)


def test_the_file_is_flushed_every_row_and_memory_holds_the_same(tmp_path, monkeypatch):
    """Flushed every row (no wait between flushes), the callback reads series.h5 while the run
    goes on (as a killed run would leave it): it holds every row up to the step just taken."""
    monkeypatch.setattr("blastfsi.core.outputs.SERIES_FLUSH_SECONDS", 0.0)
    seen = []

    def on_step(sim):
        seen.append((sim.step_index, read_series(tmp_path)["step"].tolist()))

    sim = Simulation.for_system(oscillator(), TimeConfig(end=0.05, dt=0.01),
                                OutputConfig(fields=False), run_dir=tmp_path, on_step=on_step)
    sim.run()
    assert [s for s, _ in seen] == [1, 2, 3, 4, 5]
    assert all(steps == list(range(s + 1)) for s, steps in seen)
    written = read_series(tmp_path)
    assert list(sim.series) == list(written)
    for name in written:
        assert np.array_equal(sim.series[name], written[name], equal_nan=True)
    with h5py.File(tmp_path / "series.h5") as f:  # resizable, so a restart can extend it
        assert f["step"].maxshape == (None,) and f["time"].attrs["unit"] == "s"


def test_the_series_is_kept_in_memory_without_writing():
    sim = Simulation.for_system(oscillator(), TimeConfig(end=0.1, dt=0.01), write=False)
    sim.run()
    assert np.array_equal(sim.series["step"], np.arange(11))  # 0.1 / 0.01 steps and row 0
    assert list(sim.series) == ["step", "time", "dt", "dt_stable"]  # the ODE has no integrals


def test_dt_is_the_step_taken_and_dt_stable_the_estimate(tmp_path):
    """Automatic step (safety 0.5): each row's dt is 0.5 × its dt_stable, the last one cut to
    land on the end time; row 0 took no step (dt = 0) and has the initial estimate. A restart
    gives the same rows to the bit (the old series had NaN at row 0 and after a restart)."""
    straight = Simulation(Scene.from_dict(fluid_box()), write=False).run()
    s = straight.series
    assert s["dt"][0] == 0.0 and np.isfinite(s["dt_stable"]).all()
    assert np.array_equal(s["dt"][1:-1], 0.5 * s["dt_stable"][1:-1])
    assert 0 < s["dt"][-1] <= 0.5 * s["dt_stable"][-1]
    assert np.diff(s["time"]) == pytest.approx(s["dt"][1:], rel=1e-12, abs=0)

    data = fluid_box()
    data["output"]["checkpoint_every"] = 3
    first = Scene.from_dict(data, ["time.max_steps=7"])
    Simulation(first, run_dir=tmp_path).run()
    resumed = Simulation(Scene.from_dict(data), run_dir=tmp_path)
    resumed.resume()
    assert resumed.step_index == 7
    resumed.run()
    for name in s:
        assert np.array_equal(read_series(tmp_path)[name], s[name], equal_nan=True), name


class _GoesBadAtStep(FirstOrderODE):
    """An ODE whose check fails from step 5 on (as a non-physical state would)."""

    def __init__(self):
        super().__init__([[0.0, -3.0], [3.0, -0.1]], [1.0, 0.5])
        self.checked = []

    def check(self, step, t, dt):
        self.checked.append(step)
        if step >= 5:
            raise InstabilityError("negative pressure", step=step, time=t)


def test_the_last_step_is_checked_whatever_check_every(tmp_path):
    """check_every = 100 > the 7 steps of the run: the old driver never checked and called the
    run done with a bad final state."""
    system = _GoesBadAtStep()
    sim = Simulation.for_system(system, TimeConfig(end=0.07, dt=0.01, check_every=100),
                                OutputConfig(fields=False, checkpoint_wall=None),
                                run_dir=tmp_path)
    with pytest.raises(InstabilityError, match="negative pressure"):
        sim.run()
    assert system.checked == [7]
    assert json.loads((tmp_path / "run.json").read_text())["status"] == "unstable"


def test_export_writes_the_csv_of_a_killed_run(tmp_path, capsys):
    Simulation.for_system(oscillator(), TimeConfig(end=0.05, dt=0.01),
                          OutputConfig(fields=False), run_dir=tmp_path).run()
    exported = (tmp_path / "series.csv").read_text()
    (tmp_path / "series.csv").unlink()  # as a killed run leaves it
    assert main(["export", str(tmp_path)]) == 0
    assert (tmp_path / "series.csv").read_text() == exported
