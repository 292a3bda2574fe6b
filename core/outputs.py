"""What a run writes: its directory, time series (HDF5, CSV export), fields (XDMF/VTU),
checkpoints.

Run directory layout (one run per directory: :mod:`.rundir`)::

    RUN_DIR/
      scene.toml       the scene file as given (when read from a file)
      resolved.json    the resolved scene, every default filled in
      log.txt          the run's log
      run.json         how the run ended (``running`` while it steps), steps, wall time, memory
      series.h5        the series of record: one dataset per column, with its unit, flushed
                       every second of wall time
      series.csv       exported from series.h5 when the run ends (``blastfsi export``)
      fields/          background.xdmf (+ .h5) time series; <body>.pvd of <body>_<step>.vtu
                       point clouds (``fields_output``)
      checkpoints/     ckpt_<step>.h5, written to a temporary file and renamed (never corrupt)
      figures/         PNG figures (``blastfsi plot``)
      failure.txt      what went wrong, when a run stopped on an error
      .space_reserve   disk space held while the run steps, for the final records
"""

from __future__ import annotations

import csv
import json
import os
import time
from pathlib import Path

import h5py
import numpy as np

from .columns import describe
from .errors import CheckpointError, OutputError, one_line
from .series import SeriesTable

CHECKPOINT_FORMAT = 1
SERIES_CHUNK = 512       # rows per HDF5 chunk of a series column (4 KiB)
#: wall seconds between flushes of series.h5: a flush of every column costs about a coarse
#: chamber step, so per row it would double a run's cost (docs/benchmarks/series_flush.md); a
#: kill loses at most this long's rows from the file (a restart takes them from its checkpoint)
SERIES_FLUSH_SECONDS = 1.0


class SeriesWriter:
    """``series.h5``: one resizable, chunked float64 dataset per column, each with its ``unit``
    and ``label`` attributes (:func:`.columns.describe`), in the order the columns appeared.

    Rows come from a :class:`.series.SeriesTable`; :meth:`sync` writes them and flushes the
    file once ``flush_seconds`` (:data:`SERIES_FLUSH_SECONDS`) have passed since the last
    flush, so a killed run's file lacks at most the rows of that last stretch. The file is
    created afresh (temporary file, then rename) from the rows the table already holds, so a
    restarted run's file holds exactly the rows up to its checkpoint.
    """

    def __init__(self, path: Path, table: SeriesTable, probe_fields: dict[str, str],
                 flush_seconds: float | None = None):
        self.path, self.table, self.probe_fields = Path(path), table, probe_fields
        self.flush_seconds = SERIES_FLUSH_SECONDS if flush_seconds is None else flush_seconds
        tmp = self.path.with_name(self.path.name + ".tmp")
        self._file = h5py.File(tmp, "w", track_order=True)
        self._written = 0
        self._datasets: dict[str, list] = {}
        self.flush()
        self._file.close()
        os.replace(tmp, self.path)
        self._file = h5py.File(self.path, "a", locking=False)  # readable while it runs
        self._datasets = {}  # the handles of the closed file are dead

    def sync(self) -> None:
        """Write the new rows if the last flush is ``flush_seconds`` old."""
        if self.table.rows > self._written and \
                time.perf_counter() - self._flushed_at >= self.flush_seconds:
            self.flush()

    def flush(self) -> None:
        rows = self.table.rows
        for name in self.table.columns:
            # each column's dataset and its rows in the file, kept, and the new rows written
            # by h5py's low-level calls: a lookup by name, the shape and the selection of
            # ``dataset[a:b] = ...`` cost 9× the write (docs/benchmarks/step_overhead.md §1e)
            entry = self._datasets.get(name)
            if entry is None:
                entry = self._datasets[name] = self._open_column(name)
            dsid, start = entry
            if start < rows:
                dsid.set_extent((rows,))
                space = dsid.get_space()
                space.select_hyperslab((start,), (rows - start,))
                dsid.write(h5py.h5s.create_simple((rows - start,)), space,
                           np.ascontiguousarray(self.table.column(name, start)))
                entry[1] = rows
        self._written = rows
        self._file.flush()
        self._flushed_at = time.perf_counter()

    def _open_column(self, name: str) -> list:
        """[low-level dataset, rows it holds] of column ``name``, created if the file lacks it
        (a column that first appears now: its earlier rows are NaN)."""
        dataset = self._file.get(name)
        if dataset is None:
            info = describe(name, self.probe_fields.get(name))
            dataset = self._file.create_dataset(name, shape=(0,), maxshape=(None,),
                                                chunks=(SERIES_CHUNK,), dtype="f8")
            dataset.attrs["unit"], dataset.attrs["label"] = info.unit, info.label
        return [dataset.id, dataset.shape[0]]

    def close(self) -> None:
        if self._file is not None:
            try:
                self.flush()
            finally:
                self._file.close()
                self._file = None


