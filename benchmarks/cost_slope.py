"""Cost per step against the number of unknowns: the three examples at coarse, medium and fine.

Each example runs in its scene's default coupling at each level (its ``medium`` and ``fine``
variants), in a fresh process on one numba thread: ``--warm`` steps (kernels loaded, first
gradients), then ``--steps`` timed steps (``Simulation.advance``: the step and its checks, no
output), CPU time (process time: the machine's load does not count, though it slows caches and
memory). Unknowns are the entries of every block the
integrator solves for (fluid control points × fields + solid points × dimension). The table
gives the cost per step and per unknown, the least-squares slope of log(cost per step) against
log(unknowns) over the three levels, and the projected time of the whole run at each level:
its number of steps (end / dt) × the CPU cost per step, a projection at one thread on a quiet
core, not a measured run.

    python benchmarks/cost_slope.py [--steps 30] [--warm 10] [--write]
        # --write: also write docs/benchmarks/cost_slope.md
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ("chamber_detonation", "brittle_cylinder", "ductile_block")
LEVELS = ("coarse", "medium", "fine")
#: the issue's goals for a fine run [min]: the chamber under penalty 15, every other 10
GOAL_MIN = {"chamber_detonation": 15.0, "brittle_cylinder": 10.0, "ductile_block": 10.0}

_CHILD = """
import json, sys, tempfile, time
from blastfsi.core.scene import Scene
from blastfsi.core.simulation import Simulation
path, level, warm, steps = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
variants = () if level == "coarse" else (level,)
sets = ["output.fields_at=[]"]
with tempfile.TemporaryDirectory() as tmp:
    scene = Scene.from_toml(path, sets, variants=variants)
    sim = Simulation(scene, run_dir=tmp + "/run")
    for _ in range(warm):
        sim.advance()
    unknowns = sum(int(b.residual.size) for b in sim.system.blocks)
    cpu, wall = time.process_time(), time.perf_counter()
    for _ in range(steps):
        sim.advance()
    cpu, wall = time.process_time() - cpu, time.perf_counter() - wall
    tc = sim.time_config
    print(json.dumps({"unknowns": unknowns, "cpu": cpu / steps, "wall": wall / steps,
                      "steps": int(round(tc.end / tc.dt)), "taken": sim.step_index - warm}))
"""


def measure(example: str, level: str, warm: int, steps: int) -> dict:
    env = dict(os.environ, NUMBA_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1")
    scene = ROOT / "examples" / f"{example}.toml"
    out = subprocess.run([sys.executable, "-c", _CHILD, str(scene), level, str(warm), str(steps)],
                         env=env, capture_output=True, text=True)
    if out.returncode != 0:
        raise RuntimeError(f"{example} {level}: {out.stderr[-2000:]}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def slope(rows: list[dict]) -> float:
    """Least-squares slope of log(CPU per step) against log(unknowns)."""
    x = np.log([r["unknowns"] for r in rows])
    y = np.log([r["cpu"] for r in rows])
    return float(np.polyfit(x, y, 1)[0])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=30, help="timed steps per level")
    ap.add_argument("--warm", type=int, default=10, help="steps before the timed ones")
    ap.add_argument("--examples", nargs="+", default=list(EXAMPLES))
    ap.add_argument("--write", action="store_true", help="write docs/benchmarks/cost_slope.md")
    args = ap.parse_args()
    load0 = os.getloadavg()[0]
    table = ["| example | level | unknowns | CPU per step [ms] | CPU per step and unknown [µs] "
             "| wall / CPU | steps to the end | projected run [min] |",
             "|---|---|---|---|---|---|---|---|"]
    slopes = ["| example | slope of log cost against log unknowns | projected fine run [min] "
              "| goal [min] |", "|---|---|---|---|"]
    for example in args.examples:
        rows = []
        for level in LEVELS:
            r = measure(example, level, args.warm, args.steps)
            if r["taken"] != args.steps:
                raise RuntimeError(f"{example} {level}: {r['taken']} of {args.steps} steps")
            rows.append(r)
            table.append(f"| {example} | {level} | {r['unknowns']} | {1e3 * r['cpu']:.2f} | "
                         f"{1e6 * r['cpu'] / r['unknowns']:.3f} | {r['wall'] / r['cpu']:.2f} | "
                         f"{r['steps']} | {r['steps'] * r['cpu'] / 60:.1f} |")
            print(table[-1], flush=True)
        fine = rows[-1]
        slopes.append(f"| {example} | {slope(rows):.3f} | {fine['steps'] * fine['cpu'] / 60:.1f} | "
                      f"{GOAL_MIN[example]:.0f} |")
        print(slopes[-1], flush=True)
    load1 = os.getloadavg()[0]
    lines = ["# Cost per step against the number of unknowns", "",
             "Each example in its scene's default coupling at its coarse, medium and fine level; "
             f"{args.warm} steps, then {args.steps} timed steps (CPU time per step), one numba "
             "thread, each level in a fresh process, the step alone (`Simulation.advance`: no "
             "output). The "
             "projected run is the scene's steps (end / dt) × that CPU cost: a projection for one "
             "thread on a quiet core, not a measured run (a blast's cost per step changes little "
             "over a run, but damage, contact with the walls and the output do change it).",
             "", f"Command: `python benchmarks/cost_slope.py --steps {args.steps} "
             f"--warm {args.warm} --write`", "",
             f"Machine: {platform.machine()}, {os.cpu_count()} cores, Python "
             f"{platform.python_version()}; load average {load0:.1f} at the start, "
             f"{load1:.1f} at the end (the machine is shared: wall / CPU above 1 is the load).",
             "", *table, "", *slopes, ""]
    print("\n".join(slopes))
    if args.write:
        path = ROOT / "docs" / "benchmarks" / "cost_slope.md"
        path.write_text("\n".join(lines))
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
