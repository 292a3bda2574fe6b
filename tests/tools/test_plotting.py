"""The paper's figures (tools/plotting.py) on a tiny coupled run made here, and the fracture
statistics of benchmarks/fracture_stats.py on its checkpoints: each writes a non-empty PNG and
the numbers it returns are checked against the run's own data."""

import csv
import pathlib
import shutil
import sys

import meshio
import numpy as np
import pytest

from blastfsi.core.outputs import read_series
from blastfsi.core.scene import Scene
from blastfsi.core.simulation import Simulation
from blastfsi.tools import plotting

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "benchmarks"))
import fracture_stats  # noqa: E402

H = 5e-3                                 # bar spacing: 12 × 6 points on the 60 × 30 mm bar
BAR = ((0.09, 0.085), (0.15, 0.115))     # SCENES.md §1 bar, lower and upper corners [m]
AMBIENT_P = 101325.0                     # SCENES.md ambient pressure [Pa]


def _tiny_scene(damage: bool) -> Scene:
    """The chamber of SCENES.md §1 on an 8 × 8 grid with a 72-point bar, 6 penalty steps."""
    body = {"name": "bar",
            "solid": {"type": "pd", "geometry": {"shape": "rectangle", "lower": list(BAR[0]),
                                                 "upper": list(BAR[1]), "spacing": H}},
            "material": {"type": "j2", "density": 2700.0, "youngs_modulus": 70e9,
                         "poisson_ratio": 0.3, "yield_stress": 150e6,
                         "hardening_modulus": 500e6}}
    if damage:
        body["damage"] = {"type": "ductile", "eps_th": 0.18, "eps_cr": 0.2}
    return Scene.from_dict({
        "name": "tiny",
        "background": {"type": "iga_fluid", "upper": [0.2, 0.2], "elements": [8, 8],
                       "ambient": {"p": AMBIENT_P, "T": 288.15},
                       "regions": [{"shape": "disc", "center": [0.05, 0.1], "radius": 0.02,
                                    "p": 5e8, "T": 3000.0}],
                       "boundaries": {"left": "slip", "right": "slip", "bottom": "slip",
                                      "top": "slip"}},
        "bodies": [body],
        "coupling": {"type": "penalty", "beta": 1.0},
        "time": {"end": 6 * 1.25e-7, "dt": 1.25e-7},
        "output": {"series_every": 1, "fields_at": [3 * 1.25e-7], "checkpoint_every": 3,
                   "probes": [{"name": "p_wall", "field": "p", "point": [0.2, 0.1]}]},
    })


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    path = tmp_path_factory.mktemp("runs") / "tiny"
    Simulation(_tiny_scene(damage=True), run_dir=path).run()
    return path


def _png(path):
    assert path.exists() and path.suffix == ".png" and path.stat().st_size > 1000
    return path


