"""What the PD solid's mirror-canonical bond order changed in the shipped examples' coarse runs.

    python benchmarks/fracture_bond_order.py --steps 300 --compare BASELINE.json [--only NAME]

For each run of ``example_fingerprints.RUNS``: the run with the bonds in index order (the order
before issue #19's fourth session, restored in this process by replacing
``families.mirror_canonical_order``), its fingerprint against the baseline (it should be
``same``: the order is then the only change), and the run with the shipped order, its
fingerprint against the baseline and the largest relative difference of each series column
(max |new − old| / max |old| over the run) between the two: the size of the round-off the
new summation order makes.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from example_fingerprints import (  # noqa: E402
    EXAMPLES,
    MACHINE_COLUMNS,
    RUNS,
    _differences,
    _digest,
)

from blastfsi.core.scene import Scene  # noqa: E402
from blastfsi.core.simulation import Simulation  # noqa: E402
from blastfsi.plugins.pd_solid import families  # noqa: E402

SHIPPED_ORDER = families.mirror_canonical_order


def _index_order(positions, src, dst, delta):
    return np.lexsort((dst, src))


def _run(scene_file, variants, steps, order):
    families.mirror_canonical_order = order
    try:
        scene = Scene.from_toml(EXAMPLES / scene_file, overrides=(f"time.max_steps={steps}",),
                                variants=variants)
        sim = Simulation(scene, run_dir=None, write=False).run(progress=False,
                                                              handle_signals=False)
    finally:
        families.mirror_canonical_order = SHIPPED_ORDER
    series = {k: np.asarray(v) for k, v in sim.series.items()
              if not any(word in k for word in MACHINE_COLUMNS)}
    fp = {"steps": sim.step_index, "t": sim.t,
          "state": {k: _digest(v) for k, v in sorted(sim.state_dict().items())},
          "series": {k: _digest(v) for k, v in sorted(series.items())}}
    return fp, series


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--compare", type=Path, required=True)
    ap.add_argument("--only", default="")
    ap.add_argument("--json", type=Path, help="write every column's (max |new − old|, "
                    "max |old|) here")
    args = ap.parse_args(argv)
    baseline = json.loads(args.compare.read_text())
    table = {}
    for scene_file, variants in RUNS:
        label = scene_file + "".join(f" --variant {v}" for v in variants)
        if args.only not in label:
            continue
        fp_old, old = _run(scene_file, variants, args.steps, _index_order)
        fp_new, new = _run(scene_file, variants, args.steps, SHIPPED_ORDER)
        d_old, d_new = _differences(baseline[label], fp_old), _differences(baseline[label], fp_new)
        rel, table[label] = {}, {}
        for key in sorted(set(old) & set(new)):
            a, b = old[key].astype(float), new[key].astype(float)
            if a.shape == b.shape and a.size:
                scale = float(np.nanmax(np.abs(a)))
                diff = float(np.nanmax(np.abs(b - a)))
                table[label][key] = (diff, scale)
                rel[key] = diff / scale if scale > 0 else 0.0
        top = sorted(rel.items(), key=lambda kv: -kv[1])[:4]
        print(f"{label}: index order {'same' if not d_old else 'DIFFERS ' + ', '.join(d_old[:3])}"
              f"; shipped order {'same' if not d_new else 'differs'}; largest series "
              f"differences: " + ", ".join(f"{k} {v:.1e}" for k, v in top), flush=True)
        if args.json:
            args.json.write_text(json.dumps(table, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
