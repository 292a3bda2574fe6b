"""Cost of the bound-preserving limiter per step of the IGA fluid (docs/benchmarks/fluid.md).

    python benchmarks/fluid_limiter_cost.py [--elements 40] [--steps 10] [--sedov 20 40 80]
                                            [--no-explosion] [--against TREE [--rounds 2]]
                                            [--profile 20] [--tree TREE]

Toro's cylindrical explosion (benchmarks/fluid_problems.py) with the limiter off and on, the
same steps (fixed Δt from the first CFL estimate), 1 numba thread; prints a markdown table of the
best of three process-CPU times per step and the limiter's share, and whether the runs agree
bit for bit (the limiter is inactive in this problem at these steps: its cheap test passes).
Then the cylindrical Sedov blast (tests/plugins/iga_fluid/test_limiter.py), where the limiter
acts every step and the fluid cannot run without it: the CPU share of the limiter's calls (its
limiting of the passes' iterates and of the accepted step, and the accepted step's restoration
of the totals where a pass was limited).

``--against TREE`` (a checkout of another commit, e.g. ``git worktree add /tmp/old <commit>``)
times the Sedov table in that tree too, the two trees alternated ``--rounds`` times, each run a
process of this script (``--tree`` imports ``blastfsi`` from the given checkout), so the shares
of the old and the new tree come from the same minutes of a shared machine's load.
"""

from __future__ import annotations

import argparse
import importlib.abc
import importlib.util
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

#: the checkout's folders of the installed packages (setup.py's mapping)
PACKAGES = {"blastfsi": "blastfsi", "blastfsi.core": "core", "blastfsi.plugins": "plugins",
            "blastfsi.coupling": "coupling", "blastfsi.tools": "tools"}


class _TreeFinder(importlib.abc.MetaPathFinder):
    """Imports the packages of ``PACKAGES`` from the checkout ``root`` (their sub-modules follow
    through the packages' paths)."""

    def __init__(self, root: Path):
        self.root = root

    def find_spec(self, name, path=None, target=None):
        if name not in PACKAGES:
            return None
        folder = self.root / PACKAGES[name]
        return importlib.util.spec_from_file_location(
            name, folder / "__init__.py", submodule_search_locations=[str(folder)])


def _tree_argument() -> Path:
    """The checkout of ``--tree`` (this script's own if none), read before blastfsi is imported."""
    if "--tree" in sys.argv:
        root = Path(sys.argv[sys.argv.index("--tree") + 1]).resolve()
        sys.meta_path.insert(0, _TreeFinder(root))
        return root
    return Path(__file__).resolve().parents[1]


TREE = _tree_argument()
sys.path.insert(0, str(TREE / "benchmarks"))
import fluid_problems as fp  # noqa: E402

from blastfsi.core.integrator import GeneralizedAlpha  # noqa: E402
from blastfsi.core.simulation import build_background  # noqa: E402
from blastfsi.core.system import UncoupledSystem  # noqa: E402
from blastfsi.plugins.iga_fluid.config import Stabilization  # noqa: E402

LEVELS = GeneralizedAlpha().levels   # the step levels of the scene defaults (ρ∞ = 0.5, 3 passes)


def cpu_per_step(n: int, steps: int, limiter: bool, degree: int) -> tuple[float, np.ndarray]:
    best, y = np.inf, None
    for _ in range(3):
        fluid = build_background("iga_fluid", fp.explosion_config(n, degree=degree,
                                             stabilization=Stabilization(limiter=limiter)), LEVELS)
        system = UncoupledSystem(LEVELS, background=fluid)
        integ = GeneralizedAlpha(rho_inf=0.5, passes=3)
        dt = fluid.stable_dt().dt
        integ.step(system, 0.0, dt)                 # compile, warm caches
        t0 = time.process_time()
        for k in range(steps):
            integ.step(system, (k + 1) * dt, dt)
        best = min(best, (time.process_time() - t0) / steps)
        y = fluid.block.q[0].copy()
    return best, y


def sedov_share(n: int, steps: int) -> tuple[float, float, int]:
    """(CPU per step [s], the limiter's share of it, most points changed in a pass) over the
    first ``steps`` steps of the Sedov blast at n² (after one step that compiles). The limiter's
    calls are ``_limit_iterate`` and ``_conserve`` (also called by ``accept_step``), timed at
    the outermost of them."""
    fluid = build_background("iga_fluid", fp.sedov_config(n, limiter=True), LEVELS)
    spent, depth = [0.0], [0]

    def timed(call):
        def run(dt):
            depth[0] += 1
            t0 = time.process_time()
            call(dt)
            if depth[0] == 1:
                spent[0] += time.process_time() - t0
            depth[0] -= 1
        return run

    fluid._limit_iterate = timed(fluid._limit_iterate)
    fluid._conserve = timed(fluid._conserve)
    system = UncoupledSystem(LEVELS, background=fluid)
    integ = GeneralizedAlpha(rho_inf=0.5, passes=3)
    t = 0.0
    for k in range(steps + 1):
        if k == 1:
            spent[0] = 0.0
            t0 = time.process_time()
        dt = fluid.stable_dt().dt
        integ.step(system, t, dt)
        t += dt
    total = time.process_time() - t0
    return total / steps, spent[0] / total, fluid.limited_points


#: the fluid's methods that belong to the limiter (its module functions are listed by file)
LIMITER_METHODS = {"_limit_iterate", "_low_order_into", "_conserve", "_restore_totals",
                   "_step_target", "_conservative_into", "_outside", "_courant", "_set_rows",
                   "_whole_totals", "_quadrature_totals", "limit_into"}