def read_series(run_dir) -> dict[str, np.ndarray]:
    """A run's time series from its ``series.h5``, columns in the order they appeared.

    A run killed while flushing may hold columns of unequal length: every column is cut to the
    rows all of them hold. The file is read without HDF5's lock, so a running run can be read.
    """
    path = Path(run_dir) / "series.h5"
    try:
        with h5py.File(path, "r", locking=False) as f:
            data = {name: f[name][()] for name in f}
    except (OSError, KeyError) as err:
        raise OutputError(f"cannot read the series of {run_dir}: {err}") from None
    rows = min((len(v) for v in data.values()), default=0)
    return {name: values[:rows] for name, values in data.items()}


def series_units(run_dir) -> dict[str, str]:
    """The unit of each series column, from the attributes of ``series.h5``."""
    with h5py.File(Path(run_dir) / "series.h5", "r", locking=False) as f:
        return {name: str(f[name].attrs.get("unit", "")) for name in f}


def export_csv(run_dir) -> Path:
    """Write ``series.csv`` from ``series.h5`` (header of column names, one row per step, floats
    as ``repr`` so they read back exactly); temporary file, then rename."""
    run_dir = Path(run_dir)
    series = read_series(run_dir)
    path = run_dir / "series.csv"
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(series)
        for row in zip(*series.values()):
            writer.writerow([repr(float(v)) for v in row])
    os.replace(tmp, path)
    return path


def write_checkpoint(path: Path, state: dict, step: int, t: float, scene_json: str,
                     run_record: dict | None = None,
                     series: dict[str, np.ndarray] | None = None) -> Path:
    """Write the complete state to ``path`` atomically (temporary file, then rename).
    ``run_record`` (wall time and peak memory so far) lets a restarted run report its totals;
    ``series`` (the rows so far) lets it resume its series file exactly."""
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with h5py.File(tmp, "w") as f:
            f.attrs["format"] = CHECKPOINT_FORMAT
            f.attrs["step"] = int(step)
            f.attrs["time"] = float(t)
            f.attrs["scene"] = scene_json
            f.attrs["run_record"] = json.dumps(run_record or {})
            grp = f.create_group("state")
            for key, value in state.items():
                grp.create_dataset(key, data=np.asarray(value))
            if series is not None:
                rows = f.create_group("series", track_order=True)
                for name, values in series.items():
                    rows.create_dataset(name, data=values)
        os.replace(tmp, path)
    except OSError as err:
        tmp.unlink(missing_ok=True)
        raise CheckpointError(f"cannot write checkpoint {path}: {one_line(err)}") from None
    return path


def read_checkpoint(path) -> tuple[dict, int, float, str]:
    """Read (state, step, time, scene_json) from a checkpoint file."""
    path = Path(path)
    try:
        with h5py.File(path, "r") as f:
            if f.attrs.get("format") != CHECKPOINT_FORMAT:
                raise CheckpointError(f"{path} is not a blastfsi checkpoint of format "
                                      f"{CHECKPOINT_FORMAT}")
            state = {}
            f["state"].visititems(lambda name, obj: state.__setitem__(name, obj[()])
                                  if isinstance(obj, h5py.Dataset) else None)
            return state, int(f.attrs["step"]), float(f.attrs["time"]), str(f.attrs["scene"])
    except OSError as err:
        raise CheckpointError(f"cannot read checkpoint {path}: {err}") from None


def read_checkpoint_run_record(path) -> dict:
    """The wall time and peak memory up to a checkpoint (empty for one written before 2026-12-15,
    which did not record them)."""
    try:
        with h5py.File(Path(path), "r") as f:
            return json.loads(f.attrs.get("run_record", "{}"))
    except OSError as err:
        raise CheckpointError(f"cannot read checkpoint {path}: {err}") from None


def read_checkpoint_series(path) -> dict[str, np.ndarray] | None:
    """The series rows up to a checkpoint (None for one written before 2026-12-17)."""
    try:
        with h5py.File(Path(path), "r") as f:
            if "series" not in f:
                return None
            return {name: f["series"][name][()] for name in f["series"]}
    except OSError as err:
        raise CheckpointError(f"cannot read checkpoint {path}: {err}") from None


def latest_checkpoint(run_dir) -> Path | None:
    files = sorted((Path(run_dir) / "checkpoints").glob("ckpt_*.h5"))
    return files[-1] if files else None


def write_json(path: Path, data) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(data, indent=2, default=str))
    os.replace(tmp, path)
