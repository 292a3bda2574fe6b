"""Blast robustness study: which stabilization settings carry a disc at 1e3–1e5 × the ambient
pressure to the end with positive p and T (docs/verification/fluid.md §3.4).

Problem: ``fluid_problems.blast`` (quarter [0, 1]², disc r = 0.2 at T = 10 × ambient, outflow
outside, until the shock has travelled 0.5). Prints a markdown table: per setting, ratio and
resolution, "ok (min p, steps)" or "fails at step k: what".

Run: ``python benchmarks/fluid_blast_study.py`` (about 5 minutes on 2 cores);
``--resolutions 20 40`` to limit it.
"""

from __future__ import annotations

import argparse
import pathlib
import sys
import time

import attrs

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import fluid_problems as fp  # noqa: E402

from blastfsi.core.errors import InstabilityError  # noqa: E402
from blastfsi.plugins.iga_fluid.config import Stabilization as S  # noqa: E402

SETTINGS = {
    "direct τ, YZβ ×1, k_cap on, CFL 0.5": dict(stabilization=S(k_cap=True)),
    "YZβ ×4, k_cap on": dict(stabilization=S(yzb_scale=4.0, k_cap=True)),
    "residual DC (C_DC 2.5), k_cap on": dict(stabilization=S(dc="residual", k_cap=True)),
    "k_cap off": dict(stabilization=S(k_cap=False)),
    "k_cap off, τ none": dict(stabilization=S(k_cap=False, tau="none")),
    "k_cap off, CFL 0.25": dict(stabilization=S(k_cap=False), cfl=0.25),
    "k_cap off, CFL 0.1": dict(stabilization=S(k_cap=False), cfl=0.1),
}
if "cap" in {f.name for f in attrs.fields(S)}:  # the solver's explicit-diffusion cap option
    SETTINGS["explicit-diffusion cap on"] = dict(stabilization=S(k_cap=True, cap="explicit"))
ROBUST = "k_cap off, CFL 0.25"


def cell(ratio, n, kw) -> str:
    try:
        run = fp.blast(ratio, n, **kw)
    except InstabilityError as err:
        what = err.what.split("(")[0].replace("fluid ", "").strip()
        return f"fails at step {err.step}: {what}"
    return f"ok (min p {run.errors['min_p']:.3g}, {run.steps} steps)"


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--resolutions", type=int, nargs="+", default=[20, 40, 80],
                    help="resolutions of the robust setting (the others run the first two)")
    args = ap.parse_args(argv)
    ratios = (1e3, 1e4, 1e5)
    t0 = time.perf_counter()
    print("| setting | resolution | " + " | ".join(f"p ratio {r:.0e}" for r in ratios) + " |")
    print("|---|---|---|---|---|")
    for label, kw in SETTINGS.items():
        ns = args.resolutions if label == ROBUST else args.resolutions[:2]
        for n in ns:
            cells = [cell(r, n, kw) for r in ratios]
            print(f"| {label} | {n}² | " + " | ".join(cells) + " |", flush=True)
    print(f"\n(total {time.perf_counter() - t0:.0f} s; solver defaults now: {S()})")


if __name__ == "__main__":
    main()
