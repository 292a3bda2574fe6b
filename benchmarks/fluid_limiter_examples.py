"""The paper's three examples at the coarse level with the bound-preserving limiter off and on
(issue 15): their QoIs (those of examples/studies/*_levels.toml) and whether the runs agree bit
for bit (docs/verification/fluid.md §5).

    python benchmarks/fluid_limiter_examples.py [--only chamber] [--variant strong] [--end 2e-5]
        [--on-only]

``--end`` stops both runs of each example at that time instead of its own ``time.end`` (a QoI
taken at a later time is then left out). Prints one markdown table row per QoI. ``--on-only``
runs only the limiter-on run and reports the most points it changed in any step: where that is
0 the limiter never changed a value, so the run is the limiter-off run bit for bit.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from blastfsi.core.scene import Scene
from blastfsi.core.simulation import Simulation
from blastfsi.tools.study.spec import load_study

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
#: (scene, the levels study whose QoIs it reports)
CASES = (("chamber_detonation.toml", "chamber_levels.toml"),
         ("brittle_cylinder.toml", "brittle_levels.toml"),
         ("ductile_block.toml", "ductile_levels.toml"))


def run(scene_file: str, limiter: bool, end: float | None,
        variants: tuple[str, ...]) -> tuple[Simulation, float]:
    overrides = [f"background.stabilization.limiter={str(limiter).lower()}"]
    if end is not None:        # field snapshots after the shorter end are left out
        overrides += [f"time.end={end!r}", "output.fields_at=[]"]
    scene = Scene.from_toml(EXAMPLES / scene_file, overrides=overrides, variants=variants)
    t0 = time.process_time()
    sim = Simulation(scene, run_dir=None, write=False).run(progress=False,
                                                          handle_signals=False)
    return sim, time.process_time() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--only", default="")
    ap.add_argument("--end", type=float)
    ap.add_argument("--on-only", action="store_true")
    ap.add_argument("--variant", action="append", default=[],
                    help="a scene variant (e.g. strong) for every example run")
    args = ap.parse_args()
    variants = tuple(args.variant)
    print("| example | QoI | limiter off | on | relative difference | steps | most points "
          "changed in a pass | final states bitwise equal | CPU off, on [s] |")
    print("|---|---|---|---|---|---|---|---|---|")
    for scene_file, study_file in CASES:
        if args.only not in scene_file:
            continue
        qois = load_study(EXAMPLES / "studies" / study_file).qois
        if args.on_only:
            (on, cpu_on) = run(scene_file, True, args.end, variants)
            values = ", ".join(f"{name} {q.evaluate(on.series):.6g}" for name, q in qois.items()
                               if q.time is None or q.time <= on.t * (1 + 1e-9))
            print(f"| {scene_file.split('.')[0]} | {on.step_index} steps | most points changed "
                  f"in a pass: {on.background.limited_points} | {values} | CPU {cpu_on:.0f} s |",
                  flush=True)
            continue
        (off, cpu_off) = run(scene_file, False, args.end, variants)
        (on, cpu_on) = run(scene_file, True, args.end, variants)
        same = all(np.array_equal(v, on.state_dict()[k]) for k, v in off.state_dict().items())
        for name, q in qois.items():
            if q.time is not None and q.time > off.t * (1 + 1e-9):
                continue
            a, b = q.evaluate(off.series), q.evaluate(on.series)
            rel = abs(b - a) / abs(a) if a != 0 else abs(b - a)
            label = scene_file.split('.')[0] + "".join(f" --variant {v}" for v in variants)
            print(f"| {label} | {name} | {a:.6g} | {b:.6g} | {rel:.2e} | "
                  f"{off.step_index}, {on.step_index} | "
                  f"{getattr(on.background, 'limited_points', 0)} | {same} | "
                  f"{cpu_off:.0f}, {cpu_on:.0f} |", flush=True)
    opts = "".join(f" --variant {v}" for v in variants)
    opts += f" --only {args.only}" if args.only else ""
    opts += f" --end {args.end}" if args.end else ""
    opts += " --on-only" if args.on_only else ""
    print(f"\n(`python benchmarks/fluid_limiter_examples.py{opts}`, shared machine)")


if __name__ == "__main__":
    main()
