"""Figures of runs (matplotlib, Agg backend, PNG files), after the paper's.

``plot_runs(run_dirs, out_dir)`` writes, for one run or for several (one curve or one panel per
run, labelled by its directory name):

* one PNG per time-series column the runs share (``<column>.png``);
* ``histories.png``: the pressure probes, each body's centre-of-mass x-displacement and the
  x-component of the force the fluid exerts on it (paper Figs 4–5);
* ``mass_loss.png``: normalised solid mass loss (paper Eq. 24, Figs 8, 10) from each run's
  ``fracture.csv`` (``benchmarks/fracture_stats.py``), where every run has one;
* ``fragment_sizes.png``: fragment mass fractions, largest first, from ``fragments.csv``;
* ``snapshots.png``: air speed on the background with damage (or plastic strain) on the solid
  points in the current configuration at each field snapshot (Figs 2, 6, 9);
* ``final_shape.png``: each body's points at the last snapshot over its reference outline
  (Fig 3).

``fracture_zoom(run_dir, out, start, end)`` draws a window around one crack and counts the fully
damaged points across it (Fig 7; :func:`points_across` defines the count).

Every axis is labelled with its quantity and unit: lengths in mm, time in µs or ms after the
run's length (:func:`time_axis`), series columns after :func:`.columns.describe`; the colour of
the air and of the solid has a colour bar, and the solid's points a legend.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np

from blastfsi.core.columns import describe, field_unit
from blastfsi.core.damage import FULL_DAMAGE

#: solid point fields shown on the snapshots, first one present with a non-zero value
SOLID_FIELDS = ("damage", "plastic_strain")
MM = 1e3                                   # plotted lengths are in mm


def unit_label(label: str, unit: str) -> str:
    """``label [unit]``; ``[–]`` for a dimensionless quantity, no brackets for an unknown unit."""
    if unit == "1":
        return f"{label} [–]"
    if not unit:
        return label
    return f"{label} [{unit.replace('^2', '²').replace('^3', '³')}]"


def time_axis(t_end: float) -> tuple[float, str]:
    """(factor from s, unit) of a time axis: µs for runs shorter than 1 ms, else ms."""
    return (1e6, "µs") if t_end < 1e-3 else (1e3, "ms")


def _readable_ticks(ax) -> None:
    """At most 6 ticks on each axis, without an offset (so labels never run together)."""
    from matplotlib.ticker import MaxNLocator, ScalarFormatter

    for axis in (ax.xaxis, ax.yaxis):
        if axis.get_scale() != "linear":
            continue
        axis.set_major_locator(MaxNLocator(nbins=6))
        fmt = ScalarFormatter(useOffset=False)
        fmt.set_powerlimits((-3, 4))
        axis.set_major_formatter(fmt)


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: Path) -> Path:
    if fig.get_layout_engine() is None:
        fig.tight_layout()
    fig.savefig(path)
    _pyplot().close(fig)
    return path


def plot_run(run_dir) -> list[Path]:
    """The figures of one run in ``RUN_DIR/figures``; returns the paths."""
    return plot_runs([run_dir], Path(run_dir) / "figures")


def plot_runs(run_dirs, out_dir) -> list[Path]:
    """Every figure of the module docstring that the runs' outputs allow; returns the paths."""
    from blastfsi.core.outputs import read_series

    dirs = [Path(d) for d in run_dirs]
    runs = {d.name: read_series(d) for d in dirs}
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    probes = {p["name"]: p["field"] for p in _resolved(dirs[0])["output"]["probes"]}
    paths = column_figures(runs, out, probes)
    paths.append(history_figure(dirs, out / "histories.png"))
    if all((d / "fracture.csv").exists() for d in dirs):
        paths.append(mass_loss_figure(dirs, out / "mass_loss.png"))
    if all((d / "fragments.csv").exists() for d in dirs):
        paths.append(fragment_size_figure(dirs, out / "fragment_sizes.png"))
    if all((d / "fields" / "background.xdmf").exists() for d in dirs):
        paths.append(snapshot_figure(dirs, out / "snapshots.png"))
    if all(_body_files(d) for d in dirs):
        paths.append(final_shape_figure(dirs, out / "final_shape.png"))
    return paths