def profile(n: int, fluids: int, steps: int) -> None:
    """cProfile (process-CPU clock) of steps 1..``steps`` of ``fluids`` fresh Sedov runs at n²
    (after a run that compiles): per step, the calls, own and cumulative time of the limiter's
    functions, and the step's and the residual kernel's, as a markdown table."""
    import cProfile
    import pstats

    def run(first):
        fluid = build_background("iga_fluid", fp.sedov_config(n, limiter=True), LEVELS)
        system = UncoupledSystem(LEVELS, background=fluid)
        integ = GeneralizedAlpha(rho_inf=0.5, passes=3)
        t = 0.0
        for k in range(steps + 1):
            if k == 1 and first is not None:
                first.enable()
            dt = fluid.stable_dt().dt
            integ.step(system, t, dt)
            t += dt
        if first is not None:
            first.disable()

    run(None)
    prof = cProfile.Profile(time.process_time)
    for _ in range(fluids):
        run(prof)
    stats = pstats.Stats(prof).stats
    per = fluids * steps
    rows = []
    for (path, _, name), (_, calls, own, cum, _) in stats.items():
        mine = "iga_fluid/limiter" in path or (name in LIMITER_METHODS and "iga_fluid" in path)
        if mine or name in ("step", "fluid_residual_into") and ("integrator" in path or
                                                                 "kernels" in path):
            rows.append((cum, f"| {Path(path).name}:{name} | {calls / per:.1f} | "
                              f"{1e3 * own / per:.3f} | {1e3 * cum / per:.3f} |"))
    print(f"Sedov {n}², steps 1–{steps} of {fluids} runs, tree {_commit(TREE)}, load average "
          f"{os.getloadavg()[0]:.1f} (cProfile, process CPU; its overhead included)")
    print()
    print("| function | calls per step | own [ms per step] | with callees [ms per step] |")
    print("|---|---|---|---|")
    for _, row in sorted(rows, reverse=True):
        print(row)


def _commit(tree: Path) -> str:
    run = subprocess.run(["git", "-C", str(tree), "rev-parse", "--short", "HEAD"],
                         capture_output=True, text=True)
    return run.stdout.strip() or tree.name


def alternate(args) -> None:
    """The Sedov table of this tree and of ``args.against``, alternated, one process each."""
    trees = [Path(__file__).resolve().parents[1], Path(args.against).resolve()]
    print(f"Sedov, limiter acting; {platform.machine()}, load average {os.getloadavg()[0]:.1f} "
          "at start (shared machine: CPU times, not wall)")
    print()
    print("| Sedov | tree | round | CPU per step [ms] | limiter's share | extra = share / (1 − "
          "share) | most points changed |")
    print("|---|---|---|---|---|---|---|")
    for n in args.sedov:
        for r in range(args.rounds):
            for tree in trees:
                cmd = [sys.executable, __file__, "--tree", str(tree), "--json", "--steps",
                       str(args.steps), "--sedov", str(n)]
                out = subprocess.run(cmd, capture_output=True, text=True, check=True)
                per, share, pts = json.loads(out.stdout.splitlines()[-1])
                print(f"| {n}² | {_commit(tree)} | {r + 1} | {1e3 * per:.1f} | {100 * share:.1f} % "
                      f"| {100 * share / (1 - share):.1f} % | {pts} |", flush=True)
    print(f"\n(load average {os.getloadavg()[0]:.1f} at the end)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--elements", type=int, default=40)
    ap.add_argument("--steps", type=int, default=10)
    ap.add_argument("--sedov", type=int, nargs="+", default=[20, 40],
                    help="Sedov resolutions of the second table")
    ap.add_argument("--no-explosion", action="store_true", help="the Sedov table only")
    ap.add_argument("--against", help="another checkout: its Sedov table alternated with this")
    ap.add_argument("--rounds", type=int, default=2, help="--against: alternations")
    ap.add_argument("--tree", help="import blastfsi from this checkout (read at start)")
    ap.add_argument("--json", action="store_true",
                    help="print the first --sedov's (CPU per step, share, points) only")
    ap.add_argument("--profile", type=int, metavar="N",
                    help="the per-function profile of Sedov N² only (5 runs of 10 steps)")
    args = ap.parse_args()
    if args.profile:
        profile(args.profile, 5, args.steps)
        return
    if args.json:
        print(json.dumps(sedov_share(args.sedov[0], args.steps)))
        return
    if args.against:
        alternate(args)
        return
    print(f"explosion, quarter, {args.elements}² elements; {platform.machine()}, load average "
          f"{os.getloadavg()[0]:.1f} at start (shared machine: CPU times, not wall)")
    print()
    print("| degree | CPU per step, limiter off [ms] | on [ms] | extra | bitwise equal |")
    print("|---|---|---|---|---|")
    for degree in () if args.no_explosion else (1, 2, 3):
        off, y_off = cpu_per_step(args.elements, args.steps, False, degree)
        on, y_on = cpu_per_step(args.elements, args.steps, True, degree)
        print(f"| {degree} | {1e3 * off:.1f} | {1e3 * on:.1f} | {100 * (on / off - 1):+.0f} % | "
              f"{np.array_equal(y_off, y_on)} |", flush=True)
    print()
    print("| Sedov, limiter acting | CPU per step [ms] | limiter's share | extra = share / (1 − "
          "share) | most points changed |")
    print("|---|---|---|---|---|")
    for n in args.sedov:
        per, share, pts = sedov_share(n, args.steps)
        print(f"| {n}² | {1e3 * per:.1f} | {100 * share:.1f} % | {100 * share / (1 - share):.1f} % "
              f"| {pts} |", flush=True)
    print(f"\n(load average {os.getloadavg()[0]:.1f} at the end)")


if __name__ == "__main__":
    main()
