"""Field output for ParaView (core/fields_output.py), read back with meshio and by parsing the
XML: one XDMF per run across a restart, a .pvd per body with time values, 3-component vectors,
units as attributes."""

import json
import xml.etree.ElementTree as ET

import h5py
import meshio
import numpy as np
import pytest

from blastfsi.core.fields_output import read_pvd
from blastfsi.core.scene import Scene
from blastfsi.core.simulation import Simulation

DT = 1.25e-7                      # s: the tiny chamber's step (tests/core/test_plotting.py)


def _scene() -> Scene:
    """The tiny chamber of tests/core/test_plotting.py (8 × 8, stable for its 6 steps) with a
    48-point plate; snapshots at steps 0, 2, 4 and 6 (the end)."""
    return Scene.from_dict({
        "name": "paraview",
        "background": {"type": "iga_fluid", "upper": [0.2, 0.2], "elements": [8, 8],
                       "regions": [{"shape": "disc", "center": [0.05, 0.1], "radius": 0.02,
                                    "p": 5e8, "T": 3000.0}],
                       "boundaries": {"left": "slip", "right": "slip", "bottom": "slip",
                                      "top": "slip"}},
        "bodies": [{"name": "plate",
                    "solid": {"type": "pd", "geometry": {"shape": "rectangle",
                                                         "lower": [0.09, 0.08],
                                                         "upper": [0.12, 0.12],
                                                         "spacing": 0.005}},
                    "material": {"type": "elastic", "density": 2700.0,
                                 "youngs_modulus": 70e9, "poisson_ratio": 0.3}}],
        "coupling": {"type": "penalty"},
        "time": {"end": 6 * DT, "dt": DT},
        "output": {"fields_at": [2 * DT, 4 * DT], "checkpoint_every": 3}})


def _xdmf(run_dir):
    with meshio.xdmf.TimeSeriesReader(str(run_dir / "fields" / "background.xdmf")) as reader:
        points, _ = reader.read_points_cells()
        steps = [reader.read_data(k)[:2] for k in range(reader.num_steps)]
    return points, steps


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """One straight run, and one stopped after its step-3 checkpoint and restarted from it (the
    step-6 checkpoint is removed, as if the first segment had crashed after step 4)."""
    root = tmp_path_factory.mktemp("paraview")
    Simulation(_scene(), run_dir=root / "straight").run()
    Simulation(_scene(), run_dir=root / "restarted").run()
    for path in (root / "restarted" / "checkpoints").glob("ckpt_*.h5"):
        if path.name != "ckpt_00000003.h5":
            path.unlink()
    sim = Simulation(_scene(), run_dir=root / "restarted")
    sim.restore()
    sim.run()
    return root / "straight", root / "restarted"


def test_one_xdmf_holds_every_snapshot_of_a_restarted_run(runs):
    straight, restarted = runs
    assert [p.name for p in (restarted / "fields").glob("*.xdmf")] == ["background.xdmf"]
    points, steps = _xdmf(restarted)
    times = [t for t, _ in steps]
    # the snapshots of the scene: t = 0, the two fields_at times and the end; the restart from
    # step 3 wrote steps 4 and 6 again and the first segment's 4 and 6 were dropped
    assert times == pytest.approx([0.0, 2 * DT, 4 * DT, 6 * DT], rel=1e-12)
    files = [s["h5"] for s in json.loads(
        (restarted / "fields" / "snapshots.json").read_text())["snapshots"]]
    assert files == ["background.h5"] * 2 + ["background_from3.h5"] * 2
    # the restart is bit-identical, so the end snapshot equals the straight run's
    _, plain = _xdmf(straight)
    assert [t for t, _ in plain] == pytest.approx([0.0, 2 * DT, 4 * DT, 6 * DT], rel=1e-12)
    for name, values in plain[-1][1].items():
        assert np.array_equal(values, steps[-1][1][name]), name
    assert points.shape[1] == 3 and np.all(points[:, 2] == 0.0)


def test_background_vectors_have_three_components_and_fields_carry_units(runs):
    _, restarted = runs
    points, steps = _xdmf(restarted)
    u = steps[-1][1]["u"]
    assert u.shape == (len(points), 3) and np.all(u[:, 2] == 0.0) and np.any(u[:, 0] != 0.0)
    root = ET.parse(restarted / "fields" / "background.xdmf").getroot()
    units = {i.get("Name"): i.get("Value") for i in root.iter("Information")}
    # columns.FIELD_UNITS: the units of the IGA fluid's fields
    assert units == {"units:p": "Pa", "units:rho": "kg/m^3", "units:u": "m/s", "units:T": "K",
                     "units:speed": "m/s", "units:mach": "1"}
    vector = [a.get("Name") for a in root.iter("Attribute") if a.get("AttributeType") == "Vector"]
    assert set(vector) == {"u"}
    with h5py.File(restarted / "fields" / "background_from3.h5", "r") as f:
        assert f["step_0000006/p"].attrs["units"] == "Pa"
        assert f["mesh/points"].attrs["units"] == "m"


def test_each_body_has_a_pvd_with_the_snapshot_times(runs):
    straight, restarted = runs
    for run_dir in runs:
        entries = read_pvd(run_dir / "fields" / "plate.pvd")
        _, steps = _xdmf(run_dir)
        # the body is written with the background, at the same times
        assert [t for t, _ in entries] == [t for t, _ in steps]
        for _, path in entries:
            mesh = meshio.read(path)
            assert mesh.points.shape == (48, 3)          # 6 × 8 cells of 5 mm over 30 × 40 mm
            assert mesh.point_data["displacement"].shape == (48, 3)
            assert mesh.point_data["velocity"].shape == (48, 3)
    last = meshio.read(read_pvd(restarted / "fields" / "plate.pvd")[-1][1])
    first = meshio.read(read_pvd(straight / "fields" / "plate.pvd")[-1][1])
    assert np.array_equal(last.point_data["displacement"], first.point_data["displacement"])
    assert np.any(last.point_data["velocity"][:, 0] != 0.0)   # the blast has reached the plate


def test_restarting_the_same_segment_again_replaces_its_snapshots(runs, tmp_path):
    import shutil

    _, restarted = runs
    again = tmp_path / "again"
    shutil.copytree(restarted, again)
    for path in (again / "checkpoints").glob("ckpt_*.h5"):
        if path.name != "ckpt_00000003.h5":
            path.unlink()
    sim = Simulation(_scene(), run_dir=again)
    sim.restore()
    sim.run()
    before = json.loads((restarted / "fields" / "snapshots.json").read_text())["snapshots"]
    after = json.loads((again / "fields" / "snapshots.json").read_text())["snapshots"]
    assert after == before                    # steps 0, 2 (first segment), 4, 6 (from step 3)
    _, steps = _xdmf(again)
    assert [t for t, _ in steps] == pytest.approx([0.0, 2 * DT, 4 * DT, 6 * DT], rel=1e-12)