def column_figures(runs: dict[str, dict], out: Path, probes: dict[str, str] | None = None
                   ) -> list[Path]:
    """One PNG per time-series column the runs share, one curve per run; ``probes`` maps a
    probe's column to the field it samples (for its unit)."""
    plt = _pyplot()
    probes = probes or {}
    columns = [c for c in next(iter(runs.values())) if all(c in s for s in runs.values())]
    scale, unit = time_axis(max(s["time"][-1] for s in runs.values()))
    paths = []
    for name in columns:
        if name in ("step", "time"):
            continue
        fig, ax = plt.subplots(figsize=(5, 3.2), dpi=120)
        for label, series in runs.items():
            ax.plot(series["time"] * scale, series[name], label=label)
        if len(runs) > 1:
            ax.legend(fontsize=7)
        info = describe(name, probes.get(name))
        ax.set_title(name, fontsize=8)
        ax.set_xlabel(f"time [{unit}]")
        ax.set_ylabel(unit_label(info.label, info.unit))
        ax.grid(alpha=0.3)
        _readable_ticks(ax)
        paths.append(_save(fig, out / f"{name}.png"))
    return paths


# -- time histories (Figs 4–5, 8, 10) ---------------------------------------------------------

def _resolved(run_dir: Path) -> dict:
    return json.loads((run_dir / "resolved.json").read_text())


def history_curves(run_dir) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """The paper's time histories of a run: {label: (t [s], value)}.

    ``p [MPa] at <probe>`` for each pressure probe, ``<body> COM x-displacement [mm]`` (the
    series' centre of mass minus its first value) and ``<body> fluid force x [kN/m]`` (the
    integrated penalty or constraint force on the body) for each body.
    """
    from blastfsi.core.outputs import read_series

    run_dir = Path(run_dir)
    series = read_series(run_dir)
    resolved = _resolved(run_dir)
    t = series["time"]
    curves = {}
    for probe in resolved["output"]["probes"]:
        if probe["field"] == "p":
            curves[f"p [MPa] at {probe['name']}"] = (t, series[probe["name"]] / 1e6)
    for body in (b["name"] for b in resolved["bodies"]):
        if f"{body}_com_x" in series:
            com = series[f"{body}_com_x"]
            curves[f"{body} COM x-displacement [mm]"] = (t, (com - com[0]) * 1e3)
        if f"{body}_fsi_force_x" in series:
            curves[f"{body} fluid force x [kN/m]"] = (t, series[f"{body}_fsi_force_x"] / 1e3)
    return curves


def history_figure(run_dirs, path: Path) -> Path:
    """One panel per history of :func:`history_curves`, one curve per run."""
    plt = _pyplot()
    per_run = {Path(d).name: history_curves(d) for d in run_dirs}
    labels = [k for k in next(iter(per_run.values()))
              if all(k in c for c in per_run.values())]
    fig, axes = plt.subplots(len(labels), 1, figsize=(6, 2.4 * max(len(labels), 1)), dpi=110,
                             squeeze=False)
    scale, unit = time_axis(max(c[k][0][-1] for c in per_run.values() for k in labels))
    for ax, label in zip(axes[:, 0], labels):
        for run, curves in per_run.items():
            t, v = curves[label]
            ax.plot(t * scale, v, label=run)
        ax.set_ylabel(label, fontsize=8)
        ax.grid(alpha=0.3)
        _readable_ticks(ax)
    axes[-1, 0].set_xlabel(f"time [{unit}]")
    if len(per_run) > 1:
        axes[0, 0].legend(fontsize=7)
    return _save(fig, path)


def _read_csv(path: Path) -> list[dict]:
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def mass_loss_history(run_dir) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """{body: (t [s], normalised mass loss)} from the run's ``fracture.csv``."""
    rows = _read_csv(Path(run_dir) / "fracture.csv")
    out = {}
    for body in dict.fromkeys(r["body"] for r in rows):
        mine = [r for r in rows if r["body"] == body]
        out[body] = (np.array([float(r["time"]) for r in mine]),
                     np.array([float(r["mass_loss"]) for r in mine]))
    return out