def _read_csv(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def test_plot_runs_writes_every_figure_the_outputs_allow(run_dir, tmp_path):
    paths = plotting.plot_runs([run_dir], tmp_path / "one")
    names = {p.name for p in paths}
    assert {"histories.png", "snapshots.png", "final_shape.png", "p_wall.png"} <= names
    assert "mass_loss.png" not in names          # no fracture.csv yet
    for p in paths:
        _png(p)
    other = tmp_path / "tiny_copy"
    shutil.copytree(run_dir, other)
    both = plotting.plot_runs([run_dir, other], tmp_path / "two")
    assert {p.name for p in both} == names


def test_history_curves_match_the_bodys_field_output(run_dir):
    curves = plotting.history_curves(run_dir)
    assert set(curves) == {"p [MPa] at p_wall", "bar COM x-displacement [mm]",
                           "bar fluid force x [kN/m]"}
    t, p = curves["p [MPa] at p_wall"]
    # at t = 0 the right wall is in the ambient gas, 30 mm from the charge
    assert t[0] == 0.0 and p[0] == pytest.approx(AMBIENT_P / 1e6, rel=1e-9)
    # the bar's points have equal masses: its COM displacement is the mean point displacement
    # of the last VTU snapshot, written by the solid, not by the series
    last = sorted((run_dir / "fields").glob("bar_*.vtu"))[-1]
    ux = meshio.read(last).point_data["displacement"][:, 0]
    t, dx = curves["bar COM x-displacement [mm]"]
    assert dx[0] == 0.0 and dx[-1] == pytest.approx(ux.mean() * 1e3, rel=1e-9)
    t, f = curves["bar fluid force x [kN/m]"]
    assert f[-1] == pytest.approx(read_series(run_dir)["bar_fsi_force_x"][-1] / 1e3, rel=1e-15)
    assert f[-1] > 0                              # the blast pushes the bar towards +x


def test_final_shape_recovers_the_reference_grid(run_dir):
    ref, cur, data = plotting.final_shape(run_dir, "bar")
    # cell centroids of the 12 × 6 grid of 5 mm cells over the bar (SCENES.md §1)
    xs = BAR[0][0] + H * (np.arange(12) + 0.5)
    ys = BAR[0][1] + H * (np.arange(6) + 0.5)
    grid = np.array([(x, y) for x in xs for y in ys])
    np.testing.assert_allclose(np.sort(ref, axis=0), np.sort(grid, axis=0), atol=1e-12)
    assert np.any(cur != ref)
    _png(plotting.final_shape_figure([run_dir], run_dir / "shape.png"))


def test_final_shape_is_drawn_in_the_domain_and_counts_the_points_outside(run_dir, tmp_path,
                                                                          monkeypatch):
    """With the domain's right side moved to x = 0.12 m, half the bar's 12 columns (SCENES.md §1
    bar from 0.09 to 0.15 m, 5 mm cells) lie outside it: 6 × 6 = 36 points."""
    import json

    shrunk = tmp_path / "shrunk"
    shutil.copytree(run_dir, shrunk)
    resolved = json.loads((shrunk / "resolved.json").read_text())
    resolved["background"]["config"]["upper"] = [0.12, 0.2]
    (shrunk / "resolved.json").write_text(json.dumps(resolved))
    figures = []
    monkeypatch.setattr(plotting, "_save", lambda fig, path: figures.append(fig) or path)
    plotting.final_shape_figure([shrunk], tmp_path / "shape.png")
    ax = figures[0].axes[0]
    # in mm
    assert ax.get_xlim() == pytest.approx((0.0, 120.0)) and ax.get_ylim() == pytest.approx((0, 200))
    assert ax.get_title() == "shrunk (36 points outside)"


def test_snapshots_start_from_gas_at_rest(run_dir):
    points, steps = plotting.read_background(run_dir)
    # snapshots at t = 0, at step 3 (fields_at) and at the end (step 6), dt = 125 ns
    np.testing.assert_allclose([t for t, _ in steps], [0.0, 3 * 1.25e-7, 6 * 1.25e-7],
                               rtol=1e-12)
    assert np.max(np.abs(steps[0][1]["speed"])) == 0.0      # the initial gas is at rest
    assert np.max(steps[-1][1]["speed"]) > 0.0
    assert points.shape[1] == 2


def test_points_across_counts_a_band_of_known_width():
    # a 20 × 10 grid of spacing 1; columns 7, 8, 9 fully damaged, column 10 at 0.98 (not full)
    h = 1.0
    xy = np.array([(i + 0.5, j + 0.5) for i in range(20) for j in range(10)])
    col = np.floor(xy[:, 0]).astype(int)
    damage = np.where((col >= 7) & (col <= 9), 1.0, 0.0) + np.where(col == 10, 0.98, 0.0)
    across = plotting.points_across(xy, damage, (0.0, 4.5), (20.0, 4.5), h)
    assert sorted(col[across]) == [7, 8, 9] and np.all(xy[across, 1] == 4.5)
    # a transect that stops inside the band (past x = 8.5) counts only what it crosses
    assert len(plotting.points_across(xy, damage, (0.0, 4.5), (8.7, 4.5), h)) == 2
    # one row up, shifted by less than h/2: the same row of points
    assert len(plotting.points_across(xy, damage, (0.0, 4.9), (20.0, 4.9), h)) == 3


def test_fracture_zoom_counts_a_band_written_into_the_snapshot(run_dir, tmp_path):
    copy = tmp_path / "banded"
    shutil.copytree(run_dir, copy)
    last = sorted((copy / "fields").glob("bar_*.vtu"))[-1]
    mesh = meshio.read(last)
    ref = mesh.points[:, :2] - mesh.point_data["displacement"][:, :2]
    # the 4th and 5th columns of bar points (x = 107.5, 112.5 mm) made fully damaged
    band = np.abs(ref[:, 0] - 0.110) < H
    mesh.point_data["damage"] = np.where(band, 1.0, 0.0)
    meshio.write(last, mesh)
    count = plotting.fracture_zoom(copy, tmp_path / "zoom.png", (0.09, 0.1025), (0.15, 0.1025))
    assert count == 2
    _png(tmp_path / "zoom.png")


def test_fracture_stats_on_checkpoints_and_their_figures(run_dir, tmp_path):
    copy = tmp_path / "stats"
    shutil.copytree(run_dir, copy)
    paths = fracture_stats.write_fracture_stats(copy)
    assert [p.name for p in paths] == ["fracture.csv", "fragments.csv"]
    history = _read_csv(copy / "fracture.csv")
    # checkpoints at steps 3 and 6 (checkpoint_every = 3): the bar is intact, one fragment
    assert [int(r["step"]) for r in history] == [3, 6]
    assert all(float(r["mass_loss"]) == 0.0 and float(r["fragments"]) == 1.0 for r in history)
    fragments = _read_csv(copy / "fragments.csv")
    assert len(fragments) == 1 and int(fragments[0]["points"]) == 72
    # its velocity is the bar's momentum over its mass at the last series row (step 6)
    series = read_series(copy)
    vx = series["bar_momentum_x"][-1] / series["bar_mass"][-1]
    assert float(fragments[0]["vx"]) == pytest.approx(vx, rel=1e-9)
    t, loss = plotting.mass_loss_history(copy)["bar"]
    np.testing.assert_allclose(t, [3 * 1.25e-7, 6 * 1.25e-7], rtol=1e-12)
    figures = plotting.plot_run(copy)           # one run: into its own figures/
    assert {p.parent for p in figures} == {copy / "figures"}
    assert {"mass_loss.png", "fragment_sizes.png"} <= {_png(p).name for p in figures}


def test_scene_from_run_is_the_scene_that_ran(run_dir):
    assert fracture_stats.scene_from_run(run_dir) == _tiny_scene(damage=True)


@pytest.fixture
def figures(monkeypatch):
    """Figures handed to plotting._save, kept open for their matplotlib objects (then closed)."""
    import matplotlib.pyplot as plt

    monkeypatch.setitem(plt.rcParams, "figure.max_open_warning", 0)   # one per column
    kept = {}
    monkeypatch.setattr(plotting, "_save", lambda fig, path: kept.setdefault(
        pathlib.Path(path).name, fig) and path)
    yield kept
    for fig in kept.values():
        plt.close(fig)


def _tick_labels_apart(fig, ax):
    """The x tick labels in view, drawn, do not overlap (``0.00050.0010`` did)."""
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    lo, hi = sorted(ax.get_xlim())
    boxes = sorted((t.get_window_extent(renderer) for t in ax.get_xticklabels()
                    if t.get_text() and lo <= t.get_position()[0] <= hi), key=lambda b: b.x0)
    return len(boxes) >= 2 and all(a.x1 < b.x0 for a, b in zip(boxes, boxes[1:]))


def _colour_bar_labels(fig):
    return {ax.get_ylabel() for ax in fig.axes if hasattr(ax, "_colorbar")}


def test_time_axis_follows_the_runs_length():
    assert plotting.time_axis(4e-6) == (1e6, "µs")      # the 4 µs run
    assert plotting.time_axis(1.5e-3) == (1e3, "ms")    # examples/chamber_detonation.toml's end


def test_column_figures_are_labelled_from_the_column_metadata(run_dir, tmp_path, figures):
    plotting.plot_runs([run_dir], tmp_path)
    # the tiny run lasts 6 × 0.125 µs: a µs axis (core/columns.py gives label and unit)
    mass = figures["fluid_mass.png"].axes[0]
    assert (mass.get_xlabel(), mass.get_ylabel()) == ("time [µs]", "fluid mass [kg/m]")
    assert figures["p_wall.png"].axes[0].get_ylabel() == "p at probe p_wall [Pa]"
    assert figures["bar_com_x.png"].axes[0].get_ylabel() == "centre of mass of bar, x [m]"
    for name, fig in figures.items():
        for ax in (a for a in fig.axes if a.get_xlabel() and not hasattr(a, "_colorbar")):
            assert _tick_labels_apart(fig, ax), name
            assert ax.xaxis.get_offset_text().get_text() == "", name   # no "+1e-7" offset
    histories = figures["histories.png"].axes
    assert histories[-1].get_xlabel() == "time [µs]"


def test_snapshots_have_mm_axes_and_colour_bars_with_field_and_unit(run_dir, tmp_path,
                                                                    figures):
    plotting.snapshot_figure([run_dir], tmp_path / "snapshots.png")
    fig = figures.pop("snapshots.png")
    panels = [ax for ax in fig.axes if not hasattr(ax, "_colorbar") and ax.axison]
    assert panels and panels[0].get_xlabel() == "x [mm]" and panels[0].get_ylabel() == "y [mm]"
    # the 0.2 m chamber, in mm
    assert panels[0].get_xlim() == pytest.approx((0.0, 200.0))
    # the 6-step run has neither damage nor plastic strain: grey points in a legend
    assert _colour_bar_labels(fig) == {"air speed [m/s]"}
    assert [t.get_text() for t in panels[0].get_legend().get_texts()] == ["solid points"]
    damaged = _with_planted_damage(run_dir, tmp_path / "damaged")
    plotting.snapshot_figure([damaged], tmp_path / "snapshots.png")
    assert _colour_bar_labels(figures["snapshots.png"]) == {"air speed [m/s]",
                                                            "damage of the solid [–]"}


def _with_planted_damage(run_dir, out):
    """A copy of the run whose last bar snapshot carries damage 0…1 (the 6-step run breaks
    nothing), to draw the coloured solid."""
    shutil.copytree(run_dir, out)
    last = plotting._body_files(out)["bar"][-1]
    mesh = meshio.read(last)
    mesh.point_data["damage"] = np.linspace(0.0, 1.0, len(mesh.points))
    meshio.write(last, mesh)
    return out


def test_final_shape_has_a_legend_and_a_colour_bar(run_dir, tmp_path, figures):
    plotting.final_shape_figure([run_dir], tmp_path / "final_shape.png")
    ax = figures.pop("final_shape.png").axes[0]
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("x [mm]", "y [mm]")
    # the 6-step run has neither damage nor plastic strain: grey points, no colour bar
    assert [t.get_text() for t in ax.get_legend().get_texts()] == [
        "reference configuration", "final configuration"]
    damaged = _with_planted_damage(run_dir, tmp_path / "damaged")
    plotting.final_shape_figure([damaged], tmp_path / "final_shape.png")
    fig = figures["final_shape.png"]
    assert [t.get_text() for t in fig.axes[0].get_legend().get_texts()] == [
        "reference configuration", "final configuration, coloured by damage"]
    assert _colour_bar_labels(fig) == {"damage of the solid [–]"}


def test_every_series_column_of_a_run_is_described(run_dir):
    """core/columns.py names every column the tiny coupled run writes (none falls through to its
    bare name), and docs/series_columns.md is the page that module generates."""
    from blastfsi.core import columns

    probes = {"p_wall": "p"}                     # _tiny_scene's probe
    for name in read_series(run_dir):
        info = columns.describe(name, probes.get(name))
        assert info.label != name or name in ("step", "time"), name
        assert info.unit, name
    page = pathlib.Path(__file__).resolve().parents[2] / "docs" / "series_columns.md"
    assert page.read_text(encoding="utf-8") == columns.markdown()
