"""Quantities of interest: one number per run from a column of its time series.

A column is any name in the run's ``series.csv`` header: ``time``, ``dt``, the probes by their
names, and the system's integrals (``fluid_mass``, ``<body>_com_x``, ``<body>_fsi_impulse_x``,
…). ``stat`` picks the number: the value at the final row, the maximum or minimum over the run,
or the value linearly interpolated at ``time``; ``minus_initial`` first subtracts the column's
value at the first row (a displacement from a position, a change of an integral).
"""

from __future__ import annotations

from typing import Literal

import attrs
import numpy as np

from blastfsi.core.config import meta, non_negative
from blastfsi.core.errors import SceneError, did_you_mean

END_TOLERANCE = 1e-9  # relative: a series' last time equals the end time to round-off


@attrs.frozen
class Qoi:
    """``column`` of the series reduced by ``stat`` (``at`` needs ``time``)."""

    column: str = attrs.field(metadata=meta("series column, as in the run's series.csv header"))
    stat: Literal["final", "max", "min", "at"] = attrs.field(
        default="final", metadata=meta("final value, max or min over the run, or value at time"))
    time: float | None = attrs.field(default=None, validator=non_negative,
                                     metadata=meta("time of stat = 'at'", "s"))
    minus_initial: bool = attrs.field(default=False,
                                      metadata=meta("subtract the column's first value"))

    def __attrs_post_init__(self):
        if (self.stat == "at") != (self.time is not None):
            raise ValueError("time = ... is needed with stat = 'at' and only with it")

    def check(self, name: str, columns, end_time: float) -> None:
        """Raise SceneError unless this QoI can be taken from a run with these series columns."""
        if self.column not in columns:
            raise SceneError(f"qoi.{name}.column", "not a column of the run's series",
                             value=self.column, hint=did_you_mean(self.column, columns))
        if self.time is not None and self.time > end_time * (1 + END_TOLERANCE):
            raise SceneError(f"qoi.{name}.time", f"after the run's end time {end_time:g} s",
                             value=self.time, hint="use a time within the run")

    def evaluate(self, series: dict[str, np.ndarray]) -> float:
        """The QoI of one run's series (``read_series``); NaN when ``time`` lies outside it."""
        values = series[self.column]
        if self.minus_initial:
            values = values - values[0]
        if self.stat == "final":
            return float(values[-1])
        if self.stat == "max":
            return float(np.max(values))
        if self.stat == "min":
            return float(np.min(values))
        t = series["time"]
        if not t[0] <= self.time <= t[-1] * (1 + END_TOLERANCE):
            return float("nan")
        return float(np.interp(self.time, t, values))
