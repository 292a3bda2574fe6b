"""Cost of one coupled step of the README demo (coarse chamber, PD bar, penalty): threads, overlap.

Runs the scene in a fresh process per configuration (numba's thread count is fixed at import):
200 steps to compile and warm up, then ``--steps`` timed steps; the configurations take turns,
``--repeat`` rounds, and each reports its fastest round (timings on the shared machine vary by
±15 % from minute to minute): wall and CPU time per step, and the time the whole demo (12 000
steps) would take at that rate. Configurations: one
numba thread; two threads with the kernels' own parallel loops only (``coupling.overlap =
false``); two threads with the fluid's residual overlapped with the bar's forces (the default).

    python benchmarks/coupled_step.py              # print the table
    python benchmarks/coupled_step.py --write      # also write docs/benchmarks/coupled_step.md
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCENE = ROOT / "examples" / "chamber_detonation.toml"
DEMO_STEPS = 12_000  # 1.5 ms at the scene's 125 ns
CONFIGS = [("1 thread", 1, False), ("2 threads, kernels parallel", 2, False),
           ("2 threads, fluid overlapped with the bar (default)", 2, True)]

_CHILD = """
import json, sys, tempfile, time
from blastfsi.core.scene import Scene
from blastfsi.core.simulation import Simulation
scene_path, steps, overlap = sys.argv[1], int(sys.argv[2]), sys.argv[3] == "1"
common = [f"coupling.overlap={str(overlap).lower()}", "output.fields_at=[]"]
with tempfile.TemporaryDirectory() as tmp:
    sim = Simulation(Scene.from_toml(scene_path, common + ["time.max_steps=200"]),
                     run_dir=tmp + "/warm")
    sim.run()
    sim = Simulation(Scene.from_toml(scene_path, common + [f"time.max_steps={steps}"]),
                     run_dir=tmp + "/timed")
    wall, cpu = time.perf_counter(), time.process_time()
    sim.run()
    print(json.dumps({"wall": time.perf_counter() - wall, "cpu": time.process_time() - cpu,
                      "overlap": sim.system.overlap.enabled}))
"""


def measure(threads: int, overlap: bool, steps: int) -> dict:
    env = dict(os.environ, NUMBA_NUM_THREADS=str(threads), OPENBLAS_NUM_THREADS="1")
    out = subprocess.run([sys.executable, "-c", _CHILD, str(SCENE), str(steps),
                          "1" if overlap else "0"], env=env, capture_output=True, text=True,
                         check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=800, help="timed steps per configuration")
    ap.add_argument("--repeat", type=int, default=2, help="rounds; the fastest is reported")
    ap.add_argument("--write", action="store_true", help="write docs/benchmarks/coupled_step.md")
    args = ap.parse_args()
    best: dict[str, dict] = {}
    for _ in range(args.repeat):
        for label, threads, overlap in CONFIGS:
            r = measure(threads, overlap, args.steps)
            assert r["overlap"] == overlap, "the overlap did not take effect"
            if label not in best or r["wall"] < best[label]["wall"]:
                best[label] = r
            print(f"{label}: {1e3 * r['wall'] / args.steps:.1f} ms/step", flush=True)
    rows = ["| configuration | wall [ms/step] | CPU [ms/step] | demo at this rate [s] |",
            "|---|---|---|---|"]
    for label, _, _ in CONFIGS:
        wall, cpu = (1e3 * best[label][k] / args.steps for k in ("wall", "cpu"))
        rows.append(f"| {label} | {wall:.1f} | {cpu:.1f} | {wall * DEMO_STEPS / 1e3:.0f} |")
    print("\n".join(rows))
    lines = ["# One coupled step of the README demo", "",
             "Coarse chamber detonation (20×20 quadratic elements, 450-point PD bar, J2, "
             "penalty β = 1, 3 passes, Δt = 125 ns); "
             f"{args.steps} steps after 200 of warm-up, each configuration in its own process; "
             f"the fastest of {args.repeat} interleaved rounds.", "",
             f"Command: `python benchmarks/coupled_step.py --steps {args.steps} "
             f"--repeat {args.repeat} --write`", "",
             f"Machine: {platform.machine()}, {os.cpu_count()} cores, Python "
             f"{platform.python_version()}; load average at the end "
             f"{os.getloadavg()[0]:.2f}.", "", *rows, ""]
    if args.write:
        path = ROOT / "docs" / "benchmarks" / "coupled_step.md"
        path.write_text("\n".join(lines))
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
