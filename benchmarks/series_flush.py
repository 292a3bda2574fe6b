"""Cost of flushing series.h5 after every row, against the coarse chamber's step.

Writes ROWS rows of the coarse chamber's series columns (the 56 of
examples/chamber_detonation.toml) through the run's series writer, flushed every row
(``SERIES_FLUSH_SECONDS = 0``: a kill loses no row) and once a second (the default), each
three times, alternating. Prints and writes docs/benchmarks/series_flush.md: the cost per row
of each, and the per-row flush as a share of the coarse chamber's step (11.5 ms: 12 000 steps
in 2 min 18 s, README), of which the chamber takes a row every 10 steps.

Run: ``python benchmarks/series_flush.py [ROWS]``
"""

from __future__ import annotations

import platform
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from blastfsi.core.outputs import SeriesWriter
from blastfsi.core.series import SeriesTable

ROOT = Path(__file__).resolve().parents[1]
COLUMNS = 56          # the coarse chamber's series columns (its series.h5)
CHAMBER_STEP = 11.5e-3  # s per coarse chamber step on 2 cores (README: 12 000 steps, 2 min 18 s)
ROW_EVERY = 10        # the chamber's output.series_every


def per_row(rows: int, flush_seconds: float) -> float:
    names = [f"column_{j}" for j in range(COLUMNS)]
    values = np.random.default_rng(0).random(COLUMNS)
    with tempfile.TemporaryDirectory() as tmp:
        table = SeriesTable()
        writer = SeriesWriter(Path(tmp) / "series.h5", table, {}, flush_seconds)
        start = time.perf_counter()
        for _ in range(rows):
            table.append(dict(zip(names, values)))
            writer.sync()
        writer.close()
        return (time.perf_counter() - start) / rows


def main(rows: int = 2000) -> None:
    times = {0.0: [], 1.0: []}
    for _ in range(3):
        for flush_seconds in times:
            times[flush_seconds].append(per_row(rows, flush_seconds))
    every, batched = min(times[0.0]), min(times[1.0])
    lines = [
        "# Flushing series.h5 every row",
        "",
        f"Command: `python benchmarks/series_flush.py {rows}` on {platform.machine()}, Python "
        f"{platform.python_version()}; {COLUMNS} columns, {rows} rows, best of 3 (alternating). "
        "Measured on the shared 2-core machine under load from other work (noisy).",
        "",
        "| flush | cost per row (ms) |",
        "|---|---|",
        f"| every row | {every * 1e3:.3f} |",
        f"| once a second | {batched * 1e3:.3f} |",
        "",
        f"The per-row flush costs {(every - batched) * 1e3:.3f} ms more per row: "
        f"{(every - batched) / CHAMBER_STEP * 100:.1f} % of a coarse chamber step for a row "
        f"every step, {(every - batched) / (ROW_EVERY * CHAMBER_STEP) * 100:.2f} % with the "
        f"chamber's row every {ROW_EVERY} steps. So series.h5 is flushed once a second "
        "(`SERIES_FLUSH_SECONDS = 1`); a restart takes its rows from the checkpoint.",
    ]
    text = "\n".join(lines) + "\n"
    print(text)
    (ROOT / "docs" / "benchmarks" / "series_flush.md").write_text(text)


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 2000)
