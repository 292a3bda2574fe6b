"""Summarise chamber-detonation run directories: the paper's quantities at its snapshot times.

Run: ``python benchmarks/summarize_runs.py LABEL=RUN_DIR [LABEL=RUN_DIR ...]``; prints a
Markdown table (bar centre-of-mass x-displacement, right-wall and charge-centre pressures,
integrated x-force of the fluid on the bar, wall time) for docs/reproduction.md.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from run_table import print_run_table  # noqa: E402

from blastfsi.core.outputs import read_series

TIMES = (1e-4, 3e-4, 7e-4, 1.5e-3)


def row(label: str, run_dir: Path) -> str:
    s = read_series(run_dir)
    idx = [int(np.argmin(np.abs(s["time"] - t))) for t in TIMES]
    com = (s["bar_com_x"][idx] - s["bar_com_x"][0]) * 1e3
    wall = s["p_right_wall"][idx] / 1e6
    done = "finished" if s["time"][-1] >= TIMES[-1] * (1 - 1e-9) else f"t = {s['time'][-1]:.3g}"
    return (f"| {label} | " + " / ".join(f"{v:.3f}" for v in com) + " | "
            + " / ".join(f"{v:.2f}" for v in wall) + f" | {s['bar_fsi_impulse_x'][-1]:.4g} | "
            f"{done} |")


def main(args):
    print_run_table(["run", "bar COM x-displacement [mm] at 0.1 / 0.3 / 0.7 / 1.5 ms",
                     "right-wall p [MPa] at the same times", "x-impulse on the bar [N s/m]",
                     "status"], row, args)


if __name__ == "__main__":
    main(sys.argv[1:])
