"""Wall time and peak memory of runs, from their ``run.json`` and ``resolved.json``.

Run: ``python benchmarks/run_records.py LABEL=RUN_DIR [LABEL=RUN_DIR ...]``; prints a Markdown
table (scene, grid, solid points, coupling, step, steps, status, wall time summed over a
restarted run's segments, peak memory) for docs/benchmarks.md.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from run_table import print_run_table  # noqa: E402

COLUMNS = ["run", "scene", "grid", "coupling", "Δt [ns]", "steps", "status", "wall time [s]",
           "segments", "peak memory [MiB]"]


def row(label: str, run_dir: Path) -> str:
    resolved = json.loads((run_dir / "resolved.json").read_text())
    record = json.loads((run_dir / "run.json").read_text())
    grid = "×".join(str(n) for n in resolved["background"]["config"]["elements"])
    coupling = resolved["coupling"]["type"]
    dt = resolved["time"]["dt"]
    cells = [label, resolved["name"], grid, coupling,
             f"{float(dt) * 1e9:g}" if isinstance(dt, (int, float)) else str(dt),
             str(record["steps"]), record["status"], f"{record['wall_time_s']:.0f}",
             str(record.get("segments", 1)), f"{record['peak_rss_mib']:.0f}"]
    return "| " + " | ".join(cells) + " |"


def main(args: list[str]) -> None:
    print_run_table(COLUMNS, row, args)


if __name__ == "__main__":
    main(sys.argv[1:])