def mass_loss_figure(run_dirs, path: Path) -> Path:
    """Normalised solid mass loss against time, one curve per run and body."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(5, 3.2), dpi=120)
    histories = {Path(d).name: mass_loss_history(d) for d in run_dirs}
    scale, unit = time_axis(max(t[-1] for h in histories.values() for t, _ in h.values()))
    for run, history in histories.items():
        for body, (t, loss) in history.items():
            ax.plot(t * scale, loss, marker=".", label=f"{run} {body}")
    ax.set_xlabel(f"time [{unit}]")
    ax.set_ylabel(unit_label("normalised mass loss", "1"))
    _readable_ticks(ax)
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    return _save(fig, path)


def fragment_size_figure(run_dirs, path: Path) -> Path:
    """Fragment mass fractions, largest first (log scale), one curve per run and body."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(5, 3.2), dpi=120)
    for d in run_dirs:
        rows = [r for r in _read_csv(Path(d) / "fragments.csv") if int(r["points"]) > 1]
        for body in dict.fromkeys(r["body"] for r in rows):
            frac = sorted((float(r["mass_fraction"]) for r in rows if r["body"] == body),
                          reverse=True)
            ax.semilogy(np.arange(1, len(frac) + 1), frac, marker=".",
                        label=f"{Path(d).name} {body} ({len(frac)})")
    ax.set_xlabel("fragment rank (≥ 2 points)")
    ax.set_ylabel("mass fraction")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    return _save(fig, path)


# -- fields (Figs 2, 3, 6, 7, 9) --------------------------------------------------------------

def _body_files(run_dir: Path) -> dict[str, list[Path]]:
    """{body: its VTU snapshots in time order}, from the body's ``.pvd`` collection (which a
    restart keeps to one history; a run written before 2026-12-17 has none: its files in step
    order); the k-th of each matches the k-th background time (both are written by one
    ``FieldWriter.write`` call)."""
    from blastfsi.core.fields_output import read_pvd

    fields = run_dir / "fields"
    out = {}
    for body in (b["name"] for b in _resolved(run_dir)["bodies"]):
        pvd = fields / f"{body}.pvd"
        files = [path for _, path in read_pvd(pvd)] if pvd.exists() else \
            sorted(fields.glob(f"{body}_*.vtu"))
        if files:
            out[body] = files
    return out


def read_background(run_dir) -> tuple[np.ndarray, list[tuple[float, dict]]]:
    """(points (m, 2), [(t, point data)] per snapshot) of the background fields."""
    import meshio

    with meshio.xdmf.TimeSeriesReader(str(Path(run_dir) / "fields" / "background.xdmf")) as r:
        points, _ = r.read_points_cells()
        steps = []
        for k in range(r.num_steps):
            t, data, _ = r.read_data(k)
            # a run written before 2026-12-17 can hold its end twice (a due and a final snapshot)
            if not steps or float(t) > steps[-1][0]:
                steps.append((float(t), data))
    return np.asarray(points)[:, :2], steps


def read_body(path: Path) -> tuple[np.ndarray, dict]:
    """(current positions (n, 2), point data) of one body snapshot."""
    import meshio

    mesh = meshio.read(str(path))
    return np.asarray(mesh.points)[:, :2], mesh.point_data


def _solid_colour_scale(datas: list[dict]) -> tuple[str | None, float]:
    """(field, upper end of its colour scale) shared by every panel: damage 0–1, plastic strain
    0–its largest value; (None, 0) when the solids show neither."""
    for name in SOLID_FIELDS:
        if any(name in d and np.any(d[name] > 0) for d in datas):
            return name, 1.0 if name == "damage" else max(float(np.max(d[name])) for d in datas
                                                            if name in d)
    return None, 0.0


def _scatter_solid(ax, pos, data, field, vmax, **kw):
    """The solid points at ``pos`` [m], coloured by ``field`` (0–vmax) or plain grey."""
    if field is None or field not in data:
        return ax.scatter(pos[:, 0] * MM, pos[:, 1] * MM, c="0.3", linewidths=0, **kw)
    return ax.scatter(pos[:, 0] * MM, pos[:, 1] * MM, c=data[field], cmap="inferno_r",
                      vmin=0.0, vmax=vmax, linewidths=0, **kw)


