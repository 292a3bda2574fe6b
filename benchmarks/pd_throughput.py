"""Internal-force throughput of the PD solid, against a STREAM-triad bandwidth bound.

Measures, for the correspondence model (semi-Lagrangian, J2 material) and the bond-based PMB
model, the time of one ``internal_force_into`` on square plates of about 1e4 and 1e5 nodes with
1 and 2 numba threads; reports bond evaluations per second (directed bonds i→j per second, the
count the common PD codes quote; a pair is two directed bonds), memory per node, a STREAM triad
bandwidth measured in the same run and the bandwidth bound of the PMB kernel, and the log–log
slope of the cost per evaluation against the node count.

    python benchmarks/pd_throughput.py                 # print the tables
    python benchmarks/pd_throughput.py --write         # also write docs/benchmarks/pd_solid.md
    python benchmarks/pd_throughput.py --quick         # small sizes (a smoke run)
"""

from __future__ import annotations

import argparse
import platform
import sys
import time
from pathlib import Path

import attrs
import numba
import numpy as np
from numba import njit, prange

from blastfsi.core.config import from_mapping
from blastfsi.core.integrator import GeneralizedAlpha
from blastfsi.plugins.materials.config import J2Config
from blastfsi.plugins.materials.model import J2Material
from blastfsi.plugins.pd_solid.config import PDSolidConfig
from blastfsi.plugins.pd_solid.model import PDSolid

LEVELS = GeneralizedAlpha().levels   # the step levels of the scene defaults (ρ∞ = 0.5, 3 passes)

STEEL = dict(density=7850.0, youngs_modulus=200e9, poisson_ratio=0.3)
#: bytes the PMB kernel must move per directed bond when x_j, V_j hit cache: neighbour index
#: (int32, 4) + intact flag (uint8, 1) + 1/|ξ| (8); 37 if x_j (16) and V_j (8) come from memory
PMB_BYTES_MIN, PMB_BYTES_MAX = 13, 37


@njit(parallel=True, cache=True)
def _triad(a, b, c, s):
    for i in prange(a.shape[0]):
        a[i] = b[i] + s * c[i]


def stream_triad(n=20_000_000, repeats=5) -> float:
    """Best-of STREAM triad bandwidth a = b + s c [GB/s] (24 bytes per element)."""
    a, b, c = np.empty(n), np.random.rand(n), np.random.rand(n)
    _triad(a, b, c, 3.0)
    best = np.inf
    for _ in range(repeats):
        t = time.perf_counter()
        _triad(a, b, c, 3.0)
        best = min(best, time.perf_counter() - t)
    return 24 * n / best / 1e9


def make_solid(n_side: int, model: str) -> PDSolid:
    h = 1e-3
    cfg = from_mapping(PDSolidConfig, {
        "geometry": {"shape": "rectangle", "lower": [0, 0], "upper": [n_side * h, n_side * h],
                     "spacing": h},
        "model": model, **({"critical_stretch": 0.01} if model == "bond_based" else {})})
    mat = J2Material(J2Config(**STEEL, yield_stress=400e6, hardening_modulus=1e9))
    s = PDSolid(cfg, mat, None, LEVELS)
    rng = np.random.default_rng(0)
    s.block.qa[0][...] = 1e-4 * h * rng.normal(size=s.block.shape)
    s.block.qa[1][...] = 1.0 * rng.normal(size=s.block.shape)
    return s


def memory_per_node(s: PDSolid) -> float:
    total = 0
    seen = set()

    def add(arr):
        nonlocal total
        if isinstance(arr, np.ndarray) and id(arr) not in seen and arr.base is None:
            seen.add(id(arr))
            total += arr.nbytes

    def fields(obj):
        return [getattr(obj, f.name) for f in attrs.fields(type(obj))]

    for v in list(vars(s).values()) + fields(s.fam) + fields(s.block):
        if isinstance(v, dict):
            for a in v.values():
                add(a)
        elif isinstance(v, list):
            for a in v:
                add(a)
        else:
            add(v)
    return total / s.n


def time_force(s: PDSolid, repeats: int) -> float:
    out = np.zeros(s.block.shape)
    s.internal_force_into(0.0, 1e-8, out)          # compile / warm
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        s.internal_force_into(0.0, 1e-8, out)
        times.append(time.perf_counter() - t)
    return float(np.median(times))


