"""Error against cost of the cost knobs of a study (examples/studies/chamber_cost_knobs.toml).

Run: ``python benchmarks/cost_knobs.py STUDY_DIR --reference RUN [--png PATH]``.
Reads the study's summary.csv; for every run prints the knob it changes from the base point (the
first row), its steps, corrector passes and wall time, the work (steps × passes, a load-independent
cost measure: every pass evaluates each residual once) and the relative error of each quantity of
interest against the run named RUN; writes a Markdown table to stdout and, with ``--png``, the
error of the first QoI against the wall time.
"""

from __future__ import annotations

import argparse
import csv
import json
from pathlib import Path

RESULT = ("run", "status", "message", "wall_time_s", "peak_rss_mib", "steps", "t_end",
          "resumed_from_step")


def read_summary(study_dir: Path) -> list[dict]:
    with open(study_dir / "summary.csv", newline="") as fh:
        return list(csv.DictReader(fh))


def knob_of(row: dict, base: dict, axes: list[str]) -> str:
    changed = [f"{a} = {row[a]}" for a in axes if row[a] != base[a]]
    return ", ".join(changed) or "base (defaults)"


def passes_of(study_dir: Path, run: str) -> int:
    """The corrector passes the run used, from its resolved scene."""
    return int(json.loads((study_dir / run / "resolved.json").read_text())["time"]["passes"])


def relative_error(value: str, ref: str) -> float:
    return abs(float(value) - float(ref)) / abs(float(ref))


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("study", type=Path)
    p.add_argument("--reference", required=True, help="the run the errors are measured against")
    p.add_argument("--png", type=Path)
    args = p.parse_args(argv)
    rows = read_summary(args.study)
    ref = next((r for r in rows if r["run"] == args.reference), None)
    if ref is None:
        raise SystemExit(f"no run {args.reference!r} in {args.study}")
    if ref["status"] != "done":
        raise SystemExit(f"the reference run is {ref['status']}: {ref['message']}")
    qois = [c for c in ref if c not in RESULT and c in rows[0]]
    axes = [c for c in rows[0] if c not in RESULT and c not in qois]
    print("| knob changed | status | steps | work (steps × passes) | wall time [s] | "
          + " | ".join(f"error {q}" for q in qois) + " |")
    print("|---|---|---|---|---|" + "---|" * len(qois))
    points = []
    for row in rows:
        label = knob_of(row, rows[0], axes) + (" (reference)" if row is ref else "")
        if row["status"] != "done":
            print(f"| {label} | {row['status']}: {row['message'][:80]} |" + " |" * (3 + len(qois)))
            continue
        passes = passes_of(args.study, row["run"])
        steps = int(float(row["steps"]))
        errors = [relative_error(row[q], ref[q]) for q in qois]
        print(f"| {label} | done | {steps} | {steps * passes} | {float(row['wall_time_s']):.0f} | "
              + " | ".join(f"{e:.2e}" for e in errors) + " |")
        if row is not ref:
            points.append((label, float(row["wall_time_s"]), errors[0]))
    if args.png and points:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(6, 4), dpi=120)
        for label, wall, err in points:
            ax.loglog(wall, max(err, 1e-16), "o")
            ax.annotate(label, (wall, max(err, 1e-16)), fontsize=7)
        ax.set_xlabel("wall time [s]")
        ax.set_ylabel(f"relative error of {qois[0]}")
        ax.grid(alpha=0.3, which="both")
        fig.tight_layout()
        fig.savefig(args.png)
        print(f"\nfigure: {args.png}")


if __name__ == "__main__":
    main()
