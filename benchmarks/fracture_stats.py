"""Fracture statistics of finished runs: mass loss and fragments at every checkpoint.

    python benchmarks/fracture_stats.py RUN_DIR [RUN_DIR ...]
    python benchmarks/fracture_stats.py --family-ratios RUN_DIR   # damaged families' moments

For each run directory (a ``blastfsi run`` of a scene with ``output.checkpoint_every``), the
scene is rebuilt from ``resolved.json``, each checkpoint is loaded in turn, and for every body
that reports damage this writes into the run directory:

  fracture.csv   per checkpoint and body: time, normalised mass loss (paper Eq. 24, the solid's
                 own ``mass_loss``), and the fragment summary of ``fragments.fragment_summary``
  fragments.csv  per fragment (connected component of intact bonds) of each body at the last
                 checkpoint: points, mass, mass fraction, centre-of-mass velocity and speed

``blastfsi plot`` draws the mass-loss histories and fragment sizes from these files.

``--family-ratios`` prints instead, per checkpoint, how the correspondence families that lost
bonds since the start (and are not free) stand against the solid's ``damaged_family_ratio``:
a histogram of λ_min(damaged family) / λ_min(intact family) of the moment matrix, for the
order's basis and the linear one, in the current configuration (fracture.md §C.5).
"""

from __future__ import annotations

import argparse
import csv
import json
from pathlib import Path

import numpy as np

from blastfsi.core.outputs import read_checkpoint
from blastfsi.core.scene import Scene
from blastfsi.core.simulation import build_parts
from blastfsi.plugins.pd_solid import kernels as K
from blastfsi.plugins.pd_solid.fragments import fragment_summary, solid_fragments

#: --family-ratios: the histogram's bin edges (the ratios 0.01 and 0.05 measured in §C.5 among them)
RATIO_BINS = (0.0, 1e-3, 5e-3, 0.01, 0.02, 0.05, 0.1, np.inf)
#: keys of resolved.json that are not scene input (the source file, the applied variant names)
_NOT_INPUT = ("source", "variants")


def scene_from_run(run_dir: Path) -> Scene:
    """The scene of a run, from its resolved.json (components stored as {type, config})."""
    data = json.loads((run_dir / "resolved.json").read_text())
    for key in _NOT_INPUT:
        data.pop(key, None)

    def component(spec):
        return None if spec is None else {"type": spec["type"], **spec["config"]}

    for key in ("background", "coupling"):
        data[key] = component(data.get(key))
    data["bodies"] = [{"name": b["name"], "solid": component(b["solid"]),
                       "material": component(b["material"]),
                       **({"damage": component(b["damage"])} if b.get("damage") else {})}
                      for b in data["bodies"]]
    return Scene.from_dict(data)


def fracture_history(run_dir: Path) -> tuple[list[dict], list[dict]]:
    """(rows of fracture.csv, rows of fragments.csv) of one run."""
    _, solids, _ = build_parts(scene_from_run(run_dir))
    bodies = {name: s for name, s in solids.items() if s.has_damage}
    checkpoints = sorted((run_dir / "checkpoints").glob("ckpt_*.h5"))
    history, last = [], []
    for path in checkpoints:
        state, step, t, _ = read_checkpoint(path)
        last = []
        for name, solid in bodies.items():
            # each body's own state (keys "<body>/..."), as the system checkpoints it
            solid.load_state_dict({k[len(name) + 1:]: v for k, v in state.items()
                                   if k.startswith(f"{name}/")})
            frags = solid_fragments(solid)
            history.append({"step": step, "time": t, "body": name,
                            "mass_loss": solid.mass_loss(), **fragment_summary(frags)})
            total = frags.masses.sum()
            for k in np.argsort(-frags.masses):
                v = frags.velocities[k]
                last.append({"body": name, "fragment": int(k), "points": int(frags.sizes[k]),
                             "mass": float(frags.masses[k]),
                             "mass_fraction": float(frags.masses[k] / total),
                             "vx": float(v[0]), "vy": float(v[1]),
                             "speed": float(np.linalg.norm(v))})
    return history, last


def family_ratio_table(run_dir: Path) -> str:
    """Per checkpoint, the damaged, non-free families of the run's correspondence bodies by
    their moment matrix's smallest eigenvalue over the intact family's (``RATIO_BINS``), for
    the order's basis and the linear one, at the current positions and volumes (the
    semi-Lagrangian weights'; the damaged kernel weights ω = (1 − d) φ)."""
    _, solids, _ = build_parts(scene_from_run(run_dir))
    edges = ", ".join(f"{e:g}" for e in RATIO_BINS[1:-1])
    rows = [f"bins split at {edges}", "| body | step | t [µs] | damaged families | "
            "order's basis per bin | linear basis per bin |", "|---|---|---|---|---|---|"]
    bodies = {name: s for name, s in solids.items()
              if s.has_damage and s.config.model != "bond_based"}
    for path in sorted((run_dir / "checkpoints").glob("ckpt_*.h5")):
        state, step, t, _ = read_checkpoint(path)
        for name, s in bodies.items():
            fam, order = s.fam, s.config.rk_order
            intact = np.empty((s.n, 2))
            K.moment_eigen_min_into(s.local_positions, s.volumes, fam.offsets, fam.neighbors,
                                    s._omega0_ref, s.delta, order, intact)
            damage0 = s._damage.copy()  # the start's (pre-cracks)
            own = {k[len(name) + 1:]: v for k, v in state.items() if k.startswith(f"{name}/")}
            dmg = own["bond_damage"]
            lost = np.zeros(s.n, dtype=bool)
            np.logical_or.at(lost, fam.owners(), dmg[fam.pair_of] > damage0[fam.pair_of])
            lost &= ~own["free"].astype(bool)
            x, vol = s.local_positions + own["q0"], s.volumes * own["jacobian"]
            om0, om = np.empty(fam.n_directed), np.empty(fam.n_directed)
            K.kernel_weights_into(x, fam.offsets, fam.neighbors, fam.pair_of, dmg, s.delta,
                                  s._rect, om0, om)
            low = np.empty((s.n, 2))
            K.moment_eigen_min_into(x, vol, fam.offsets, fam.neighbors, om, s.delta, order, low)
            ratio = low[lost] / intact[lost]
            per_bin = [np.histogram(ratio[:, c], RATIO_BINS)[0].tolist() for c in (0, 1)]
            rows.append(f"| {name} | {step} | {t * 1e6:.1f} | {int(lost.sum())} | "
                        f"{per_bin[0]} | {per_bin[1]} |")
    return "\n".join(rows)


def _write_csv(path: Path, rows: list[dict]) -> None:
    with open(path, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)


def write_fracture_stats(run_dir) -> list[Path]:
    """Write fracture.csv and fragments.csv into ``run_dir``; returns their paths (none if the
    run has no checkpoint or no damaged body)."""
    run_dir = Path(run_dir)
    history, last = fracture_history(run_dir)
    if not history:
        return []
    _write_csv(run_dir / "fracture.csv", history)
    _write_csv(run_dir / "fragments.csv", last)
    return [run_dir / "fracture.csv", run_dir / "fragments.csv"]


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("run_dirs", nargs="+", type=Path)
    parser.add_argument("--family-ratios", action="store_true",
                        help="print the damaged correspondence families' moment ratios instead")
    args = parser.parse_args(argv)
    for run_dir in args.run_dirs:
        if args.family_ratios:
            print(f"{run_dir}:\n{family_ratio_table(run_dir)}")
            continue
        for path in write_fracture_stats(run_dir):
            print(path)


if __name__ == "__main__":
    main()