def _solid_colour_bar(fig, mappable, axes, field: str) -> None:
    fig.colorbar(mappable, ax=axes, shrink=0.8,
                 label=unit_label(field.replace("_", " ") + " of the solid", field_unit(field)))


def _mm_axes(ax, lo, hi, xlabel=True, ylabel=True) -> None:
    ax.set_xlim(lo[0] * MM, hi[0] * MM)
    ax.set_ylim(lo[1] * MM, hi[1] * MM)
    ax.set_aspect("equal")
    if xlabel:
        ax.set_xlabel("x [mm]")
    if ylabel:
        ax.set_ylabel("y [mm]")
    ax.tick_params(labelsize=7)


def snapshot_figure(run_dirs, path: Path) -> Path:
    """Rows: runs; columns: snapshots after t = 0. Air speed [m/s] on the background (one colour
    scale and bar for all panels), the solid points in their current positions coloured by
    damage (or plastic strain, with its own colour bar) or grey (in the legend)."""
    plt = _pyplot()
    dirs = [Path(d) for d in run_dirs]
    data = [(read_background(d), _body_files(d)) for d in dirs]
    ncol = max(len(steps) - 1 for (_, steps), _ in data)
    solids = [[read_body(files[k + 1]) for k in range(len(steps) - 1)
               for files in bodies.values()] for (_, steps), bodies in data]
    field, vmax = _solid_colour_scale([pdata for run in solids for _, pdata in run])
    top = max(float(np.max(f["speed"])) for (_, steps), _ in data for _, f in steps[1:])
    fig, axes = plt.subplots(len(dirs), ncol, figsize=(2.8 * ncol + 1.6, 2.7 * len(dirs)),
                             dpi=110, squeeze=False, layout="constrained")
    air = solid = None
    for row, (d, ((points, steps), bodies)) in enumerate(zip(dirs, data)):
        lo, hi = points.min(axis=0), points.max(axis=0)
        for col, (t, fields) in enumerate(steps[1:]):
            ax = axes[row, col]
            air = ax.tripcolor(points[:, 0] * MM, points[:, 1] * MM, fields["speed"],
                               cmap="Blues", shading="gouraud", vmin=0.0, vmax=top)
            for files in bodies.values():
                pos, pdata = read_body(files[col + 1])
                solid = _scatter_solid(ax, pos, pdata, field, vmax, s=1.5, label="solid points")
            scale, unit = time_axis(steps[-1][0])
            ax.set_title(f"{d.name}\nt = {t * scale:.4g} {unit}", fontsize=7)
            # the background's extent: points that left the domain are not shown
            _mm_axes(ax, lo, hi, xlabel=row == len(dirs) - 1, ylabel=col == 0)
        for col in range(len(steps) - 1, ncol):
            axes[row, col].axis("off")
    fig.colorbar(air, ax=axes, shrink=0.8, label=unit_label("air speed", field_unit("speed")))
    if field is not None:
        _solid_colour_bar(fig, solid, axes, field)
    elif solid is not None:
        axes[0, 0].legend(handles=[solid], loc="upper left", fontsize=6, markerscale=4)
    return _save(fig, path)


def final_shape(run_dir, body: str) -> tuple[np.ndarray, np.ndarray, dict]:
    """(reference positions, current positions, point data) of ``body`` at its last snapshot."""
    pos, data = read_body(_body_files(Path(run_dir))[body][-1])
    return pos - np.asarray(data["displacement"])[:, :2], pos, data


