"""Fingerprints of the shipped examples' coarse runs, to show a refactoring left them bitwise.

Runs every shipped example scene (the coarse default and its coupling / background variants) for
a fixed number of steps in memory and hashes the final state (every array of
``Simulation.state_dict()``) and the series (every column but the wall-clock ones). Write the
fingerprints of one tree, then compare another tree's against them::

    python benchmarks/example_fingerprints.py --steps 200 --write before.json
    python benchmarks/example_fingerprints.py --steps 200 --compare before.json

``--compare`` prints, per run, ``same`` or the first state keys and series columns that differ,
and exits 1 when any run differs. ``--full`` runs each scene to its own ``time.end`` instead.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
from pathlib import Path

import numpy as np

from blastfsi.core.scene import Scene
from blastfsi.core.simulation import Simulation

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"

#: (scene file relative to examples/, variants); the coarse level of each shipped example
RUNS = [
    ("chamber_detonation.toml", ()),
    ("chamber_detonation.toml", ("strong",)),
    ("chamber_detonation.toml", ("fv",)),
    ("brittle_cylinder.toml", ()),
    ("brittle_cylinder.toml", ("strong",)),
    ("brittle_cylinder.toml", ("damaged_penalty",)),
    ("ductile_block.toml", ()),
    ("ductile_block.toml", ("strong",)),
    ("ductile_block.toml", ("damaged_penalty",)),
    ("rkpm_plate_impact.toml", ()),
    ("fracture/kalthoff_winkler.toml", ()),
    ("fracture/kalthoff_winkler_pmb.toml", ()),
    ("fracture/branching_plate.toml", ()),
    ("fracture/branching_plate_pmb.toml", ()),
]

#: series columns that measure the machine, not the physics
MACHINE_COLUMNS = ("wall", "rss")


def _digest(array) -> str:
    array = np.ascontiguousarray(np.asarray(array))
    return hashlib.sha256(array.dtype.str.encode() + str(array.shape).encode()
                          + array.tobytes()).hexdigest()[:16]


def fingerprint(scene_file: str, variants: tuple[str, ...], steps: int | None) -> dict:
    overrides = () if steps is None else (f"time.max_steps={steps}",)
    scene = Scene.from_toml(EXAMPLES / scene_file, overrides=overrides, variants=variants)
    sim = Simulation(scene, run_dir=None, write=False).run(progress=False,
                                                          handle_signals=False)
    state = {k: _digest(v) for k, v in sorted(sim.state_dict().items())}
    series = {k: _digest(v) for k, v in sorted(sim.series.items())
              if not any(word in k for word in MACHINE_COLUMNS)}
    return {"steps": sim.step_index, "t": sim.t, "state": state, "series": series}


def _differences(old: dict, new: dict) -> list[str]:
    out = [f"{part}/{key}" for part in ("state", "series")
           for key in sorted(set(old[part]) | set(new[part]))
           if old[part].get(key) != new[part].get(key)]
    if old["steps"] != new["steps"]:
        out.insert(0, f"steps {old['steps']} -> {new['steps']}")
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=200)
    parser.add_argument("--full", action="store_true", help="run each scene to its time.end")
    parser.add_argument("--only", default="", help="run only scenes whose name contains this")
    mode = parser.add_mutually_exclusive_group(required=True)
    mode.add_argument("--write", type=Path)
    mode.add_argument("--compare", type=Path)
    args = parser.parse_args(argv)
    steps = None if args.full else args.steps
    baseline = json.loads(args.compare.read_text()) if args.compare else {}
    results, failed = {}, False
    for scene_file, variants in RUNS:
        label = scene_file + "".join(f" --variant {v}" for v in variants)
        if args.only not in label:
            continue
        results[label] = result = fingerprint(scene_file, variants, steps)
        if args.compare:
            if label not in baseline:
                print(f"{label}: not in the baseline")
                continue
            diff = _differences(baseline[label], result)
            failed |= bool(diff)
            print(f"{label}: {'same' if not diff else 'DIFFERS in ' + ', '.join(diff[:6])}",
                  flush=True)
        else:
            print(f"{label}: {result['steps']} steps", flush=True)
        if args.write:  # after every run, so a long --full set keeps what it finished
            args.write.write_text(json.dumps(results, indent=1))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