def profile(side: int, threads: int) -> str:
    """Time of each stage of one semi-Lagrangian J2 evaluation [ms] (median of 3)."""
    from blastfsi.plugins.pd_solid import kernels as K

    numba.set_num_threads(threads)
    s = make_solid(side, "correspondence")
    out = np.zeros(s.block.shape)
    s.internal_force_into(0.0, 1e-8, out)
    f = s.forces                                   # the semi-Lagrangian force model
    x, vol = f._x, f._vol_cur

    def t(f, *a):
        f(*a)
        ts = []
        for _ in range(3):
            t0 = time.perf_counter()
            f(*a)
            ts.append(time.perf_counter() - t0)
        return 1e3 * float(np.median(ts))

    def grads():
        K.nodal_gradient_into(f._dinc, vol, s._offsets, s._nbr, f._phi, f._g_node)
        K.bond_gradient_into(f._dinc, x, s._pairs, f._g_node, f._grad_pair)
        K.midpoint_rate_into(f._grad_pair, s.alpha_f - 0.5, 1e-8, f._lvel)

    rows = {
        "kernel weights": t(K.kernel_weights_into, x, s._offsets, s._nbr, s._pair_of, s._damage,
                            s.delta, s._rect, f._omega0, f._omega),
        "RK weights (5×5 Jacobi per point)": t(K.rk_gradient_weights_into, x, vol, s._offsets,
                                               s._nbr, f._omega, s.delta, 2, f._tol, f._phi,
                                               f._rank_cur),
        "increment gradients + midpoint rate": t(grads),
        "material (plugins/materials j2)": t(s.material.update_stress_into, f._lvel, 1e-8,
                                             f._hist_old, f._hist_new, f._cauchy),
        "bond force": t(K.bond_force_into, f._stress, x, vol, s._offsets, s._nbr, s._pair_of,
                        s._rev, f._omega, f._m, f._phi, f._n_work, out),
        "whole internal_force_into": t(s.internal_force_into, 0.0, 1e-8, out),
    }
    lines = [f"Stages at {s.n} nodes, {threads} thread(s) "
             f"(`python benchmarks/pd_throughput.py --profile {side}`):", "",
             "| stage | time [ms] |", "|---|---|"]
    lines += [f"| {k} | {v:.1f} |" for k, v in rows.items()]
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write", action="store_true", help="write docs/benchmarks/pd_solid.md")
    ap.add_argument("--quick", action="store_true", help="small sizes only")
    ap.add_argument("--profile", type=int, metavar="SIDE",
                    help="time each stage of the correspondence evaluation on SIDE² nodes")
    args = ap.parse_args(argv)
    if args.profile:
        print(profile(args.profile, 1))
        return 0
    sides = [32, 100] if args.quick else [100, 316]
    slope_sides = [25, 50, 100] if args.quick else [50, 100, 200, 316]
    threads = [t for t in (1, 2) if t <= numba.config.NUMBA_NUM_THREADS]
    rows, mem = [], {}
    bw = {}
    for nt in threads:
        numba.set_num_threads(nt)
        bw[nt] = stream_triad()
    for model in ("correspondence", "bond_based"):
        for side in sides:
            s = make_solid(side, model)
            mem[(model, s.n)] = memory_per_node(s)
            for nt in threads:
                numba.set_num_threads(nt)
                reps = 3 if model == "correspondence" else 10
                t = time_force(s, reps)
                nd = s.fam.n_directed
                rows.append((model, s.n, nt, t, nd / t, s.fam.n_pairs / t))
            del s
    numba.set_num_threads(threads[-1])
    slopes = {}
    for model in ("correspondence", "bond_based"):
        ns, ts = [], []
        for side in slope_sides:
            s = make_solid(side, model)
            ns.append(s.n)
            ts.append(time_force(s, 3 if model == "correspondence" else 10))
            del s
        slopes[model] = (ns, ts, float(np.polyfit(np.log(ns), np.log(ts), 1)[0]))

    lines = []
    lines.append(f"Machine: {platform.machine()} {platform.processor() or ''} — "
                 f"{numba.config.NUMBA_NUM_THREADS} cores visible, Python "
                 f"{platform.python_version()}, numba {numba.__version__}, numpy "
                 f"{np.__version__}. Command: `python benchmarks/pd_throughput.py"
                 f"{' --quick' if args.quick else ''}`.")
    lines.append("")
    lines.append("| STREAM triad | " + " | ".join(f"{nt} thread(s)" for nt in threads) + " |")
    lines.append("|---|" + "---|" * len(threads))
    lines.append("| bandwidth [GB/s] | " + " | ".join(f"{bw[nt]:.1f}" for nt in threads) + " |")
    lines.append("")
    lines.append("| model | nodes | threads | time / force eval [ms] | directed bonds/s [M] | "
                 "pairs/s [M] | PMB bandwidth bound [M bonds/s] | memory / node [kB] |")
    lines.append("|---|---|---|---|---|---|---|---|")
    for model, n, nt, t, bps, pps in rows:
        bound = (f"{bw[nt] * 1e3 / PMB_BYTES_MAX:.0f}–{bw[nt] * 1e3 / PMB_BYTES_MIN:.0f}"
                 if model == "bond_based" else "–")
        name = "correspondence (SL, J2)" if model == "correspondence" else "bond-based PMB"
        lines.append(f"| {name} | {n} | {nt} | {t * 1e3:.2f} | {bps / 1e6:.1f} | "
                     f"{pps / 1e6:.1f} | {bound} | {mem[(model, n)] / 1e3:.2f} |")
    lines.append("")
    lines.append(f"| model | nodes | time / force eval [ms] ({threads[-1]} threads) | "
                 "log–log slope |")
    lines.append("|---|---|---|---|")
    for model, (ns, ts, slope) in slopes.items():
        lines.append(f"| {model} | {', '.join(map(str, ns))} | "
                     f"{', '.join(f'{t * 1e3:.2f}' for t in ts)} | {slope:.2f} |")
    text = "\n".join(lines)
    print(text)
    if args.write:
        path = Path(__file__).resolve().parents[1] / "docs" / "benchmarks" / "pd_solid.md"
        header = path.read_text().split("<!-- results -->")[0] if path.exists() else ""
        path.write_text(header + "<!-- results -->\n" + text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