def final_shape_figure(run_dirs, path: Path) -> Path:
    """Each run's bodies at the last snapshot (coloured by damage or plastic strain, with a
    colour bar) over their reference points (light grey; both in the legend), within the
    background's domain: debris that left it is counted in the title, not drawn (a few points
    far out would shrink the body to a dot)."""
    plt = _pyplot()
    dirs = [Path(d) for d in run_dirs]
    shapes = [{body: final_shape(d, body) for body in _body_files(d)} for d in dirs]
    field, vmax = _solid_colour_scale([data for run in shapes for _, _, data in run.values()])
    fig, axes = plt.subplots(1, len(dirs), figsize=(3.6 * len(dirs) + 1.2, 3.6), dpi=110,
                             squeeze=False, layout="constrained")
    current = None
    for col, (ax, d, bodies) in enumerate(zip(axes[0], dirs, shapes)):
        background = _resolved(d).get("background")
        lo = hi = None
        if background is not None:
            lo, hi = (np.asarray(background["config"][k], float) for k in ("lower", "upper"))
        outside = 0
        for ref, cur, data in bodies.values():
            reference = ax.scatter(ref[:, 0] * MM, ref[:, 1] * MM, s=1.0, c="0.85", linewidths=0,
                                   label="reference configuration")
            current = _scatter_solid(ax, cur, data, field, vmax, s=1.5,
                                     label="final configuration" + (
                                         f", coloured by {field.replace('_', ' ')}"
                                         if field else ""))
            if lo is not None:
                outside += int(np.sum(np.any((cur < lo) | (cur > hi), axis=1)))
        if lo is None:
            ax.set_aspect("equal")
            ax.set_xlabel("x [mm]")
            ax.set_ylabel("y [mm]")
        else:
            _mm_axes(ax, lo, hi, ylabel=col == 0)
        ax.set_title(d.name + (f" ({outside} points outside)" if outside else ""), fontsize=8)
        if col == 0 and current is not None:
            ax.legend(handles=[reference, current], loc="upper left", fontsize=6, markerscale=4)
    if field is not None and current is not None:
        _solid_colour_bar(fig, current, axes, field)
    return _save(fig, path)


def points_across(reference: np.ndarray, damage: np.ndarray, start, end, spacing: float,
                  full: float = FULL_DAMAGE) -> np.ndarray:
    """Indices of the fully damaged points across a crack, along a transect.

    The transect is the segment start–end in the reference configuration, drawn across the
    crack. A point is counted when its reference position projects onto the segment, lies within
    ``spacing``/2 of it (a strip one point wide), and its damage is at least ``full``. The count
    is the damage-band width in points (paper Fig. 7).
    """
    a, b = np.asarray(start, float), np.asarray(end, float)
    axis = b - a
    length = float(np.linalg.norm(axis))
    axis /= length
    rel = np.asarray(reference, float) - a
    along = rel @ axis
    off = np.abs(rel @ np.array([-axis[1], axis[0]]))
    hit = (along >= 0) & (along <= length) & (off <= 0.5 * spacing) & (damage >= full)
    return np.nonzero(hit)[0]


def fracture_zoom(run_dir, path: Path, start, end, body: str | None = None,
                  margin: float = 4.0) -> int:
    """Fig 7: the points of ``body`` at the last snapshot near the transect start–end (reference
    coordinates), coloured by damage in the current configuration, the counted points ringed;
    writes ``path`` and returns the count of :func:`points_across`."""
    plt = _pyplot()
    run_dir = Path(run_dir)
    resolved = _resolved(run_dir)
    spec = next(b for b in resolved["bodies"] if body in (None, b["name"]))
    ref, cur, data = final_shape(run_dir, spec["name"])
    spacing = float(spec["solid"]["config"]["geometry"]["spacing"])
    damage = np.asarray(data["damage"])
    hits = points_across(ref, damage, start, end, spacing)
    a, b = np.asarray(start, float), np.asarray(end, float)
    lo = np.minimum(a, b) - margin * spacing
    hi = np.maximum(a, b) + margin * spacing
    near = np.all((ref >= lo) & (ref <= hi), axis=1)
    fig, ax = plt.subplots(figsize=(4.2, 4.0), dpi=120)
    sc = ax.scatter(cur[near, 0] * 1e3, cur[near, 1] * 1e3, c=damage[near], cmap="inferno_r",
                    vmin=0.0, vmax=1.0, s=18, linewidths=0)
    ax.scatter(cur[hits, 0] * 1e3, cur[hits, 1] * 1e3, s=60, facecolors="none",
               edgecolors="tab:blue", linewidths=0.8)
    fig.colorbar(sc, ax=ax, shrink=0.8, label="damage")
    ax.set_title(f"{run_dir.name}: {len(hits)} fully damaged points across", fontsize=8)
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("y [mm]")
    ax.set_aspect("equal")
    _save(fig, Path(path))
    return len(hits)
