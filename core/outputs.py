"""What a run writes: its directory, time series (HDF5 + CSV), fields (XDMF/VTU), checkpoints.

Run directory layout::

    RUN_DIR/
      scene.toml       the scene file as given (when read from a file)
      resolved.json    the resolved scene, every default filled in
      log.txt          the run's log
      series.csv       one row per series step, flushed row by row (survives a crash)
      series.h5        the same columns as HDF5 datasets (flushed at checkpoints and at the end)
      fields/          background.xdmf (+ .h5) time series; <body>.pvd of <body>_<step>.vtu
                       point clouds (``fields_output``)
      checkpoints/     ckpt_<step>.h5, written to a temporary file and renamed (never corrupt)
      figures/         PNG figures (``blastfsi plot``)
      failure.txt      what went wrong, when a run stopped unstable
"""

from __future__ import annotations

import csv
import json
import logging
import os
from pathlib import Path

import h5py
import numpy as np

from .errors import CheckpointError

log = logging.getLogger(__name__)

CHECKPOINT_FORMAT = 1


class SeriesWriter:
    """Scalar time series: a CSV appended and flushed per row, and an HDF5 copy."""

    def __init__(self, directory: Path, resume_from_step: int | None = None):
        self.csv_path = directory / "series.csv"
        self.h5_path = directory / "series.h5"
        self.columns: list[str] | None = None
        self.rows: list[list[float]] = []
        if resume_from_step is not None and self.csv_path.exists():
            self._truncate_after(resume_from_step)
        self._file = None
        self._writer = None

    def _truncate_after(self, step: int) -> None:
        """On restart keep the rows up to the checkpoint's step, so none is duplicated."""
        with open(self.csv_path, newline="") as fh:
            reader = csv.reader(fh)
            header = next(reader, None)
            kept = [row for row in reader if row and int(float(row[0])) <= step]
        if header:
            self.columns = header
            self.rows = [[float(v) for v in row] for row in kept]
            with open(self.csv_path, "w", newline="") as fh:
                w = csv.writer(fh)
                w.writerow(header)
                w.writerows(kept)

    def append(self, values: dict[str, float]) -> None:
        if self.columns is None:
            self.columns = list(values)
        if self._file is None:
            new = not self.csv_path.exists() or self.csv_path.stat().st_size == 0
            self._file = open(self.csv_path, "a", newline="")
            self._writer = csv.writer(self._file)
            if new:
                self._writer.writerow(self.columns)
        row = [float(values.get(c, np.nan)) for c in self.columns]
        self.rows.append(row)
        self._writer.writerow([repr(v) for v in row])
        self._file.flush()

    def flush_h5(self) -> None:
        if not self.rows:
            return
        data = np.asarray(self.rows)
        tmp = self.h5_path.with_suffix(".h5.tmp")
        with h5py.File(tmp, "w") as f:
            for j, name in enumerate(self.columns):
                f.create_dataset(name, data=data[:, j])
        os.replace(tmp, self.h5_path)

    def close(self) -> None:
        self.flush_h5()
        if self._file is not None:
            self._file.close()
            self._file = None


def read_series(run_dir) -> dict[str, np.ndarray]:
    """Read a run's time series (from HDF5 if complete, else from the CSV)."""
    run_dir = Path(run_dir)
    csv_path = run_dir / "series.csv"
    with open(csv_path, newline="") as fh:
        reader = csv.reader(fh)
        header = next(reader)
        rows = [[float(v) for v in row] for row in reader if row]
    data = np.asarray(rows).reshape(len(rows), len(header))
    return {name: data[:, j] for j, name in enumerate(header)}


def write_checkpoint(path: Path, state: dict, step: int, t: float, scene_json: str,
                     run_record: dict | None = None) -> Path:
    """Write the complete state to ``path`` atomically (temporary file, then rename).
    ``run_record`` (wall time and peak memory so far) lets a restarted run report its totals."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    try:
        with h5py.File(tmp, "w") as f:
            f.attrs["format"] = CHECKPOINT_FORMAT
            f.attrs["step"] = int(step)
            f.attrs["time"] = float(t)
            f.attrs["scene"] = scene_json
            f.attrs["run_record"] = json.dumps(run_record or {})
            grp = f.create_group("state")
            for key, value in state.items():
                grp.create_dataset(key, data=np.asarray(value))
        os.replace(tmp, path)
    except OSError as err:
        raise CheckpointError(f"cannot write checkpoint {path}: {err}") from None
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


def latest_checkpoint(run_dir) -> Path | None:
    files = sorted((Path(run_dir) / "checkpoints").glob("ckpt_*.h5"))
    return files[-1] if files else None


def write_json(path: Path, data) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(data, indent=2, default=str))
    os.replace(tmp, path)
