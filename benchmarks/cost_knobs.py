"""Error against cost of the cost knobs of a study (examples/studies/chamber_cost_knobs.toml).

Run: ``python benchmarks/cost_knobs.py STUDY_FILE --reference RUN [--png PATH] [--time N]``.
Reads the study's summary.csv; for every run prints the knob it changes from the base point (the
first row), its steps, wall time and the relative error of each quantity of interest against the
run named RUN. The study's wall times depend on what else ran on the machine; ``--time N`` times
N steps of each run's scene in this process, one after the other, and gives the cost as that
time per step × the run's steps (the table's "cost"), which the figure (``--png``: error of the
first QoI against the cost) uses.
"""

from __future__ import annotations

import argparse
import csv
import time
from pathlib import Path


def read_summary(study_dir: Path) -> list[dict]:
    with open(study_dir / "summary.csv", newline="") as fh:
        return list(csv.DictReader(fh))


def knob_of(row: dict, base: dict, axes: list[str]) -> str:
    changed = [f"{a} = {row[a]}" for a in axes if row[a] != base[a]]
    return ", ".join(changed) or "base (defaults)"


def seconds_per_step(point, scene_path: Path, steps: int) -> float:
    """Wall time per step of a run's scene over ``steps`` steps, after two to compile and start."""
    from blastfsi.core.scene import Scene
    from blastfsi.core.simulation import Simulation

    sim = Simulation(Scene.from_toml(scene_path, point.overrides, variants=point.variants),
                     write=False)
    for _ in range(2):
        sim.advance()
    start = time.perf_counter()
    for _ in range(steps):
        sim.advance()
    return (time.perf_counter() - start) / steps


def relative_error(value: str, ref: str) -> float:
    return abs(float(value) - float(ref)) / abs(float(ref))


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("study", type=Path, help="the study file")
    p.add_argument("--reference", required=True, help="the run the errors are measured against")
    p.add_argument("--png", type=Path)
    p.add_argument("--time", type=int, default=0, metavar="N", help="steps to time per run")
    p.add_argument("-o", "--out", type=Path, help="study directory (default: runs/NAME)")
    args = p.parse_args(argv)
    from blastfsi.tools.study import load_study

    study = load_study(args.study)
    study_dir = args.out or Path("runs") / study.name
    points = {pt.slug: pt for pt in study.points}
    rows = read_summary(study_dir)
    ref = next((r for r in rows if r["run"] == args.reference), None)
    if ref is None:
        raise SystemExit(f"no run {args.reference!r} in {args.study}")
    if ref["status"] != "done":
        raise SystemExit(f"the reference run is {ref['status']}: {ref['message']}")
    columns = list(rows[0])  # run, the axes, status, message, the QoIs, the measurements
    axes = columns[1:columns.index("status")]
    qois = columns[columns.index("message") + 1:columns.index("wall_time_s")]
    print("| knob changed | status | steps | wall time [s] | time per step [ms] | cost [s] | "
          + " | ".join(f"error {q}" for q in qois) + " |")
    print("|---|---|---|---|---|---|" + "---|" * len(qois))
    curve = []
    for row in rows:
        label = knob_of(row, rows[0], axes) + (" (reference)" if row is ref else "")
        if row["status"] != "done":
            print(f"| {label} | {row['status']}: {row['message'][:80]} |" + " |" * (4 + len(qois)))
            continue
        steps = int(float(row["steps"]))
        per_step = seconds_per_step(points[row["run"]], study.scene_path, args.time) \
            if args.time else float("nan")
        errors = [relative_error(row[q], ref[q]) for q in qois]
        print(f"| {label} | done | {steps} | {float(row['wall_time_s']):.0f} | "
              f"{1e3 * per_step:.1f} | {per_step * steps:.0f} | "
              + " | ".join(f"{e:.2e}" for e in errors) + " |", flush=True)
        if row is not ref and args.time:
            curve.append((label, per_step * steps, errors[0]))
    if args.png and curve:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(6, 4), dpi=120)
        for label, cost, err in curve:
            ax.loglog(cost, err, "o")
            ax.annotate(label, (cost, err), fontsize=7)
        ax.set_xlabel("cost: time per step × steps [s]")
        ax.set_ylabel(f"relative error of {qois[0]}")
        ax.grid(alpha=0.3, which="both")
        fig.tight_layout()
        fig.savefig(args.png)
        print(f"\nfigure: {args.png}")


if __name__ == "__main__":
    main()
