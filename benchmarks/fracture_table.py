"""The fracture examples' table for docs/reproduction.md, from finished run directories.

    python benchmarks/fracture_table.py LABEL=RUN_DIR [LABEL=RUN_DIR ...]

Needs each run's ``fracture.csv`` and ``fragments.csv`` (``benchmarks/fracture_stats.py``).
Prints one Markdown row per run: final mass loss (paper Eq. 24), fragment count (≥ 2 points),
debris points, largest and median fragment mass fractions, mass-weighted mean fragment speed,
and, for the ductile block, the damage-band width at its four corner cracks: in each quadrant,
the fully damaged points (``tools.plotting.points_across``) on each row of points between 30 and
45 mm from the block's centre (the middle of the 45° corner cracks), counted between 25 and 50 mm
from the centre, averaged over those rows. The upper-right corner's zoom, on the row nearest to
37.5 mm, is written to ``RUN_DIR/figures/zoom.png`` (Fig 7).
"""

from __future__ import annotations

import csv
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from run_table import print_run_table  # noqa: E402

from blastfsi.tools.plotting import final_shape, fracture_zoom, points_across

#: the ductile block's corner transects, as offsets from its centre [m] (docs/examples.md):
#: rows from ROWS[0] to ROWS[1], each counted from INNER to OUTER; the zoom on the row at ZOOM_ROW
ROWS, INNER, OUTER, ZOOM_ROW = (0.030, 0.045), 0.025, 0.05, 0.0375


def _last_rows(path: Path) -> list[dict]:
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    last = rows[-1]["step"]
    return [r for r in rows if r["step"] == last]


def corner_bands(run_dir: Path, body: dict) -> list[float]:
    """Mean fully damaged points per row across the crack of each corner (upper right, upper
    left, lower left, lower right) of a ``hollow_square`` body; writes the upper-right zoom."""
    geometry = body["solid"]["config"]["geometry"]
    c = np.asarray(geometry["center"], float)
    ref, _, data = final_shape(run_dir, body["name"])
    damage, h = np.asarray(data["damage"]), float(geometry["spacing"])
    offsets = np.unique(np.round(np.abs(ref[:, 1] - c[1]), 9))
    rows = offsets[(offsets >= ROWS[0]) & (offsets <= ROWS[1])]
    bands = []
    for sx, sy in ((1, 1), (-1, 1), (-1, -1), (1, -1)):
        counts = [len(points_across(ref, damage, c + (sx * INNER, sy * dy),
                                    c + (sx * OUTER, sy * dy), h)) for dy in rows]
        bands.append(float(np.mean(counts)))
    dy = float(offsets[np.argmin(np.abs(offsets - ZOOM_ROW))])
    (run_dir / "figures").mkdir(exist_ok=True)
    fracture_zoom(run_dir, run_dir / "figures" / "zoom.png", c + (INNER, dy), c + (OUTER, dy),
                  body["name"], margin=6.0)
    return bands


def row(label: str, run_dir: Path) -> str:
    resolved = json.loads((run_dir / "resolved.json").read_text())
    cells = []
    for r in _last_rows(run_dir / "fracture.csv"):
        body = next(b for b in resolved["bodies"] if b["name"] == r["body"])
        bands = ""
        if body["solid"]["config"]["geometry"]["shape"] == "hollow_square":
            bands = " / ".join(f"{n:.2f}" for n in corner_bands(run_dir, body))
        cells.append(f"| {label} | {float(r['time']) * 1e6:.0f} | "
                     f"{float(r['mass_loss']):.4f} | {int(float(r['fragments']))} | "
                     f"{int(float(r['debris_points']))} | "
                     f"{float(r['largest_mass_fraction']):.3f} | "
                     f"{float(r['median_mass_fraction']):.4f} | "
                     f"{float(r['mean_speed']):.0f} | {bands} |")
    return "\n".join(cells)


def main(args):
    print_run_table(["run", "t [µs]", "mass loss", "fragments (≥ 2 points)", "debris points",
                     "largest fragment (mass fraction)", "median fragment",
                     "mean fragment speed [m/s]", "band width at the 4 corners [points per row]"],
                    row, args)


if __name__ == "__main__":
    main(sys.argv[1:])
