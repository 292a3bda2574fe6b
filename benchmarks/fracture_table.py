"""The fracture examples' table for docs/reproduction.md, from finished run directories.

    python benchmarks/fracture_table.py LABEL=RUN_DIR [LABEL=RUN_DIR ...]

Needs each run's ``fracture.csv`` and ``fragments.csv`` (``benchmarks/fracture_stats.py``).
Prints one Markdown row per run: final mass loss (paper Eq. 24), fragment count (≥ 2 points),
debris points, largest and median fragment mass fractions, mass-weighted mean fragment speed,
and, for the ductile block, the damage-band width at its four corner cracks: the fully damaged
points (``core.plotting.points_across``) on the row of points nearest to 37.5 mm from the
block's centre (mid-way along the 45° corner cracks), between 25 and 50 mm from the centre, in
each quadrant. The upper-right corner's zoom is written to ``RUN_DIR/figures/zoom.png`` (Fig 7).
"""

from __future__ import annotations

import csv
import json
import sys
from pathlib import Path

import numpy as np

from blastfsi.core.plotting import final_shape, fracture_zoom, points_across

#: the ductile block's corner transects, as offsets from its centre [m] (docs/examples.md)
ROW_OFFSET, INNER, OUTER = 0.0375, 0.025, 0.05


def _last_rows(path: Path) -> list[dict]:
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    last = rows[-1]["step"]
    return [r for r in rows if r["step"] == last]


def corner_bands(run_dir: Path, body: dict) -> list[int]:
    """Fully damaged points across the crack of each corner (upper right, upper left, lower
    left, lower right) of a ``hollow_square`` body; writes the upper-right zoom figure."""
    geometry = body["solid"]["config"]["geometry"]
    c = np.asarray(geometry["center"], float)
    ref, _, data = final_shape(run_dir, body["name"])
    rows = np.unique(np.round(ref[:, 1] - c[1], 9))
    dy = float(rows[np.argmin(np.abs(rows - ROW_OFFSET))])
    counts = []
    for sx, sy in ((1, 1), (-1, 1), (-1, -1), (1, -1)):
        start = c + (sx * INNER, sy * dy)
        end = c + (sx * OUTER, sy * dy)
        counts.append(len(points_across(ref, np.asarray(data["damage"]), start, end,
                                        float(geometry["spacing"]))))
    (run_dir / "figures").mkdir(exist_ok=True)
    fracture_zoom(run_dir, run_dir / "figures" / "zoom.png", c + (INNER, dy), c + (OUTER, dy),
                  body["name"], margin=6.0)
    return counts


def row(label: str, run_dir: Path) -> str:
    resolved = json.loads((run_dir / "resolved.json").read_text())
    cells = []
    for r in _last_rows(run_dir / "fracture.csv"):
        body = next(b for b in resolved["bodies"] if b["name"] == r["body"])
        bands = ""
        if body["solid"]["config"]["geometry"]["shape"] == "hollow_square":
            bands = " / ".join(str(n) for n in corner_bands(run_dir, body))
        cells.append(f"| {label} | {float(r['time']) * 1e6:.0f} | "
                     f"{float(r['mass_loss']):.4f} | {int(float(r['fragments']))} | "
                     f"{int(float(r['debris_points']))} | "
                     f"{float(r['largest_mass_fraction']):.3f} | "
                     f"{float(r['median_mass_fraction']):.4f} | "
                     f"{float(r['mean_speed']):.0f} | {bands} |")
    return "\n".join(cells)


def main(args):
    print("| run | t [µs] | mass loss | fragments (≥ 2 points) | debris points | largest "
          "fragment (mass fraction) | median fragment | mean fragment speed [m/s] | "
          "band width at the 4 corners [points] |")
    print("|---|---|---|---|---|---|---|---|---|")
    for item in args:
        label, path = item.rsplit("=", 1)
        print(row(label, Path(path)))


if __name__ == "__main__":
    main(sys.argv[1:])
