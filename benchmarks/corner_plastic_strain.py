"""Plastic strain at the bar's corners in the chamber detonation (paper §4.1's claim: it grows
with β and is largest under strong coupling).

Run: ``python benchmarks/corner_plastic_strain.py LABEL=RUN_DIR [LABEL=RUN_DIR ...]``; prints a
Markdown table, per run, of the equivalent plastic strain at the body's last field snapshot: its
maximum over the bar, its mean over the four corner points (the points nearest the corners of the
bar's reference bounding box) and over the whole bar.
"""

from __future__ import annotations

import sys
from pathlib import Path

import meshio
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from run_table import print_run_table  # noqa: E402


def last_snapshot(run_dir: Path, body: str = "bar") -> Path:
    return sorted((run_dir / "fields").glob(f"{body}_*.vtu"))[-1]


def corner_points(reference: np.ndarray) -> np.ndarray:
    """Indices of the points nearest the four corners of the reference bounding box."""
    lo, hi = reference.min(axis=0), reference.max(axis=0)
    corners = np.array([[lo[0], lo[1]], [hi[0], lo[1]], [hi[0], hi[1]], [lo[0], hi[1]]])
    return np.array([int(np.argmin(np.linalg.norm(reference - c, axis=1))) for c in corners])


def row(label: str, run_dir: Path) -> str:
    snap = last_snapshot(run_dir)
    mesh = meshio.read(snap)
    eqps = np.asarray(mesh.point_data["plastic_strain"])
    reference = mesh.points[:, :2] - np.asarray(mesh.point_data["displacement"])
    corners = eqps[corner_points(reference)]
    return (f"| {label} | {snap.name} | {eqps.max():.4f} | {corners.mean():.4f} | "
            f"{eqps.mean():.5f} |")


def main(args) -> None:
    print_run_table(["run", "snapshot", "max ε̄p", "mean ε̄p at the 4 corners",
                     "mean ε̄p over the bar"], row, args)


if __name__ == "__main__":
    main(sys.argv[1:])
