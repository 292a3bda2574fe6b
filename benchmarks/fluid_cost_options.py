"""What each stabilization option costs and buys: the cylindrical explosion at one resolution
with τ ∈ {direct, scalar, none} × DC ∈ {YZβ, none}, timing the residual kernel's share.

Prints a markdown table for docs/benchmarks/fluid_vs_pyclaw.md: wall time, throughput
(control-point updates per second per corrector pass), L¹ density error against the radial
reference, symmetry error — or the step at which a run stopped.

Run: ``python benchmarks/fluid_cost_options.py [n]`` (n = 40 elements per unit length by
default; about 1–2 minutes on 2 cores).
"""

from __future__ import annotations

import pathlib
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import fluid_problems as fp  # noqa: E402

from blastfsi.core.errors import InstabilityError  # noqa: E402
from blastfsi.plugins.iga_fluid.config import Stabilization as S  # noqa: E402


def main(n: int = 40) -> None:
    fp.explosion(4)  # compile
    print("| τ | DC | wall [s] | throughput [updates/s/pass] | L¹(ρ) | symmetry L¹ |")
    print("|---|---|---|---|---|---|")
    for tau in ("direct", "scalar", "none"):
        for dc in ("yzb", "none"):
            try:
                r = fp.explosion(n, stabilization=S(tau=tau, dc=dc, k_cap=False))
            except InstabilityError as err:
                print(f"| {tau} | {dc} | stopped at step {err.step} | | | |", flush=True)
                continue
            e = r.errors
            print(f"| {tau} | {dc} | {r.wall_s:.2f} | {r.updates_per_pass_per_s:.3g} | "
                  f"{e['l1_rho']:.3e} | {e['symmetry_l1']:.2e} |", flush=True)


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 40)
