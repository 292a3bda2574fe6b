"""A run's time series in memory: one growable float64 column per name, rows appended in order.

Columns may first appear after row 0 (a coupling's budget columns exist only once it has
stepped); their earlier rows are NaN. The table is what ``Simulation.series`` shows, what the
series file is written from, and what a checkpoint carries, so a restart resumes the series
exactly whatever the file on disk holds.
"""

from __future__ import annotations

import numpy as np


class SeriesTable:
    """Rows of named float columns; ``columns`` keeps the order in which names first appeared."""

    def __init__(self, capacity: int = 256):
        self.columns: list[str] = []
        self._data: dict[str, np.ndarray] = {}
        self._capacity = capacity
        self.rows = 0

    def append(self, row: dict[str, float]) -> None:
        if self.rows == self._capacity:
            self._capacity *= 2
            for name, values in self._data.items():
                self._data[name] = _grown(values, self._capacity)
        for name in row:
            if name not in self._data:
                self.columns.append(name)
                self._data[name] = np.full(self._capacity, np.nan)
        for name, values in self._data.items():
            values[self.rows] = row.get(name, np.nan)
        self.rows += 1

    def column(self, name: str, start: int = 0) -> np.ndarray:
        """Rows ``start:`` of column ``name`` (a view: copy it to keep it past the next append)."""
        return self._data[name][start:self.rows]

    def as_dict(self) -> dict[str, np.ndarray]:
        """Every column, each a read-only view of its filled rows."""
        out = {}
        for name in self.columns:
            view = self.column(name)
            view.flags.writeable = False
            out[name] = view
        return out

    def last(self, name: str, default: float = np.nan) -> float:
        return float(self._data[name][self.rows - 1]) if self.rows and name in self._data \
            else default

    @classmethod
    def from_columns(cls, columns: dict[str, np.ndarray]) -> SeriesTable:
        """A table holding ``columns`` (equal lengths, in the dict's order)."""
        rows = len(next(iter(columns.values()))) if columns else 0
        table = cls(capacity=max(256, rows))
        for name, values in columns.items():
            table.columns.append(name)
            table._data[name] = _grown(np.asarray(values, float), table._capacity)
        table.rows = rows
        return table


def _grown(values: np.ndarray, capacity: int) -> np.ndarray:
    out = np.full(capacity, np.nan)
    out[:min(len(values), capacity)] = values[:capacity]
    return out
