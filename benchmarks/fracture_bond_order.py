"""What the PD solid's summation order changed in the shipped examples' coarse runs.

    python benchmarks/fracture_bond_order.py --steps 300 --compare BASELINE.json [--only NAME]
        [--restore order|frame]

For each run of ``example_fingerprints.RUNS``: the run with an earlier summation restored in this
process, its fingerprint against the baseline (it should be ``same``: the restored part is then
the only change), and the run as shipped, its fingerprint against the baseline and the largest
relative difference of each series column (max |new − old| / max |old| over the run) between the
two: the size of the round-off the change makes. ``--restore order``: the bonds in index order
(before issue #19's fourth session; replaces ``families.mirror_canonical_order``). ``--restore
frame``: the nodes at lower + (k + ½)h in global coordinates, the solid summing in them (before
its fifth session; replaces the geometry's generators by that session's start's).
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
from blastfsi.plugins.geometry import cloud  # noqa: E402
from blastfsi.plugins.pd_solid import families  # noqa: E402

SHIPPED = {(families, "mirror_canonical_order"): families.mirror_canonical_order,
           (cloud, "rectangle"): cloud.rectangle, (cloud, "hollow_square"): cloud.hollow_square,
           (cloud, "annulus"): cloud.annulus}


def _index_order(positions, src, dst, delta):
    return np.lexsort((dst, src))


def _global_grid(lower, nx, ny, hx, hy):
    xs = lower[0] + (np.arange(nx) + 0.5) * hx
    ys = lower[1] + (np.arange(ny) + 0.5) * hy
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    return np.column_stack([gx.ravel(), gy.ravel()])


def _global_rectangle(lower, upper, h, path="geometry"):
    lower, upper = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    size = upper - lower
    nx, ny = (cloud._cells(size[k], h, path, "side") for k in (0, 1))
    hx, hy = size[0] / nx, size[1] / ny
    pos = _global_grid(lower, nx, ny, hx, hy)
    return cloud.PointCloud(pos, np.full(len(pos), hx * hy), float(max(hx, hy)))


def _global_hollow_square(center, outer, inner, h, path="geometry"):
    center = np.asarray(center, dtype=float)
    n = cloud._cells(outer, h, path, "outer side")
    hs = outer / n
    pos = _global_grid(center - outer / 2.0, n, n, hs, hs)
    rel = np.abs(pos - center)
    pos = pos[np.maximum(rel[:, 0], rel[:, 1]) > inner / 2.0]
    return cloud.PointCloud(pos, np.full(len(pos), hs * hs), float(hs))


def _global_annulus(center, r_inner, r_outer, h, path="geometry"):
    c = SHIPPED[cloud, "annulus"](center, r_inner, r_outer, h, path)   # same positions
    return cloud.PointCloud(c.positions, c.volumes, c.spacing)


RESTORE = {"order": {(families, "mirror_canonical_order"): _index_order},
           "frame": {(cloud, "rectangle"): _global_rectangle,
                     (cloud, "hollow_square"): _global_hollow_square,
                     (cloud, "annulus"): _global_annulus}}


def _run(scene_file, variants, steps, restore):
    for (module, name), fn in restore.items():
        setattr(module, name, fn)
    try:
        scene = Scene.from_toml(EXAMPLES / scene_file, overrides=(f"time.max_steps={steps}",),
                                variants=variants)
        sim = Simulation(scene, run_dir=None, write=False).run(progress=False,
                                                              handle_signals=False)
    finally:
        for (module, name), fn in SHIPPED.items():
            setattr(module, name, fn)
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
    ap.add_argument("--restore", choices=sorted(RESTORE), default="order",
                    help="what the comparison run restores (module docstring)")
    ap.add_argument("--json", type=Path, help="write every column's (max |new − old|, "
                    "max |old|) here")
    args = ap.parse_args(argv)
    baseline = json.loads(args.compare.read_text())
    table = {}
    for scene_file, variants in RUNS:
        label = scene_file + "".join(f" --variant {v}" for v in variants)
        if args.only not in label:
            continue
        fp_old, old = _run(scene_file, variants, args.steps, RESTORE[args.restore])
        fp_new, new = _run(scene_file, variants, args.steps, {})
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
        print(f"{label}: restored {'same' if not d_old else 'DIFFERS ' + ', '.join(d_old[:3])}"
              f"; shipped {'same' if not d_new else 'differs'}; largest series "
              f"differences: " + ", ".join(f"{k} {v:.1e}" for k, v in top), flush=True)
        if args.json:
            args.json.write_text(json.dumps(table, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
