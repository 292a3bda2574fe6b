"""The study's summary table: one row per run, rewritten (CSV and HDF5) as runs finish.

Rows start as ``pending`` with their parameters; a result record fills status, message, QoIs,
wall time, peak memory, steps, final time and the step a resumed run started from. Both files
are written to a temporary name and renamed, so a reader never sees half a table.
"""

from __future__ import annotations

import csv
import math
import os
from pathlib import Path

import h5py
import numpy as np

from .spec import Study

CSV_NAME, H5_NAME = "summary.csv", "summary.h5"


class Summary:
    """The table of one study in ``directory``; :meth:`record` a result, then :meth:`write`."""

    def __init__(self, study: Study, directory: Path):
        self.study, self.directory = study, Path(directory)
        self.columns = study.columns()
        self.rows = {p.slug: {"run": p.slug, **dict(p.params), "status": "pending"}
                     for p in study.points}

    def record(self, result: dict) -> None:
        row = self.rows[result["run"]]
        row.update({k: result.get(k) for k in ("status", "message", "wall_time_s",
                                               "peak_rss_mib", "steps", "t_end",
                                               "resumed_from_step")})
        row.update(result.get("qois", {}))

    def failed(self) -> list[str]:
        """Slugs of the runs that ended in a failure."""
        return [s for s, r in self.rows.items() if r["status"] not in ("done", "pending")]

    def write(self) -> None:
        self.directory.mkdir(parents=True, exist_ok=True)
        table = [[row.get(c) for c in self.columns] for row in self.rows.values()]
        _replace(self.directory / CSV_NAME, lambda tmp: _write_csv(tmp, self.columns, table))
        _replace(self.directory / H5_NAME, lambda tmp: _write_h5(tmp, self.study, self.columns,
                                                                 table))


def _replace(path: Path, write) -> None:
    tmp = path.with_name(path.name + ".tmp")
    write(tmp)
    os.replace(tmp, path)


def _write_csv(path: Path, columns, table) -> None:
    with open(path, "w", newline="") as fh:
        out = csv.writer(fh)
        out.writerow(columns)
        out.writerows([["" if v is None else repr(v) if isinstance(v, float) else v for v in row]
                       for row in table])


def _write_h5(path: Path, study: Study, columns, table) -> None:
    """One dataset per column: float64 (NaN where empty) or UTF-8 strings."""
    with h5py.File(path, "w") as f:
        f.attrs["study"] = study.name
        f.attrs["scene"] = str(study.scene_path)
        for j, name in enumerate(columns):
            values = [row[j] for row in table]
            if all(v is None or _is_number(v) for v in values):
                f.create_dataset(name, data=np.array([math.nan if v is None else float(v)
                                                      for v in values]))
            else:
                f.create_dataset(name, data=["" if v is None else str(v) for v in values],
                                 dtype=h5py.string_dtype())


def _is_number(value) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)
